//! The runtime (playback) form of a whole [`Model`], built once and shared by every
//! instance: its clips as [`Animation`]s and its skinned meshes as [`FastSkin`]s.

use crate::clip::Clip;
use crate::compressed::CompressedClip;
use crate::error::{JobError, check_len};
use crate::fast_skin::FastSkin;
use crate::model::Model;
use crate::morph::MorphChannel;
use crate::sample::{Animation, Cursor};
use crate::transform::Transform;

/// A model's runtime data (see the module note). Clip `i` of the model is animation `i`;
/// additive animations made with [`Rig::add_additive`] follow.
#[derive(Clone, Debug, Default)]
pub struct Rig {
    /// Playback form of each clip (then of each added additive clip).
    pub animations: Vec<Animation>,
    /// Whether each animation holds deltas (made by [`Rig::add_additive`]).
    pub additive: Vec<bool>,
    /// Sorted skinning form of each mesh (`None` for rigid meshes).
    pub skins: Vec<Option<FastSkin>>,
    /// The identity pose (one identity transform per bone), for sampling deltas.
    pub identity: Vec<Transform>,
    /// Morph-weight channels of each animation (the clip's [`crate::Clip::morph`]; empty
    /// for additive animations and clips without any).
    pub morph: Vec<Vec<MorphChannel>>,
    lines: usize,
    bones_are_joints: bool,
}

impl Rig {
    /// Builds the runtime form of `model` (which should have passed [`Model::validate`]).
    pub fn new(model: &Model) -> Self {
        let mut rig = Rig::new_without_clips(model);
        rig.animations = model.clips.iter().map(Animation::new).collect();
        rig.morph = model.clips.iter().map(|c| c.morph.clone()).collect();
        rig.lines = rig
            .animations
            .iter()
            .map(Animation::time_line_count)
            .max()
            .unwrap_or(0);
        rig.additive = vec![false; rig.animations.len()];
        rig
    }

    /// The runtime form of `model` with its clips played from compressed clips (one per
    /// model clip, in order, over the model's bones), as a `.snw` file holds them.
    pub fn with_compressed(model: &Model, clips: Vec<CompressedClip>) -> Result<Self, JobError> {
        check_len("Rig::with_compressed clips", model.clips.len(), clips.len())?;
        for c in &clips {
            check_len(
                "Rig::with_compressed clip bones",
                model.skeleton.len(),
                c.bone_count(),
            )?;
        }
        let mut rig = Rig::new_without_clips(model);
        rig.morph = clips.iter().map(|c| c.morph.clone()).collect();
        rig.animations = clips.into_iter().map(Animation::from_compressed).collect();
        rig.additive = vec![false; rig.animations.len()];
        Ok(rig)
    }

    fn new_without_clips(model: &Model) -> Self {
        Self {
            lines: 0,
            additive: Vec::new(),
            animations: Vec::new(),
            morph: Vec::new(),
            skins: model
                .meshes
                .iter()
                .map(|m| m.is_skinned().then(|| FastSkin::new(m)))
                .collect(),
            identity: vec![Transform::IDENTITY; model.skeleton.len()],
            bones_are_joints: matches!(model.skins.as_slice(), [skin]
                if skin.joints.len() == model.skeleton.len()
                    && skin.joints.iter().enumerate().all(|(i, j)| i == *j)),
        }
    }

    /// True when the model has one skin whose joints are its bones in order (M3D-shaped):
    /// to-root and the palette can then be one pass.
    pub fn bones_are_joints(&self) -> bool {
        self.bones_are_joints
    }

    /// Adds an additive (delta) clip, built offline from one of the model's clips (e.g. by
    /// `sinew_offline::additive::make_additive`), and returns its animation index. Its deltas
    /// are applied on top of a pose, never sampled over the rest pose.
    pub fn add_additive(&mut self, model: &Model, delta: &Clip) -> Result<usize, JobError> {
        check_len(
            "Rig::add_additive tracks",
            model.skeleton.len(),
            delta.tracks.len(),
        )?;
        let anim = Animation::new(delta);
        self.lines = self.lines.max(anim.time_line_count());
        self.animations.push(anim);
        self.additive.push(true);
        self.morph.push(Vec::new());
        Ok(self.animations.len() - 1)
    }

    /// A sampling cursor that fits every animation of this rig.
    pub fn cursor(&self) -> Cursor {
        Cursor::with_lines(self.lines)
    }

    /// The most time lines of any animation (what a cursor needs room for).
    pub fn time_lines(&self) -> usize {
        self.lines
    }

    /// The animation at `index`, or an error naming the range.
    pub fn animation(&self, index: usize) -> Result<&Animation, JobError> {
        self.animations.get(index).ok_or(JobError::Index {
            what: "animation",
            index,
            len: self.animations.len(),
        })
    }
}
