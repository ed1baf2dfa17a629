//! The runtime (playback) form of a whole [`Model`], built and validated once and shared by
//! every character: the skeleton, skins and meshes the jobs read, the clips as
//! [`Animation`]s (raw or compressed; additive ones built offline and added before use) and
//! the skinned meshes as [`FastSkin`]s. Its fields are private: what it holds fits together
//! by construction, and every handle made for it (a [`crate::Mixer`], a [`crate::Character`], a
//! [`crate::Character`]) remembers its [`RigId`] and refuses another rig with
//! [`JobError::WrongRig`] instead of indexing out of range.

use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;

use crate::clip::{Clip, ClipError};
use crate::compressed::CompressedClip;
use crate::error::JobError;
use crate::fast_skin::FastSkin;
use crate::mesh::Mesh;
use crate::model::{Model, ModelError, Skin};
use crate::morph::MorphChannel;
use crate::sample::{Animation, Cursor, Marker};
use crate::skeleton::Skeleton;
use crate::transform::Transform;

/// Identifies one [`Rig`] (and its clones) for the handles made from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RigId(u64);

impl RigId {
    /// A handle's id before any rig made it ([`Default`] handles): matches no rig.
    pub const NONE: RigId = RigId(0);

    fn next() -> Self {
        // Ids only need to differ between rigs of one process; 0 is never handed out.
        static NEXT: AtomicU64 = AtomicU64::new(1);
        RigId(NEXT.fetch_add(1, Ordering::Relaxed))
    }
}

impl Default for RigId {
    fn default() -> Self {
        RigId::NONE
    }
}

/// Why a model cannot become a rig.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RigError {
    /// The model's parts do not fit together.
    #[error("the model is not valid: {0}")]
    Model(#[from] ModelError),
    /// The compressed clips do not fit the model.
    #[error("compressed clips: {0}")]
    Clips(#[from] JobError),
    /// An additive clip does not fit the rig.
    #[error("additive clip: {0}")]
    Additive(#[from] ClipError),
}

/// A model's runtime data (see the module note). Clip `i` of the model is animation `i`;
/// additive animations added with [`Rig::add_additive`] follow.
#[derive(Clone, Debug)]
pub struct Rig {
    id: RigId,
    skeleton: Skeleton,
    skins: Vec<Skin>,
    meshes: Vec<Mesh>,
    animations: Vec<Animation>,
    additive: Vec<bool>,
    morph: Vec<Vec<MorphChannel>>,
    fast_skins: Vec<Option<FastSkin>>,
    identity: Vec<Transform>,
    lines: usize,
    bones_are_joints: bool,
}

impl Rig {
    /// Validates `model` ([`Model::validate`]) and builds its runtime form, playing the
    /// model's own clips.
    pub fn build(model: &Model) -> Result<Self, RigError> {
        model.validate()?;
        let mut rig = Rig::without_clips(model);
        rig.animations = model.clips.iter().map(Animation::new).collect();
        rig.morph = model.clips.iter().map(|c| c.morph.clone()).collect();
        rig.additive = vec![false; rig.animations.len()];
        rig.lines = rig
            .animations
            .iter()
            .map(Animation::time_line_count)
            .max()
            .unwrap_or(0);
        Ok(rig)
    }

    /// Validates `model` and builds its runtime form playing compressed clips (one per
    /// model clip, in order, over the model's bones), as a `.snw` file holds them.
    pub fn with_compressed(model: &Model, clips: Vec<CompressedClip>) -> Result<Self, RigError> {
        model.validate()?;
        check("Rig::with_compressed clips", model.clips.len(), clips.len())?;
        for c in &clips {
            check(
                "Rig::with_compressed clip bones",
                model.skeleton.len(),
                c.bone_count(),
            )?;
        }
        let mut rig = Rig::without_clips(model);
        rig.morph = clips.iter().map(|c| c.morph.clone()).collect();
        rig.animations = clips.into_iter().map(Animation::from_compressed).collect();
        rig.additive = vec![false; rig.animations.len()];
        Ok(rig)
    }

    fn without_clips(model: &Model) -> Self {
        Self {
            id: RigId::next(),
            skeleton: model.skeleton.clone(),
            skins: model.skins.clone(),
            meshes: model.meshes.clone(),
            lines: 0,
            additive: Vec::new(),
            animations: Vec::new(),
            morph: Vec::new(),
            fast_skins: model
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

    /// Adds an additive (delta) clip over this rig's bones, built offline from one of the
    /// model's clips (e.g. by `sinew_offline::additive::make_additive`), and returns its
    /// animation index. Its deltas are applied on top of a pose, never sampled over the rest
    /// pose. Handles made before keep working (the rig keeps its id).
    pub fn add_additive(&mut self, delta: &Clip) -> Result<usize, RigError> {
        delta.validate(self.skeleton.len())?;
        let anim = Animation::new(delta);
        self.lines = self.lines.max(anim.time_line_count());
        self.animations.push(anim);
        self.additive.push(true);
        self.morph.push(Vec::new());
        Ok(self.animations.len() - 1)
    }

    /// Sets the event markers of animation `index` (in any order; the loaders give none).
    pub fn set_markers(&mut self, index: usize, markers: Vec<Marker>) -> Result<(), JobError> {
        let len = self.animations.len();
        let anim = self.animations.get_mut(index).ok_or(JobError::Index {
            what: "animation",
            index,
            len,
        })?;
        if let Some(m) = markers.iter().find(|m| !m.time.is_finite()) {
            return Err(JobError::Value {
                what: "marker time (must be finite)",
                value: m.time,
            });
        }
        anim.markers = markers;
        Ok(())
    }

    /// This rig's id, which every handle made for it remembers.
    pub fn id(&self) -> RigId {
        self.id
    }

    /// Refuses a handle made for another rig (`handle` is the id it remembers).
    pub fn check_handle(&self, what: &'static str, handle: RigId) -> Result<(), JobError> {
        if handle == self.id {
            Ok(())
        } else {
            Err(JobError::WrongRig { what })
        }
    }

    /// The skeleton (parents before children, rest pose).
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Number of bones.
    pub fn bone_count(&self) -> usize {
        self.skeleton.len()
    }

    /// The skins (joints and inverse binds), as in the model.
    pub fn skins(&self) -> &[Skin] {
        &self.skins
    }

    /// The meshes (bind-pose vertices, influences, morph targets), as in the model.
    pub fn meshes(&self) -> &[Mesh] {
        &self.meshes
    }

    /// Every animation: the model's clips in order, then the added additive ones.
    pub fn animations(&self) -> &[Animation] {
        &self.animations
    }

    /// The animation at `index`, or an error naming the range.
    pub fn animation(&self, index: usize) -> Result<&Animation, JobError> {
        self.animations.get(index).ok_or(JobError::Index {
            what: "animation",
            index,
            len: self.animations.len(),
        })
    }

    /// Whether animation `index` holds deltas (added by [`Rig::add_additive`]).
    pub fn is_additive(&self, index: usize) -> bool {
        self.additive.get(index).copied().unwrap_or(false)
    }

    /// Morph-weight channels of animation `index` (empty for additive animations and clips
    /// without any).
    pub fn morph_channels(&self, index: usize) -> &[MorphChannel] {
        self.morph.get(index).map_or(&[], Vec::as_slice)
    }

    /// The skinning form of each mesh (`None` for rigid meshes).
    pub fn fast_skins(&self) -> &[Option<FastSkin>] {
        &self.fast_skins
    }

    /// The skinning form of mesh `mesh`, if it is skinned.
    pub fn fast_skin(&self, mesh: usize) -> Option<&FastSkin> {
        self.fast_skins.get(mesh).and_then(Option::as_ref)
    }

    /// The identity pose (one identity transform per bone), for sampling deltas.
    pub fn identity(&self) -> &[Transform] {
        &self.identity
    }

    /// True when the model has one skin whose joints are its bones in order (M3D-shaped):
    /// to-root and the palette can then be one pass.
    pub fn bones_are_joints(&self) -> bool {
        self.bones_are_joints
    }

    /// A sampling cursor that fits every animation of this rig.
    pub fn cursor(&self) -> Cursor {
        Cursor::with_lines(self.lines)
    }

    /// The most time lines of any animation (what a cursor needs room for).
    pub fn time_lines(&self) -> usize {
        self.lines
    }
}

fn check(what: &'static str, expected: usize, got: usize) -> Result<(), JobError> {
    crate::error::check_len(what, expected, got)
}
