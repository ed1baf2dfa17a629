//! The runtime (playback) form of a mesh's skinning: vertices sorted by influence count.
//!
//! [`FastSkin::new`] sorts the vertices of a mesh into groups of 1, 2, 3 and 4 influences (a
//! stable sort, so each group keeps file order) and stores positions, normals, tangents,
//! joints and normalised weights in that order. The skinning loops are specialised per
//! group, need no per-vertex branching on weights, and write their output sequentially in
//! sorted order, so several threads can each take a contiguous range. [`FastSkin::order`]
//! maps a sorted vertex back to its file index ([`FastSkin::scatter`] does it for a whole
//! buffer, [`FastSkin::remap_indices`] rewrites an index buffer for the sorted order).
//! Results equal [`crate::skin::skin_mesh`] up to rounding. Meshes with more than 4
//! influences use an 8-influence group.

use glam::{Mat4, Vec3, Vec3A, Vec4};

use crate::error::{JobError, check_len};
use crate::mesh::Mesh;
use crate::skin::{SkinnedVertices, effective_weights};

/// A mesh's skinning data in sorted, grouped form (see the module note).
#[derive(Clone, Debug, Default)]
pub struct FastSkin {
    /// `order[i]` is the file index of sorted vertex `i`.
    pub order: Vec<u32>,
    /// End (exclusive) of the groups of 1, 2, 3, 4 and 5..8 influences, in sorted order.
    pub group_ends: [usize; 5],
    positions: Vec<Vec3A>,
    normals: Vec<Vec3A>,
    tangents: Vec<Vec4>,
    joints: Vec<[u16; 8]>,
    weights: Vec<[f32; 8]>,
    max_joint: usize,
}

impl FastSkin {
    /// Builds the sorted form of a skinned mesh (normals and tangents may be absent).
    pub fn new(mesh: &Mesh) -> Self {
        let n = mesh.vertex_count();
        let mut inf: Vec<([u16; 8], [f32; 8], usize)> = Vec::with_capacity(n);
        for v in 0..n {
            let mut pairs: Vec<(u16, f32)> = Vec::with_capacity(8);
            let w4 = mesh.weights.get(v).copied().unwrap_or([1.0, 0.0, 0.0, 0.0]);
            let j4 = mesh.joints.get(v).copied().unwrap_or([0; 4]);
            if let (Some(ej), Some(ew)) = (mesh.extra_joints.get(v), mesh.extra_weights.get(v)) {
                let sum: f32 = w4.iter().chain(ew).sum();
                let scale = if (sum - 1.0).abs() <= crate::skin::WEIGHT_SUM_TOLERANCE {
                    1.0
                } else if sum > 0.0 {
                    1.0 / sum
                } else {
                    0.0
                };
                pairs.extend(
                    j4.iter()
                        .zip(&w4)
                        .chain(ej.iter().zip(ew))
                        .map(|(j, w)| (*j, w * scale)),
                );
                if scale == 0.0 {
                    pairs = vec![(j4[0], 1.0)];
                }
            } else {
                let w = effective_weights(w4);
                pairs.extend(j4.iter().zip(&w).map(|(j, w)| (*j, *w)));
            }
            pairs.retain(|p| p.1 != 0.0);
            if pairs.is_empty() {
                pairs.push((j4[0], 1.0));
            }
            let k = pairs.len();
            let mut j = [0u16; 8];
            let mut w = [0f32; 8];
            for (i, p) in pairs.iter().enumerate() {
                j[i] = p.0;
                w[i] = p.1;
            }
            // For the 1..3 groups, unused slots repeat the first joint with weight 0.
            for slot in j.iter_mut().skip(k) {
                *slot = pairs[0].0;
            }
            inf.push((j, w, k));
        }
        let group = |k: usize| if k <= 4 { k - 1 } else { 4 };
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_by_key(|v| group(inf[*v as usize].2));
        let mut group_ends = [0usize; 5];
        for v in &order {
            group_ends[group(inf[*v as usize].2)] += 1;
        }
        for g in 1..5 {
            group_ends[g] += group_ends[g - 1];
        }
        let get3 = |a: &[Vec3], v: usize| a.get(v).copied().map(Vec3A::from).unwrap_or(Vec3A::ZERO);
        Self {
            positions: order
                .iter()
                .map(|v| get3(&mesh.positions, *v as usize))
                .collect(),
            normals: order
                .iter()
                .map(|v| get3(&mesh.normals, *v as usize))
                .collect(),
            tangents: order
                .iter()
                .map(|v| {
                    mesh.tangents
                        .get(*v as usize)
                        .copied()
                        .unwrap_or(Vec4::ZERO)
                })
                .collect(),
            joints: order.iter().map(|v| inf[*v as usize].0).collect(),
            weights: order.iter().map(|v| inf[*v as usize].1).collect(),
            max_joint: inf.iter().flat_map(|x| x.0).max().unwrap_or(0) as usize,
            order,
            group_ends,
        }
    }

    /// Bytes the full skinning job reads and writes per vertex (inputs, then outputs).
    pub const fn bytes_per_vertex() -> (usize, usize) {
        let read = size_of::<Vec3A>() * 2
            + size_of::<Vec4>()
            + size_of::<[u16; 8]>()
            + size_of::<[f32; 8]>();
        (read, size_of::<Vec3>() * 2 + size_of::<Vec4>())
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True for a mesh without vertices.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Output buffers for this mesh, in sorted order.
    pub fn output(&self) -> SkinnedVertices {
        SkinnedVertices {
            positions: vec![Vec3::ZERO; self.len()],
            normals: vec![Vec3::ZERO; self.len()],
            tangents: vec![Vec4::ZERO; self.len()],
        }
    }

    /// Rewrites a triangle index buffer (file vertex indices) for the sorted order.
    pub fn remap_indices(&self, indices: &[u32]) -> Vec<u32> {
        let mut inverse = vec![0u32; self.len()];
        for (sorted, file) in self.order.iter().enumerate() {
            inverse[*file as usize] = sorted as u32;
        }
        indices.iter().map(|i| inverse[*i as usize]).collect()
    }

    /// Copies sorted-order values into file order: `file[order[i]] = sorted[i]`.
    pub fn scatter<T: Copy>(&self, sorted: &[T], file: &mut [T]) {
        for (v, o) in sorted.iter().zip(&self.order) {
            file[*o as usize] = *v;
        }
    }

    fn check(
        &self,
        palette: &[Mat4],
        start: usize,
        len: usize,
        out: usize,
    ) -> Result<(), JobError> {
        if self.max_joint >= palette.len() && !self.is_empty() {
            return Err(JobError::Index {
                what: "vertex joint",
                index: self.max_joint,
                len: palette.len(),
            });
        }
        check_len("FastSkin output", len, out)?;
        if start + len > self.len() {
            return Err(JobError::Index {
                what: "FastSkin range end",
                index: start + len,
                len: self.len(),
            });
        }
        Ok(())
    }

    /// Skins positions only, sorted vertices `start..start + out.len()`, into `out`.
    pub fn skin_positions(
        &self,
        palette: &[Mat4],
        start: usize,
        out: &mut [Vec3],
    ) -> Result<(), JobError> {
        self.check(palette, start, out.len(), out.len())?;
        self.run(palette, start, out.len(), |i, m| {
            out[i - start] = transform_point(m, self.positions[i]).truncate();
        });
        Ok(())
    }

    /// Skins positions, normals and tangents (w kept) of sorted vertices `start..start + n`
    /// into the first `n` entries of each output slice; normals and tangents are not
    /// renormalised. Allocates nothing.
    pub fn skin_full(
        &self,
        palette: &[Mat4],
        start: usize,
        positions: &mut [Vec3],
        normals: &mut [Vec3],
        tangents: &mut [Vec4],
    ) -> Result<(), JobError> {
        let n = positions.len();
        self.check(palette, start, n, normals.len().min(tangents.len()))?;
        self.run(palette, start, n, |i, m| {
            let o = i - start;
            positions[o] = transform_point(m, self.positions[i]).truncate();
            normals[o] = transform_vector(m, self.normals[i]).truncate();
            let t = self.tangents[i];
            tangents[o] = transform_vector(m, Vec3A::from(t.truncate()))
                .truncate()
                .extend(t.w);
        });
        Ok(())
    }

    /// Calls `f(i, blended matrix columns)` for sorted vertices `start..start + n`, with a
    /// loop specialised for each influence count.
    #[inline(always)]
    fn run(&self, palette: &[Mat4], start: usize, n: usize, mut f: impl FnMut(usize, &[Vec4; 4])) {
        let end = start + n;
        let mut lo = start;
        for (g, &ge) in self.group_ends.iter().enumerate() {
            let hi = ge.min(end);
            if lo < hi {
                match g {
                    0 => (lo..hi).for_each(|i| {
                        f(i, &blend::<1>(palette, &self.joints[i], &self.weights[i]))
                    }),
                    1 => (lo..hi).for_each(|i| {
                        f(i, &blend::<2>(palette, &self.joints[i], &self.weights[i]))
                    }),
                    2 => (lo..hi).for_each(|i| {
                        f(i, &blend::<3>(palette, &self.joints[i], &self.weights[i]))
                    }),
                    3 => (lo..hi).for_each(|i| {
                        f(i, &blend::<4>(palette, &self.joints[i], &self.weights[i]))
                    }),
                    _ => (lo..hi).for_each(|i| {
                        f(i, &blend::<8>(palette, &self.joints[i], &self.weights[i]))
                    }),
                }
            }
            lo = lo.max(hi);
        }
    }
}

/// Weighted sum of `K` skinning matrices (columns).
#[inline(always)]
fn blend<const K: usize>(palette: &[Mat4], j: &[u16; 8], w: &[f32; 8]) -> [Vec4; 4] {
    let m = &palette[j[0] as usize];
    let w0 = Vec4::splat(w[0]);
    let mut c = [m.x_axis * w0, m.y_axis * w0, m.z_axis * w0, m.w_axis * w0];
    for k in 1..K {
        let m = &palette[j[k] as usize];
        let wk = Vec4::splat(w[k]);
        c[0] += m.x_axis * wk;
        c[1] += m.y_axis * wk;
        c[2] += m.z_axis * wk;
        c[3] += m.w_axis * wk;
    }
    c
}

#[inline(always)]
fn transform_point(c: &[Vec4; 4], p: Vec3A) -> Vec4 {
    c[0] * p.x + c[1] * p.y + c[2] * p.z + c[3]
}

#[inline(always)]
fn transform_vector(c: &[Vec4; 4], v: Vec3A) -> Vec4 {
    c[0] * v.x + c[1] * v.y + c[2] * v.z
}
