//! The runtime (playback) form of a mesh's skinning: vertices sorted by influence count.
//!
//! [`FastSkin::new`] sorts the vertices of a mesh into groups of 1, 2, 3 and 4 influences (a
//! stable sort, so each group keeps file order) and stores positions, normals, tangents,
//! joints and normalised weights in that order. The skinning loops are specialised per
//! group, need no per-vertex branching on weights, and write their output sequentially in
//! sorted order, so several threads can each take a contiguous range. [`FastSkin::order`]
//! maps a sorted vertex back to its file index ([`FastSkin::scatter`] does it for a whole
//! buffer, [`FastSkin::remap_indices`] rewrites an index buffer for the sorted order).
//! Results equal a one-vertex-at-a-time blend (the rule in [`crate::skin`]) up to rounding. Meshes with more than 4
//! influences use an 8-influence group.

use glam::{Mat4, Vec3, Vec4};

use crate::dual_quat::{normal_matrix, palette_is_similarity};
use crate::error::{JobError, check_len};
use crate::mesh::Mesh;
use crate::morph::SparseTarget;
use crate::skin::{SkinnedVertices, effective_weights};

/// A mesh's skinning data in sorted, grouped form (see the module note).
#[derive(Clone, Debug, Default)]
pub struct FastSkin {
    /// `order[i]` is the file index of sorted vertex `i`.
    pub order: Vec<u32>,
    /// End (exclusive) of the groups of 1, 2, 3, 4 and 5..8 influences, in sorted order.
    pub group_ends: [usize; 5],
    /// Positions with w = 1.
    pub(crate) positions: Vec<Vec4>,
    /// Normals with w = 0.
    pub(crate) normals: Vec<Vec4>,
    /// Tangent directions with w = 0; the handedness signs are in `tangent_w`.
    pub(crate) tangents: Vec<Vec4>,
    pub(crate) tangent_w: Vec<f32>,
    /// First 4 influences (unused slots: the first joint, weight 0).
    pub(crate) joints: Vec<[u16; 4]>,
    pub(crate) weights: Vec<[f32; 4]>,
    /// Influences 5..8 of the vertices of the 8-influence group (from `group_ends[3]`).
    pub(crate) joints_hi: Vec<[u16; 4]>,
    pub(crate) weights_hi: Vec<[f32; 4]>,
    pub(crate) max_joint: usize,
    /// Use the AVX2 + FMA kernels (detected at run time on x86-64).
    pub(crate) simd: bool,
    /// The mesh's morph targets in sorted order, moved vertices only.
    pub(crate) morphs: Vec<SparseTarget>,
}

/// Bind-pose inputs of a skinning kernel, in sorted order: the mesh's own or morphed ones.
#[derive(Clone, Copy)]
pub(crate) struct Src<'a> {
    pub positions: &'a [Vec4],
    pub normals: &'a [Vec4],
    pub tangents: &'a [Vec4],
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
        let get3 = |a: &[Vec3], v: usize, w: f32| a.get(v).copied().unwrap_or(Vec3::ZERO).extend(w);
        let hi = &order[group_ends[3]..];
        Self {
            positions: order
                .iter()
                .map(|v| get3(&mesh.positions, *v as usize, 1.0))
                .collect(),
            normals: order
                .iter()
                .map(|v| get3(&mesh.normals, *v as usize, 0.0))
                .collect(),
            tangents: order
                .iter()
                .map(|v| {
                    mesh.tangents
                        .get(*v as usize)
                        .map_or(Vec4::ZERO, |t| t.truncate().extend(0.0))
                })
                .collect(),
            tangent_w: order
                .iter()
                .map(|v| mesh.tangents.get(*v as usize).map_or(0.0, |t| t.w))
                .collect(),
            joints: order.iter().map(|v| first4(&inf[*v as usize].0)).collect(),
            weights: order.iter().map(|v| first4(&inf[*v as usize].1)).collect(),
            joints_hi: hi.iter().map(|v| last4(&inf[*v as usize].0)).collect(),
            weights_hi: hi.iter().map(|v| last4(&inf[*v as usize].1)).collect(),
            max_joint: inf.iter().flat_map(|x| x.0).max().unwrap_or(0) as usize,
            simd: simd_available(),
            morphs: mesh
                .morph_targets
                .iter()
                .map(|t| SparseTarget::new(t, &order))
                .collect(),
            order,
            group_ends,
        }
    }

    /// Bytes the full skinning job reads and writes per vertex (inputs, then outputs).
    pub const fn bytes_per_vertex() -> (usize, usize) {
        let read = size_of::<Vec4>() * 3
            + size_of::<f32>()
            + size_of::<[u16; 4]>()
            + size_of::<[f32; 4]>();
        (read, size_of::<Vec3>() * 2 + size_of::<Vec4>())
    }

    /// True when the AVX2 + FMA kernels are used.
    pub fn uses_simd(&self) -> bool {
        self.simd
    }

    /// Chooses the portable (SSE2 / glam) kernels even where AVX2 is available (for tests
    /// and benchmarks of both paths).
    pub fn force_portable(&mut self) {
        self.simd = false;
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
        // `start + len` may wrap for a hostile `start`: compare without adding.
        if start > self.len() || len > self.len() - start {
            return Err(JobError::Index {
                what: "FastSkin range end",
                index: start.saturating_add(len),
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
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `check` proved every joint index < palette.len() and the range in bounds;
            // `simd` is only set where AVX2 and FMA were detected.
            unsafe {
                avx2::skin::<false, false>(self, self.src(), palette, start, out, &mut [], &mut [])
            };
            return Ok(());
        }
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
        let exact = palette_is_similarity(palette);
        let src = self.src();
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: as in `skin_positions`; `check` also proved the output lengths.
            unsafe {
                avx2::skin::<true, false>(self, src, palette, start, positions, normals, tangents)
            };
            if !exact {
                // Non-uniform scale: normals again, by the inverse transpose.
                self.run(palette, start, n, |i, m| {
                    normals[i - start] = skin_normal(m, src.normals[i], false);
                });
            }
            return Ok(());
        }
        self.run(palette, start, n, |i, m| {
            let o = i - start;
            positions[o] = transform_point(m, src.positions[i]).truncate();
            normals[o] = skin_normal(m, src.normals[i], exact);
            tangents[o] = transform_vector(m, src.tangents[i])
                .truncate()
                .extend(self.tangent_w[i]);
        });
        Ok(())
    }

    /// Skins the whole mesh into `out` in the mesh's own (file) vertex order: positions, and
    /// normals and tangents where `out` has them (sized by [`SkinnedVertices::for_mesh`]);
    /// normals and tangents are not renormalised. The same kernels as
    /// [`FastSkin::skin_full`], writing each vertex where the index buffer expects it.
    /// Allocates nothing.
    pub fn skin_mesh_order(
        &self,
        palette: &[Mat4],
        out: &mut SkinnedVertices,
    ) -> Result<(), JobError> {
        let n = self.len();
        self.check(palette, 0, n, out.positions.len())?;
        for (what, len) in [
            ("FastSkin normals output", out.normals.len()),
            ("FastSkin tangents output", out.tangents.len()),
        ] {
            if len != 0 {
                check_len(what, n, len)?;
            }
        }
        self.scatter_linear(palette, self.src(), out);
        Ok(())
    }

    /// The mesh's own bind-pose inputs.
    pub(crate) fn src(&self) -> Src<'_> {
        Src {
            positions: &self.positions,
            normals: &self.normals,
            tangents: &self.tangents,
        }
    }

    /// Linear blend of every vertex from `src`, written in file order into `out` (checked
    /// by the caller: palette, lengths). Normals take the inverse-transpose path when the
    /// palette is not all similarities.
    pub(crate) fn scatter_linear(&self, palette: &[Mat4], src: Src<'_>, out: &mut SkinnedVertices) {
        let n = self.len();
        let exact = palette_is_similarity(palette);
        let (p, nn, t) = (&mut out.positions, &mut out.normals, &mut out.tangents);
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: the caller checked every joint < palette.len(); `order` is a
            // permutation of 0..n and every output has n entries or none (the scattered
            // writes are bounds-checked besides).
            unsafe { avx2::skin::<true, true>(self, src, palette, 0, p, nn, t) };
            if !exact && !nn.is_empty() {
                // Non-uniform scale: normals again, by the inverse transpose.
                self.run(palette, 0, n, |i, m| {
                    nn[self.order[i] as usize] = skin_normal(m, src.normals[i], false);
                });
            }
            return;
        }
        let (with_n, with_t) = (!nn.is_empty(), !t.is_empty());
        self.run(palette, 0, n, |i, m| {
            let o = self.order[i] as usize;
            p[o] = transform_point(m, src.positions[i]).truncate();
            if with_n {
                nn[o] = skin_normal(m, src.normals[i], exact);
            }
            if with_t {
                t[o] = transform_vector(m, src.tangents[i])
                    .truncate()
                    .extend(self.tangent_w[i]);
            }
        });
    }

    /// Calls `f(i, blended matrix columns)` for sorted vertices `start..start + n`, with a
    /// loop specialised for each influence count.
    #[inline(always)]
    pub(crate) fn run(
        &self,
        palette: &[Mat4],
        start: usize,
        n: usize,
        mut f: impl FnMut(usize, &[Vec4; 4]),
    ) {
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
                        let h = i - self.group_ends[3];
                        let a = blend::<4>(palette, &self.joints[i], &self.weights[i]);
                        let b = blend::<4>(palette, &self.joints_hi[h], &self.weights_hi[h]);
                        f(i, &[a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]])
                    }),
                }
            }
            lo = lo.max(hi);
        }
    }
}

fn first4<T: Copy>(x: &[T; 8]) -> [T; 4] {
    [x[0], x[1], x[2], x[3]]
}

fn last4<T: Copy>(x: &[T; 8]) -> [T; 4] {
    [x[4], x[5], x[6], x[7]]
}

/// Weighted sum of `K` skinning matrices (columns).
#[inline(always)]
fn blend<const K: usize>(palette: &[Mat4], j: &[u16; 4], w: &[f32; 4]) -> [Vec4; 4] {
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
fn transform_point(c: &[Vec4; 4], p: Vec4) -> Vec4 {
    c[0] * p.x + c[1] * p.y + c[2] * p.z + c[3]
}

#[inline(always)]
fn transform_vector(c: &[Vec4; 4], v: Vec4) -> Vec4 {
    c[0] * v.x + c[1] * v.y + c[2] * v.z
}

/// A normal under blended matrix `c`: by `c` itself when the palette is all similarities
/// (`exact`), else by its inverse transpose ([`normal_matrix`]).
#[inline(always)]
fn skin_normal(c: &[Vec4; 4], n: Vec4, exact: bool) -> Vec3 {
    if exact {
        transform_vector(c, n).truncate()
    } else {
        use glam::Vec3A;
        let a = glam::Mat3A::from_cols(
            Vec3A::from_vec4(c[0]),
            Vec3A::from_vec4(c[1]),
            Vec3A::from_vec4(c[2]),
        );
        Vec3::from(normal_matrix(&a) * Vec3A::from_vec4(n))
    }
}

/// True where the AVX2 + FMA kernels can run (x86-64 with both features).
pub fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
