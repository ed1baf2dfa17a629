//! Morph targets (blend shapes): per-vertex offsets added to a mesh's bind pose, weighted,
//! before skinning (glTF's `targets`, `weights` and `weights` animation channels).
//!
//! A morphed vertex is `p + Σ w_t · Δp_t` (and the same for normals and tangent directions;
//! tangent handedness w is kept), in the mesh's own space, then skinned as usual. Weights are
//! not clamped (glTF allows any value) and a target whose weight is 0 costs nothing.

use glam::{Vec3, Vec4};
use thiserror::Error;

use crate::clip::{Interpolation, KeyError, validate_times};
use crate::error::{JobError, check_len};
use crate::interpolate::{Segment, find_segment};
use crate::mesh::{Mesh, Shared};

/// Most morph targets one mesh may have (loaders refuse more; the GPU paths hold this many
/// weights per mesh and instance).
pub const MAX_MORPH_TARGETS: usize = 64;

/// One blend shape of a mesh: offsets from the bind pose in the mesh's space. Each array is
/// empty (the target leaves that attribute alone) or has one entry per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    /// The target's name (glTF `mesh.extras.targetNames`), or empty.
    pub name: String,
    /// Position offsets.
    pub positions: Shared<Vec3>,
    /// Normal offsets.
    pub normals: Shared<Vec3>,
    /// Tangent direction offsets (xyz; the handedness sign is not morphed).
    pub tangents: Shared<Vec3>,
}

/// Animated weights of the morph targets of the meshes placed at one node (glTF's `weights`
/// channel path): `targets` values per key, three groups per key for cubic splines
/// (in-tangents, values, out-tangents), key times in seconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphChannel {
    /// Bone (node) whose meshes the weights drive ([`Mesh::node`]).
    pub node: usize,
    /// Weights per key (the morph target count of the node's mesh).
    pub targets: usize,
    /// How to interpolate between keys.
    pub interpolation: Interpolation,
    /// Key times, strictly increasing.
    pub times: Vec<f32>,
    /// `targets` weights per key (`3 * targets` for cubic splines), key after key.
    pub values: Vec<f32>,
}

/// What is wrong with a morph channel.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MorphError {
    /// The channel drives a node past the skeleton's end.
    #[error("node {node} >= bone count {bones}")]
    Node {
        /// The node.
        node: usize,
        /// Bones in the skeleton.
        bones: usize,
    },
    /// More targets than [`MAX_MORPH_TARGETS`].
    #[error("{targets} morph targets (at most {MAX_MORPH_TARGETS})")]
    TooMany {
        /// The count.
        targets: usize,
    },
    /// The keys are invalid.
    #[error("{0}")]
    Keys(#[from] KeyError),
}

impl MorphChannel {
    /// Number of keys.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True without keys.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// `(first, last)` key time, if any.
    pub fn time_range(&self) -> Option<(f32, f32)> {
        Some((*self.times.first()?, *self.times.last()?))
    }

    /// Checks the node, the value count and that times are finite, in range and strictly
    /// increasing, and values finite.
    pub fn validate(&self, bones: usize) -> Result<(), MorphError> {
        if self.node >= bones {
            return Err(MorphError::Node {
                node: self.node,
                bones,
            });
        }
        if self.targets > MAX_MORPH_TARGETS {
            return Err(MorphError::TooMany {
                targets: self.targets,
            });
        }
        let per_key = self.targets
            * if self.interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
        if self.values.len() != per_key * self.times.len() {
            return Err(KeyError::Values {
                values: self.values.len(),
                keys: self.times.len(),
                expected: per_key * self.times.len(),
            }
            .into());
        }
        validate_times(&self.times)?;
        if !self.values.iter().all(|v| v.is_finite()) {
            return Err(KeyError::ValueNotFinite.into());
        }
        Ok(())
    }

    /// The weights at `t` into `out[..targets]` (entries past `targets` are left alone):
    /// clamped outside the keys, lerped, held (step) or Hermite-interpolated between them.
    pub fn sample(&self, t: f32, out: &mut [f32]) {
        let k = self.targets.min(out.len());
        if self.times.is_empty() || k == 0 {
            return;
        }
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let stride = if cubic {
            3 * self.targets
        } else {
            self.targets
        };
        let value = |key: usize, i: usize| {
            self.values[key * stride + if cubic { self.targets } else { 0 } + i]
        };
        match find_segment(&self.times, t) {
            Segment::First => (0..k).for_each(|i| out[i] = value(0, i)),
            Segment::Last => (0..k).for_each(|i| out[i] = value(self.times.len() - 1, i)),
            Segment::Between(key, s) => match self.interpolation {
                Interpolation::Step => (0..k).for_each(|i| out[i] = value(key, i)),
                Interpolation::Linear => (0..k).for_each(|i| {
                    let (a, b) = (value(key, i), value(key + 1, i));
                    out[i] = a + (b - a) * s;
                }),
                Interpolation::CubicSpline => {
                    let dt = self.times[key + 1] - self.times[key];
                    let (s2, s3) = (s * s, s * s * s);
                    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                    let h10 = (s3 - 2.0 * s2 + s) * dt;
                    let h01 = -2.0 * s3 + 3.0 * s2;
                    let h11 = (s3 - s2) * dt;
                    let n = self.targets;
                    for (i, o) in out.iter_mut().enumerate().take(k) {
                        let a = key * stride;
                        let b = (key + 1) * stride;
                        // Key layout: in-tangents, values, out-tangents.
                        *o = h00 * self.values[a + n + i]
                            + h10 * self.values[a + 2 * n + i]
                            + h01 * self.values[b + n + i]
                            + h11 * self.values[b + i];
                    }
                }
            },
        }
    }
}

/// The morph weights of `mesh` at time `t` of a clip whose weight channels are `channels`:
/// the mesh's default weights, overridden by the channel driving the mesh's node, if any.
/// `out` must have one entry per morph target. Allocates nothing.
pub fn sample_weights(
    mesh: &Mesh,
    channels: &[MorphChannel],
    t: f32,
    out: &mut [f32],
) -> Result<(), JobError> {
    check_len("sample_weights output", mesh.morph_targets.len(), out.len())?;
    default_weights(mesh, out);
    if let Some(c) = mesh
        .node
        .and_then(|n| channels.iter().rev().find(|c| c.node == n))
    {
        c.sample(t, out);
    }
    Ok(())
}

/// The mesh's default weights into `out` (zero where the mesh gives none).
pub fn default_weights(mesh: &Mesh, out: &mut [f32]) {
    for (i, o) in out.iter_mut().enumerate() {
        *o = mesh.morph_weights.get(i).copied().unwrap_or(0.0);
    }
}

/// True when any weight is non-zero (the morph has an effect).
pub fn any_active(weights: &[f32]) -> bool {
    weights.iter().any(|w| *w != 0.0)
}

/// The reference morph (dense, one vertex at a time; the tests' oracle): the bind pose of
/// `mesh` with `weights` applied, into `positions`, `normals` and `tangents` (each sized like
/// the mesh's array, tangent w copied). Allocates nothing.
pub fn morph_mesh(
    mesh: &Mesh,
    weights: &[f32],
    positions: &mut [Vec3],
    normals: &mut [Vec3],
    tangents: &mut [Vec4],
) -> Result<(), JobError> {
    check_len(
        "morph_mesh weights",
        mesh.morph_targets.len(),
        weights.len(),
    )?;
    check_len(
        "morph_mesh positions",
        mesh.positions.len(),
        positions.len(),
    )?;
    check_len("morph_mesh normals", mesh.normals.len(), normals.len())?;
    check_len("morph_mesh tangents", mesh.tangents.len(), tangents.len())?;
    positions.copy_from_slice(&mesh.positions);
    normals.copy_from_slice(&mesh.normals);
    tangents.copy_from_slice(&mesh.tangents);
    for (t, &w) in mesh.morph_targets.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        for (p, d) in positions.iter_mut().zip(t.positions.iter()) {
            *p += *d * w;
        }
        for (n, d) in normals.iter_mut().zip(t.normals.iter()) {
            *n += *d * w;
        }
        for (x, d) in tangents.iter_mut().zip(t.tangents.iter()) {
            *x += (*d * w).extend(0.0);
        }
    }
    Ok(())
}

/// One target in a skinning job's vertex order, keeping only the vertices it moves.
#[derive(Clone, Debug, Default)]
pub struct SparseTarget {
    /// Vertex indices (in the job's order), increasing.
    pub vertices: Vec<u32>,
    /// Position offsets (w = 0).
    pub positions: Vec<Vec4>,
    /// Normal offsets (w = 0); empty when the target has none.
    pub normals: Vec<Vec4>,
    /// Tangent offsets (w = 0); empty when the target has none.
    pub tangents: Vec<Vec4>,
}

impl SparseTarget {
    /// The vertices of `target` that it moves, renumbered by `order` (`order[i]` is the mesh
    /// vertex at position `i` of the job's order).
    pub fn new(target: &MorphTarget, order: &[u32]) -> Self {
        let get = |a: &Shared<Vec3>, v: usize| a.get(v).copied().unwrap_or(Vec3::ZERO);
        let mut s = SparseTarget::default();
        let (with_n, with_t) = (!target.normals.is_empty(), !target.tangents.is_empty());
        for (i, &v) in order.iter().enumerate() {
            let v = v as usize;
            let (p, n, t) = (
                get(&target.positions, v),
                get(&target.normals, v),
                get(&target.tangents, v),
            );
            if p != Vec3::ZERO || n != Vec3::ZERO || t != Vec3::ZERO {
                s.vertices.push(i as u32);
                s.positions.push(p.extend(0.0));
                if with_n {
                    s.normals.push(n.extend(0.0));
                }
                if with_t {
                    s.tangents.push(t.extend(0.0));
                }
            }
        }
        s
    }

    /// Adds `w` times the offsets to `positions`, `normals` and `tangents` (indexed by the
    /// job's vertex order; `normals`/`tangents` may be empty to skip them).
    #[inline]
    pub fn add(&self, w: f32, positions: &mut [Vec4], normals: &mut [Vec4], tangents: &mut [Vec4]) {
        let wv = Vec4::splat(w);
        for (v, d) in self.vertices.iter().zip(&self.positions) {
            positions[*v as usize] += *d * wv;
        }
        if !normals.is_empty() {
            for (v, d) in self.vertices.iter().zip(&self.normals) {
                normals[*v as usize] += *d * wv;
            }
        }
        if !tangents.is_empty() {
            for (v, d) in self.vertices.iter().zip(&self.tangents) {
                tangents[*v as usize] += *d * wv;
            }
        }
    }
}
