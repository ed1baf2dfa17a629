//! Per-instance buffers and the whole per-frame chain: sample (or a [`crate::Mixer`]'s
//! blend) → to-root → palette → skin, on the runtime path ([`Rig`]'s animations and
//! [`crate::fast_skin::FastSkin`]s).

use glam::Mat4;

use crate::deform::{DeformScratch, Skinning};
use crate::error::JobError;
use crate::morph::{MorphChannel, any_active, default_weights, morph_mesh, sample_weights};
use crate::pose::{local_to_model, skinning_matrices};
use crate::rig::{Rig, RigId};
use crate::sample::Cursor;
use crate::skin::SkinnedVertices;
use crate::transform::Transform;

/// Everything one character instance needs per frame, allocated once for a model.
#[derive(Clone, Debug, Default)]
pub struct Frame {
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
    /// Sampling cursor for [`Frame::pose`] (room for any animation of the model).
    pub cursor: Cursor,
    /// Morph-target weights per mesh (one per target; the defaults until a clip sets them).
    pub morph_weights: Vec<Vec<f32>>,
    /// How [`Frame::skin`] blends (linear by default; a per-instance choice).
    pub skinning: Skinning,
    /// Scratch of the deformation job, per mesh.
    scratch: Vec<DeformScratch>,
    /// The rig these buffers are sized for.
    rig: RigId,
}

impl Frame {
    /// Buffers sized for `rig`'s characters (it refuses any other rig).
    pub fn new(rig: &Rig) -> Self {
        let mut f = Self::default();
        f.size_for(rig, true);
        f
    }

    fn size_for(&mut self, rig: &Rig, vertices: bool) {
        let bones = rig.skeleton().len();
        *self = Self {
            locals: rig.skeleton().rest.clone(),
            to_root: vec![Mat4::IDENTITY; bones],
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
            cursor: Cursor::with_lines(3 * bones),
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
            rig: rig.id(),
        };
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
    /// skins): [`Frame::skin`] refuses such a frame.
    pub fn posing_only(rig: &Rig) -> Self {
        let mut f = Self {
            skinned: Vec::new(),
            ..Self::default()
        };
        f.size_for(rig, false);
        f
    }

    /// Samples animation `clip` of `rig` at `t` (or the rest pose for `None`) and computes the
    /// to-root matrices and every skin's palette. Allocates nothing after the first call.
    pub fn pose(&mut self, rig: &Rig, clip: Option<usize>, t: f32) -> Result<(), JobError> {
        rig.check_handle("Frame", self.rig)?;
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

    /// Sets [`Frame::morph_weights`] from the weight channels of a clip at `t` (each mesh's
    /// defaults where no channel drives its node). Allocates nothing.
    pub fn sample_morph_weights(
        &mut self,
        rig: &Rig,
        channels: &[MorphChannel],
        t: f32,
    ) -> Result<(), JobError> {
        crate::error::check_len(
            "Frame morph weights",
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

    /// Sets [`Frame::morph_weights`] from a mixer's normal layers: each layer's clip sampled
    /// at its player's time (the mesh's defaults where its clip has no channel for it),
    /// averaged by layer weight; additive layers do not move morph weights. Allocates
    /// nothing.
    pub fn morph_weights_from_mixer(
        &mut self,
        rig: &Rig,
        mixer: &crate::Mixer,
    ) -> Result<(), JobError> {
        crate::error::check_len(
            "Frame morph weights",
            rig.meshes().len(),
            self.morph_weights.len(),
        )?;
        for (mesh, out) in rig.meshes().iter().zip(&mut self.morph_weights) {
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

    /// Computes the to-root matrices and every skin's palette from [`Frame::locals`] as they
    /// are (after a blend written into them, say). Allocates nothing.
    pub fn pose_from_locals(&mut self, rig: &Rig) -> Result<(), JobError> {
        rig.check_handle("Frame", self.rig)?;
        local_to_model(
            &rig.skeleton().parents,
            &self.locals,
            Mat4::IDENTITY,
            &mut self.to_root,
        )?;
        for (skin, palette) in rig.skins().iter().zip(&mut self.palettes) {
            skinning_matrices(&self.to_root, &skin.joints, &skin.inverse_binds, palette)?;
        }
        Ok(())
    }

    /// Skins every mesh with its skin's palette (rigid meshes are copied), into model space,
    /// or into the mesh node's space for meshes placed at a node, in each mesh's own vertex
    /// order. With `normalize`, normals and tangents are renormalised. Allocates nothing.
    pub fn skin(&mut self, rig: &Rig, normalize: bool) -> Result<(), JobError> {
        rig.check_handle("Frame", self.rig)?;
        crate::error::check_len(
            "Frame::skin rig meshes",
            rig.meshes().len(),
            rig.fast_skins().len(),
        )?;
        crate::error::check_len(
            "Frame::skin outputs (a Frame::posing_only frame has none)",
            rig.meshes().len(),
            self.skinned.len(),
        )?;
        crate::error::check_len(
            "Frame::skin morph weights",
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
                            what: "Frame::skin rig mesh vertices",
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

    /// [`Frame::pose`] then [`Frame::skin`].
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
