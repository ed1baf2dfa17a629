//! The whole per-mesh deformation job of the runtime path: morph targets on the bind pose,
//! then linear blend or dual-quaternion skinning, on a [`FastSkin`].
//!
//! [`FastSkin::deform`] writes positions, normals and tangents in the mesh's own vertex
//! order. Morphs are added in sorted order into a [`DeformScratch`] the caller keeps (only
//! targets whose weight is non-zero, only the vertices each moves); with every weight zero
//! the mesh's own arrays are skinned directly. Linear blending uses the AVX2 kernels when
//! the palette is all similarities and the inverse-transpose normal path otherwise;
//! dual-quaternion skinning follows [`crate::dual_quat`].

use glam::{Mat4, Vec3, Vec3A, Vec4};

use crate::dual_quat::{DqJoint, blend, dq_palette};
use crate::error::{JobError, check_len};
use crate::fast_skin::{FastSkin, Src};
use crate::skin::SkinnedVertices;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// How skinning matrices are blended per vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Skinning {
    /// Linear blend skinning (the book's vertex blending).
    #[default]
    Linear,
    /// Dual-quaternion skinning with a separate stretch blend (see [`crate::dual_quat`]).
    DualQuaternion,
}

impl std::str::FromStr for Skinning {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lbs" | "linear" => Ok(Skinning::Linear),
            "dq" | "dual-quaternion" => Ok(Skinning::DualQuaternion),
            _ => Err(format!(
                "unknown skinning '{s}': expected 'lbs' (linear) or 'dq' (dual quaternion)"
            )),
        }
    }
}

/// Buffers [`FastSkin::deform`] reuses between calls (sized on first use, then never
/// reallocated for the same mesh and palette size).
#[derive(Clone, Debug, Default)]
pub struct DeformScratch {
    positions: Vec<Vec4>,
    normals: Vec<Vec4>,
    tangents: Vec<Vec4>,
    dq: Vec<DqJoint>,
}

impl DeformScratch {
    /// Scratch sized for `skin` and a palette of `joints` matrices (so that even the first
    /// call allocates nothing).
    pub fn for_skin(skin: &FastSkin, joints: usize) -> Self {
        let n = skin.len();
        Self {
            positions: vec![Vec4::ZERO; n],
            normals: vec![Vec4::ZERO; n],
            tangents: vec![Vec4::ZERO; n],
            dq: vec![DqJoint::default(); joints],
        }
    }
}

fn fit<T: Clone + Default>(v: &mut Vec<T>, n: usize) {
    if v.len() != n {
        v.resize(n, T::default());
    }
}

impl FastSkin {
    /// Number of morph targets the mesh had.
    pub fn morph_count(&self) -> usize {
        self.morphs.len()
    }

    /// Deforms the whole mesh into `out` in file order: `weights` (one per morph target, or
    /// empty for none) on the bind pose, then `method` with `palette`. Normals and tangents
    /// are not renormalised. Checks sizes and joints once; allocates nothing once `scratch`
    /// has grown to the mesh.
    pub fn deform(
        &self,
        palette: &[Mat4],
        weights: &[f32],
        method: Skinning,
        scratch: &mut DeformScratch,
        out: &mut SkinnedVertices,
    ) -> Result<(), JobError> {
        let n = self.len();
        if self.max_joint >= palette.len() && n > 0 {
            return Err(JobError::Index {
                what: "vertex joint",
                index: self.max_joint,
                len: palette.len(),
            });
        }
        check_len("deform output positions", n, out.positions.len())?;
        for (what, len) in [
            ("deform output normals", out.normals.len()),
            ("deform output tangents", out.tangents.len()),
        ] {
            if len != 0 {
                check_len(what, n, len)?;
            }
        }
        if !weights.is_empty() {
            check_len("deform morph weights", self.morphs.len(), weights.len())?;
        }
        if let Some(bad) = weights.iter().find(|w| !w.is_finite()) {
            return Err(JobError::Value {
                what: "deform morph weight (must be finite)",
                value: *bad,
            });
        }
        let morphed = weights.iter().any(|w| *w != 0.0);
        if morphed {
            fit(&mut scratch.positions, n);
            fit(&mut scratch.normals, n);
            fit(&mut scratch.tangents, n);
            scratch.positions.copy_from_slice(&self.positions);
            scratch.normals.copy_from_slice(&self.normals);
            scratch.tangents.copy_from_slice(&self.tangents);
            for (t, w) in self.morphs.iter().zip(weights) {
                if *w != 0.0 {
                    t.add(
                        *w,
                        &mut scratch.positions,
                        &mut scratch.normals,
                        &mut scratch.tangents,
                    );
                }
            }
        }
        let src = if morphed {
            Src {
                positions: &scratch.positions,
                normals: &scratch.normals,
                tangents: &scratch.tangents,
            }
        } else {
            self.src()
        };
        match method {
            Skinning::Linear => self.scatter_linear(palette, src, out),
            Skinning::DualQuaternion => {
                fit(&mut scratch.dq, palette.len());
                let stretched = dq_palette(palette, &mut scratch.dq)?;
                self.scatter_dq(&scratch.dq, stretched, src, out);
            }
        }
        Ok(())
    }

    fn scatter_dq(&self, dq: &[DqJoint], stretched: bool, src: Src<'_>, out: &mut SkinnedVertices) {
        let mut from = 0;
        #[cfg(target_arch = "x86_64")]
        if self.simd && !stretched {
            // SAFETY: `deform` checked every joint < palette.len() == dq.len() and the output
            // lengths; `simd` is only set where AVX2 and FMA were detected.
            unsafe { avx2::skin(self, dq, src, out) };
            from = self.group_ends[3];
        }
        let (p, nn, t) = (&mut out.positions, &mut out.normals, &mut out.tangents);
        let (with_n, with_t) = (!nn.is_empty(), !t.is_empty());
        let mut emit = |i: usize, b: crate::dual_quat::DqBlend| {
            let o = self.order[i] as usize;
            p[o] = Vec3::from(b.point(Vec3A::from_vec4(src.positions[i])));
            if with_n {
                nn[o] = Vec3::from(b.normal(Vec3A::from_vec4(src.normals[i])));
            }
            if with_t {
                t[o] = Vec3::from(b.tangent(Vec3A::from_vec4(src.tangents[i])))
                    .extend(self.tangent_w[i]);
            }
        };
        let ends = self.group_ends;
        let mut lo = 0;
        for (g, &hi) in ends.iter().enumerate() {
            for i in lo.max(from)..hi {
                let (j, w) = (&self.joints[i], &self.weights[i]);
                let b = if g < 4 {
                    blend(dq, &j[..=g], &w[..=g], stretched)
                } else {
                    let h = i - ends[3];
                    let (jh, wh) = (&self.joints_hi[h], &self.weights_hi[h]);
                    let js = [j[0], j[1], j[2], j[3], jh[0], jh[1], jh[2], jh[3]];
                    let ws = [w[0], w[1], w[2], w[3], wh[0], wh[1], wh[2], wh[3]];
                    blend(dq, &js, &ws, stretched)
                };
                emit(i, b);
            }
            lo = lo.max(hi);
        }
    }
}
