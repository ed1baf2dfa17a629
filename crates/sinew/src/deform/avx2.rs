//! The AVX2 + FMA dual-quaternion kernel for palettes without stretch: per vertex, the
//! joints' (real | dual) halves are one 256-bit load each and blend with one FMA each (the
//! weight's sign taken from a 4-lane dot product with the first joint's rotation); the
//! blend is normalised with a refined reciprocal square root, turned into a rotation matrix
//! and translation, and applied like a linear-blend matrix
//! ([`crate::fast_skin::avx2::apply`]).

use std::arch::x86_64::*;

use glam::Vec4;

use crate::dual_quat::DqJoint;
use crate::fast_skin::avx2::{apply, store3_exact};
use crate::fast_skin::{FastSkin, Src};
use crate::skin::SkinnedVertices;

/// Floats from one [`DqJoint`] to the next.
const STRIDE: usize = size_of::<DqJoint>() / 4;

/// `a · b` in every lane (two shuffles and adds: cheaper than `dpps` on current cores).
#[inline(always)]
unsafe fn dot4(a: __m128, b: __m128) -> __m128 {
    // SAFETY: SSE is part of x86-64; AVX is enabled by the caller.
    unsafe {
        let m = _mm_mul_ps(a, b);
        let s = _mm_add_ps(m, _mm_shuffle_ps(m, m, 0b1011_0001));
        _mm_add_ps(s, _mm_shuffle_ps(s, s, 0b0100_1110))
    }
}

/// The unit (real | dual) blend of `K` joints.
///
/// # Safety
/// AVX2 and FMA must be available; every `j[k]` must index `dq` (`pal` is its start).
#[inline(always)]
unsafe fn blend<const K: usize>(pal: *const f32, j: &[u16; 4], w: &[f32; 4]) -> __m256 {
    // SAFETY (whole function): the caller guarantees j[k] < dq.len(), so the 8 floats at
    // pal + STRIDE * j[k] (real, then dual) are inside the palette; loads are unaligned.
    unsafe {
        let first = _mm256_loadu_ps(pal.add(STRIDE * j[0] as usize));
        let q0 = _mm256_castps256_ps128(first);
        let mut acc = _mm256_mul_ps(first, _mm256_set1_ps(w[0]));
        let sign = _mm_set1_ps(-0.0);
        for k in 1..K {
            let rd = _mm256_loadu_ps(pal.add(STRIDE * j[k] as usize));
            let d = dot4(_mm256_castps256_ps128(rd), q0);
            let wk = _mm_xor_ps(_mm_set1_ps(w[k]), _mm_and_ps(d, sign));
            acc = _mm256_fmadd_ps(rd, _mm256_set_m128(wk, wk), acc);
        }
        let real = _mm256_castps256_ps128(acc);
        let n2 = dot4(real, real);
        // One Newton step on the estimate: 1/sqrt to about 23 bits.
        let e = _mm_rsqrt_ps(n2);
        let e = _mm_mul_ps(
            _mm_mul_ps(_mm_set1_ps(0.5), e),
            _mm_fnmadd_ps(_mm_mul_ps(n2, e), e, _mm_set1_ps(3.0)),
        );
        _mm256_mul_ps(acc, _mm256_set_m128(e, e))
    }
}

/// Lane shuffle of one vector (`_mm_shuffle_ps(v, v, …)` with lanes named in order).
macro_rules! swz {
    ($v:expr, $a:literal, $b:literal, $c:literal, $d:literal) => {
        _mm_shuffle_ps::<{ $a | ($b << 2) | ($c << 4) | ($d << 6) }>($v, $v)
    };
}

/// The matrix halves ([c0 | c1], [c2 | t]) of a unit dual quaternion (real | dual), all in
/// registers: rotation columns from the products of `q` with `2q`, translation
/// `2 (w d − d_w q + q × d)`.
///
/// # Safety
/// AVX2 and FMA must be available.
#[inline(always)]
unsafe fn to_matrix(rd: __m256) -> (__m256, __m256) {
    // SAFETY: AVX2 and FMA are enabled by the caller; everything stays in registers.
    unsafe {
        let q = _mm256_castps256_ps128(rd);
        let d = _mm256_extractf128_ps(rd, 1);
        let q2 = _mm_add_ps(q, q);
        let sq = _mm_mul_ps(q, q2); // 2xx 2yy 2zz 2ww
        // 1 - (yy + zz), 1 - (xx + zz), 1 - (xx + yy)
        let diag = _mm_sub_ps(
            _mm_set1_ps(1.0),
            _mm_add_ps(swz!(sq, 1, 0, 0, 3), swz!(sq, 2, 2, 1, 3)),
        );
        let a = _mm_mul_ps(swz!(q, 0, 0, 1, 3), swz!(q2, 1, 2, 2, 3)); // 2xy 2xz 2yz
        let w = swz!(q, 3, 3, 3, 3);
        let bb = _mm_mul_ps(w, swz!(q2, 2, 1, 0, 3)); // 2wz 2wy 2wx
        let p = _mm_add_ps(a, bb); // xy+wz xz+wy yz+wx
        let m = _mm_sub_ps(a, bb); // xy-wz xz-wy yz-wx
        let zero = _mm_setzero_ps();
        // c0 = (diag.x, p.x, m.y, 0)
        let c0 = _mm_unpacklo_ps(diag, p);
        let c0 = _mm_blend_ps::<0b0100>(c0, swz!(m, 0, 0, 1, 0));
        let c0 = _mm_blend_ps::<0b1000>(c0, zero);
        // c1 = (m.x, diag.y, p.z, 0)
        let c1 = _mm_blend_ps::<0b0010>(m, diag);
        let c1 = _mm_blend_ps::<0b0100>(c1, p);
        let c1 = _mm_blend_ps::<0b1000>(c1, zero);
        // c2 = (p.y, m.z, diag.z, 0)
        let c2 = _mm_blend_ps::<0b0010>(swz!(p, 1, 1, 1, 1), swz!(m, 2, 2, 2, 2));
        let c2 = _mm_blend_ps::<0b0100>(c2, diag);
        let c2 = _mm_blend_ps::<0b1000>(c2, zero);
        // t = 2 (w d - dw q + q × d), w = 1
        let cross = _mm_fmsub_ps(
            swz!(q, 1, 2, 0, 3),
            swz!(d, 2, 0, 1, 3),
            _mm_mul_ps(swz!(q, 2, 0, 1, 3), swz!(d, 1, 2, 0, 3)),
        );
        let dw = swz!(d, 3, 3, 3, 3);
        let t = _mm_fmadd_ps(w, d, _mm_fnmadd_ps(dw, q, cross));
        let t = _mm_add_ps(t, t);
        let t = _mm_blend_ps::<0b1000>(t, _mm_set1_ps(1.0));
        (_mm256_set_m128(c1, c0), _mm256_set_m128(t, c2))
    }
}

/// Groups of 1 to 4 influences (sorted vertices `0..group_ends[3]`) of `skin`, from `src`,
/// written in file order into `out`.
///
/// # Safety
/// AVX2 and FMA must be available; every joint index of `skin` must index `dq`; `out`'s
/// positions hold the mesh's vertices, its normals and tangents as many or none.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn skin(
    skin: &FastSkin,
    dq: &[DqJoint],
    src: Src<'_>,
    out: &mut SkinnedVertices,
) {
    let pal = dq.as_ptr() as *const f32;
    let (p, nn, t) = (&mut out.positions, &mut out.normals, &mut out.tangents);
    let (with_n, with_t) = (!nn.is_empty(), !t.is_empty());
    let mut lo = 0;
    for (g, &hi) in skin.group_ends[..4].iter().enumerate() {
        for i in lo..hi {
            let (j, w) = (&skin.joints[i], &skin.weights[i]);
            // SAFETY: forwarded from this function's contract; indexing is bounds-checked.
            unsafe {
                let rd = match g {
                    0 => blend::<1>(pal, j, w),
                    1 => blend::<2>(pal, j, w),
                    2 => blend::<3>(pal, j, w),
                    _ => blend::<4>(pal, j, w),
                };
                let (a, b) = to_matrix(rd);
                let o = skin.order[i] as usize;
                store3_exact(p, o, apply(a, b, &src.positions[i]));
                if with_n {
                    store3_exact(nn, o, apply(a, b, &src.normals[i]));
                }
                if with_t {
                    let tv = apply(a, b, &src.tangents[i]);
                    let tv = _mm_blend_ps(tv, _mm_set1_ps(skin.tangent_w[i]), 0b1000);
                    let tout: &mut Vec4 = &mut t[o];
                    _mm_storeu_ps(tout as *mut Vec4 as *mut f32, tv);
                }
            }
        }
        lo = lo.max(hi);
    }
}
