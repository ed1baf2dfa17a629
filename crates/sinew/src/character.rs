//! One character: what plays ([`Mixer`]) and its buffers, with the whole per-frame chain —
//! the mixer's layers (or one clip) → local pose → to-root → palettes → CPU skinning, where
//! wanted — on the runtime path ([`Rig`]'s animations and [`crate::fast_skin::FastSkin`]s).
//! The same type serves one character, a CPU crowd ([`crate::crowd`], serial or on rayon's
//! pool) and GPU instances (the renderer reads its palettes and morph weights).

use glam::Mat4;

use crate::deform::{DeformScratch, Skinning};
use crate::error::JobError;
use crate::mixer::Mixer;
use crate::morph::{MorphChannel, any_active, default_weights, morph_mesh, sample_weights};
use crate::player::LoopMode;
use crate::pose::{local_to_model, model_and_palette, skinning_matrices};
use crate::rig::{Rig, RigId};
use crate::sample::Cursor;
use crate::skin::SkinnedVertices;
use crate::transform::Transform;

/// Everything one character needs per frame, allocated once for a rig: its mixer and pose
/// buffers, and optionally its CPU-skinned vertices.
#[derive(Clone, Debug, Default)]
pub struct Character {
    /// What plays: layers, cross-fades, events, root motion and world placement.
    pub mixer: Mixer,
    /// Local (to-parent) transform of each bone.
    pub locals: Vec<Transform>,
    /// Model-space (to-root) matrix of each bone (column vectors): bone space to model space.
    pub to_root: Vec<Mat4>,
    /// Skinning matrices per skin, one per joint (`to_root * inverse_bind`).
    pub palettes: Vec<Vec<Mat4>>,
    /// Skinned vertices per mesh.
    pub skinned: Vec<SkinnedVertices>,
    /// Per mesh placed at a node (glTF): its skin's palette in the node's space,
    /// `inverse(model[node]) * palette` (the glTF spec's joint matrices); empty otherwise.
    pub mesh_palettes: Vec<Vec<Mat4>>,
    /// Sampling cursor for [`Character::pose`] (room for any animation of the model).
    pub cursor: Cursor,
    /// Morph-target weights per mesh (one per target; the defaults until a clip sets them).
    pub morph_weights: Vec<Vec<f32>>,
    /// How [`Character::skin`] blends (linear by default; a per-instance choice).
    pub skinning: Skinning,
    /// Scratch of the deformation job, per mesh.
    scratch: Vec<DeformScratch>,
    /// Whether any mesh has morph targets (whose weights an update sets).
    has_morphs: bool,
    /// The rig these buffers are sized for.
    rig: RigId,
}

/// Which buffers a [`Character`] is made with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Buffers {
    /// Pose, palettes and CPU skinning outputs.
    Skinned,
    /// Pose and palettes (the GPU skins).
    Posing,
    /// Palettes only at first: posed through a crowd's scratch, its own pose buffers made
    /// at its first own update.
    CrowdMember,
}

impl Character {
    /// A character of `rig` (it refuses any other rig) with buffers for everything, CPU
    /// skinning included; it poses the rest pose until its mixer plays something.
    pub fn new(rig: &Rig) -> Self {
        Self::sized(rig, Buffers::Skinned)
    }

    /// A character with the buffers `buffers` asks for.
    fn sized(rig: &Rig, buffers: Buffers) -> Self {
        let bones = rig.skeleton().len();
        let vertices = buffers == Buffers::Skinned;
        let own_pose = buffers != Buffers::CrowdMember;
        Self {
            mixer: Mixer::new(rig),
            locals: if own_pose {
                rig.skeleton().rest.clone()
            } else {
                Vec::new()
            },
            to_root: if own_pose {
                vec![Mat4::IDENTITY; bones]
            } else {
                Vec::new()
            },
            palettes: rig
                .skins()
                .iter()
                .map(|s| vec![Mat4::IDENTITY; s.joints.len()])
                .collect(),
            skinned: if vertices {
                rig.meshes().iter().map(SkinnedVertices::for_mesh).collect()
            } else {
                Vec::new()
            },
            mesh_palettes: rig
                .meshes()
                .iter()
                .map(|m| match (m.node, m.skin) {
                    (Some(_), Some(s)) if vertices => {
                        vec![Mat4::IDENTITY; rig.skins()[s].joints.len()]
                    }
                    _ => Vec::new(),
                })
                .collect(),
            // An animation has at most one time line per channel: room for any clip.
            cursor: if own_pose {
                Cursor::with_lines(3 * bones)
            } else {
                Cursor::default()
            },
            morph_weights: rig
                .meshes()
                .iter()
                .map(|m| {
                    let mut w = vec![0.0; m.morph_targets.len()];
                    default_weights(m, &mut w);
                    w
                })
                .collect(),
            skinning: Skinning::Linear,
            scratch: if vertices {
                vec![DeformScratch::default(); rig.meshes().len()]
            } else {
                Vec::new()
            },
            has_morphs: rig.meshes().iter().any(|m| !m.morph_targets.is_empty()),
            rig: rig.id(),
        }
    }

    /// Makes the local pose and to-root buffers where a crowd member left them out
    /// ([`Character::playing`]); nothing once they are there.
    fn fit_pose(&mut self, rig: &Rig) {
        let bones = rig.skeleton().len();
        if self.locals.len() != bones {
            self.locals = rig.skeleton().rest.clone();
        }
        if self.to_root.len() != bones {
            self.to_root = vec![Mat4::IDENTITY; bones];
        }
        if self.cursor.lines() < rig.time_lines() {
            self.cursor = rig.cursor();
        }
    }

    /// The model-space (to-root) matrix of the bone named `name` in the last pose (column
    /// vectors, bone space to model space), or `None` where `model` has no such bone. Its
    /// translation is the joint's position: `frame.bone_model(&rig, "hand_l")?.w_axis`.
    pub fn bone_model(&self, rig: &Rig, name: &str) -> Option<Mat4> {
        rig.skeleton()
            .find(name)
            .and_then(|b| self.to_root.get(b).copied())
    }

    /// Buffers for posing `model` without the skinned-vertex outputs (for instances the GPU
    /// skins): [`Character::skin`] refuses such a frame.
    pub fn posing_only(rig: &Rig) -> Self {
        Self::sized(rig, Buffers::Posing)
    }

    /// A posing-only character (see [`Character::posing_only`]) playing animation `clip` of
    /// `rig` from clip time `start` at `speed`: a member of a crowd or a GPU instance. Its
    /// [`Character::locals`] and [`Character::to_root`] stay empty while crowds update it
    /// (they pose through per-thread scratch); its own first [`Character::update`] or
    /// [`Character::pose`] makes them.
    pub fn playing(
        rig: &Rig,
        clip: usize,
        start: f32,
        speed: f32,
        mode: LoopMode,
    ) -> Result<Self, JobError> {
        // A crowd member is posed through its thread's scratch (`update_into`): its own pose
        // buffers and cursor are made at its first `update` or `pose`, so that what a crowd
        // update touches lies close together in memory.
        let mut c = Self::sized(rig, Buffers::CrowdMember);
        let layer = c.mixer.play(rig, clip, mode)?;
        if let Some(l) = c.mixer.layer_mut(layer) {
            l.player.speed = speed;
            l.player.seek(start);
        }
        Ok(c)
    }

    /// One frame of the character: advances its mixer by `dt` seconds into the local pose,
    /// sets the morph weights from the mixer's layers (meshes with targets only), then
    /// to-root and palettes ([`Character::pose_from_locals`]). CPU skinning is
    /// [`Character::skin`], when wanted. Allocates nothing.
    pub fn update(&mut self, rig: &Rig, dt: f32) -> Result<(), JobError> {
        self.fit_pose(rig);
        let mut locals = std::mem::take(&mut self.locals);
        let mut to_root = std::mem::take(&mut self.to_root);
        let done = self.update_into(rig, dt, &mut locals, &mut to_root);
        self.locals = locals;
        self.to_root = to_root;
        done
    }

    /// [`Character::update`] with the local pose and to-root matrices written into buffers
    /// the caller gives (one per bone), leaving the character's own [`Character::locals`]
    /// and [`Character::to_root`] as they were: a crowd poses thousands of characters
    /// through one per-thread pair and keeps only what outlives the frame (palettes, morph
    /// weights, the mixer). The one per-frame path; allocates nothing.
    pub fn update_into(
        &mut self,
        rig: &Rig,
        dt: f32,
        locals: &mut [Transform],
        to_root: &mut [Mat4],
    ) -> Result<(), JobError> {
        rig.check_handle("Character", self.rig)?;
        self.mixer.update(rig, dt, locals)?;
        if self.has_morphs {
            morph_weights_from(rig, &self.mixer, &mut self.morph_weights)?;
        }
        palettes_from(rig, locals, to_root, &mut self.palettes)
    }

    /// Samples animation `clip` of `rig` at `t` (or the rest pose for `None`) and computes the
    /// to-root matrices and every skin's palette. Allocates nothing after the first call.
    pub fn pose(&mut self, rig: &Rig, clip: Option<usize>, t: f32) -> Result<(), JobError> {
        rig.check_handle("Character", self.rig)?;
        self.fit_pose(rig);
        match clip {
            Some(c) => {
                let anim = rig.animation(c)?;
                if self.cursor.lines() < rig.time_lines() {
                    self.cursor = rig.cursor();
                }
                let rest = if rig.is_additive(c) {
                    rig.identity()
                } else {
                    &rig.skeleton().rest
                };
                anim.sample(&mut self.cursor, rest, t, &mut self.locals)?;
                let channels = rig.morph_channels(c);
                self.sample_morph_weights(rig, channels, t)?;
            }
            None => {
                self.locals.copy_from_slice(&rig.skeleton().rest);
                self.sample_morph_weights(rig, &[], 0.0)?;
            }
        }
        self.pose_from_locals(rig)
    }

    /// Sets [`Character::morph_weights`] from the weight channels of a clip at `t` (each mesh's
    /// defaults where no channel drives its node). Allocates nothing.
    pub fn sample_morph_weights(
        &mut self,
        rig: &Rig,
        channels: &[MorphChannel],
        t: f32,
    ) -> Result<(), JobError> {
        crate::error::check_len(
            "Character morph weights",
            rig.meshes().len(),
            self.morph_weights.len(),
        )?;
        for (mesh, w) in rig.meshes().iter().zip(&mut self.morph_weights) {
            if !w.is_empty() {
                sample_weights(mesh, channels, t, w)?;
            }
        }
        Ok(())
    }

    /// Sets [`Character::morph_weights`] from a mixer's normal layers: each layer's clip sampled
    /// at its player's time (the mesh's defaults where its clip has no channel for it),
    /// averaged by layer weight; additive layers do not move morph weights. Allocates
    /// nothing.
    pub fn morph_weights_from_mixer(
        &mut self,
        rig: &Rig,
        mixer: &crate::Mixer,
    ) -> Result<(), JobError> {
        rig.check_handle("Character", self.rig)?;
        morph_weights_from(rig, mixer, &mut self.morph_weights)
    }

    /// Computes the to-root matrices and every skin's palette from [`Character::locals`] as they
    /// are (after a blend written into them, say). Allocates nothing.
    pub fn pose_from_locals(&mut self, rig: &Rig) -> Result<(), JobError> {
        rig.check_handle("Character", self.rig)?;
        palettes_from(rig, &self.locals, &mut self.to_root, &mut self.palettes)
    }

    /// Skins every mesh with its skin's palette (rigid meshes are copied), into model space,
    /// or into the mesh node's space for meshes placed at a node, in each mesh's own vertex
    /// order. With `normalize`, normals and tangents are renormalised. Allocates nothing.
    pub fn skin(&mut self, rig: &Rig, normalize: bool) -> Result<(), JobError> {
        rig.check_handle("Character", self.rig)?;
        crate::error::check_len(
            "Character::skin rig meshes",
            rig.meshes().len(),
            rig.fast_skins().len(),
        )?;
        crate::error::check_len(
            "Character::skin outputs (a Character::posing_only frame has none)",
            rig.meshes().len(),
            self.skinned.len(),
        )?;
        crate::error::check_len(
            "Character::skin morph weights",
            rig.meshes().len(),
            self.morph_weights.len(),
        )?;
        let method = self.skinning;
        for (((((mesh, out), local), fast), weights), scratch) in rig
            .meshes()
            .iter()
            .zip(&mut self.skinned)
            .zip(&mut self.mesh_palettes)
            .zip(rig.fast_skins())
            .zip(&self.morph_weights)
            .zip(&mut self.scratch)
        {
            let palette: &[Mat4] = match (mesh.skin, mesh.node) {
                (Some(s), Some(node)) => {
                    let to_mesh = self.to_root[node].inverse();
                    for (l, p) in local.iter_mut().zip(&self.palettes[s]) {
                        *l = to_mesh * *p;
                    }
                    local
                }
                (Some(s), None) => &self.palettes[s],
                (None, _) => &[],
            };
            match fast {
                Some(fast) if mesh.is_skinned() => {
                    if out.positions.len() != fast.len() {
                        return Err(JobError::Length {
                            what: "Character::skin rig mesh vertices",
                            expected: out.positions.len(),
                            got: fast.len(),
                        });
                    }
                    let w = if any_active(weights) {
                        &weights[..]
                    } else {
                        &[]
                    };
                    fast.deform(palette, w, method, scratch, out)?;
                    if normalize {
                        out.normals
                            .iter_mut()
                            .for_each(|n| *n = n.normalize_or_zero());
                        for t in &mut out.tangents {
                            *t = t.truncate().normalize_or_zero().extend(t.w);
                        }
                    }
                }
                _ => morph_mesh(
                    mesh,
                    weights,
                    &mut out.positions,
                    &mut out.normals,
                    &mut out.tangents,
                )?,
            }
        }
        Ok(())
    }

    /// [`Character::pose`] then [`Character::skin`].
    pub fn evaluate(
        &mut self,
        rig: &Rig,
        clip: Option<usize>,
        t: f32,
        normalize: bool,
    ) -> Result<(), JobError> {
        self.pose(rig, clip, t)?;
        self.skin(rig, normalize)
    }
}

/// Morph weights per mesh from a mixer's normal layers: each layer's clip sampled at its
/// player's time (the mesh's defaults where its clip has no channel for it), averaged by
/// layer weight; additive layers do not move morph weights. Allocates nothing.
fn morph_weights_from(rig: &Rig, mixer: &Mixer, weights: &mut [Vec<f32>]) -> Result<(), JobError> {
    crate::error::check_len("Character morph weights", rig.meshes().len(), weights.len())?;
    for (mesh, out) in rig.meshes().iter().zip(weights) {
        let n = out.len();
        if n == 0 {
            continue;
        }
        out.iter_mut().for_each(|w| *w = 0.0);
        let mut total = 0.0;
        let mut tmp = [0f32; crate::morph::MAX_MORPH_TARGETS];
        for l in mixer
            .layers()
            .iter()
            .filter(|l| !l.is_additive() && l.weight > 0.0)
        {
            let channels = rig.morph_channels(l.player.clip());
            sample_weights(mesh, channels, l.player.time(), &mut tmp[..n])?;
            for (o, t) in out.iter_mut().zip(&tmp[..n]) {
                *o += l.weight * t;
            }
            total += l.weight;
        }
        if total > 0.0 {
            out.iter_mut().for_each(|w| *w /= total);
        } else {
            default_weights(mesh, out);
        }
    }
    Ok(())
}

/// To-root matrices of `locals` and every skin's palette: one fused pass when the only skin's
/// joints are the bones in order (M3D-shaped models), else to-root then each palette.
fn palettes_from(
    rig: &Rig,
    locals: &[Transform],
    to_root: &mut [Mat4],
    palettes: &mut [Vec<Mat4>],
) -> Result<(), JobError> {
    let parents = &rig.skeleton().parents;
    if rig.bones_are_joints()
        && let ([skin], [palette]) = (rig.skins(), &mut *palettes)
    {
        return model_and_palette(parents, locals, &skin.inverse_binds, to_root, palette);
    }
    local_to_model(parents, locals, Mat4::IDENTITY, to_root)?;
    for (skin, palette) in rig.skins().iter().zip(palettes) {
        skinning_matrices(to_root, &skin.joints, &skin.inverse_binds, palette)?;
    }
    Ok(())
}
