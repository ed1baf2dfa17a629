//! AVX2 + FMA kernels of [`super::FastSkin`]: a skinning matrix is two 256-bit halves
//! (columns 0|1 and 2|3); blending is 2 FMAs per influence, and each attribute is two lane
//! permutes, one multiply, one FMA and one 128-bit add.

use std::arch::x86_64::*;

use glam::{Mat4, Vec3, Vec4};

use super::{FastSkin, Src};

#[inline(always)]
unsafe fn blend<const K: usize>(pal: *const f32, j: &[u16; 4], w: &[f32; 4]) -> (__m256, __m256) {
    // SAFETY (whole function): the caller guarantees every j[k] < palette length, so
    // pal + 16 * j[k] .. + 16 is inside the palette; loads are unaligned.
    unsafe {
        let m = pal.add(16 * j[0] as usize);
        let w0 = _mm256_set1_ps(w[0]);
        let mut a = _mm256_mul_ps(_mm256_loadu_ps(m), w0);
        let mut b = _mm256_mul_ps(_mm256_loadu_ps(m.add(8)), w0);
        for k in 1..K {
            let m = pal.add(16 * j[k] as usize);
            let wk = _mm256_set1_ps(w[k]);
            a = _mm256_fmadd_ps(_mm256_loadu_ps(m), wk, a);
            b = _mm256_fmadd_ps(_mm256_loadu_ps(m.add(8)), wk, b);
        }
        (a, b)
    }
}

/// `(a, b)` applied to `v` (w = 1 for points, 0 for vectors): x·c0 + y·c1 + z·c2 + w·c3.
#[inline(always)]
pub(crate) unsafe fn apply(a: __m256, b: __m256, v: &Vec4) -> __m128 {
    // SAFETY: `v` is 16 readable bytes (a Vec4); the load is unaligned, since glam's
    // `Vec4` is only 4-byte aligned when any crate enables `glam/scalar-math`. AVX2 is
    // enabled by the caller.
    unsafe {
        let vv = _mm256_broadcast_ps(&_mm_loadu_ps(v as *const Vec4 as *const f32));
        let xy = _mm256_permutevar8x32_ps(vv, _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1));
        let zw = _mm256_permutevar8x32_ps(vv, _mm256_setr_epi32(2, 2, 2, 2, 3, 3, 3, 3));
        let r = _mm256_fmadd_ps(a, xy, _mm256_mul_ps(b, zw));
        _mm_add_ps(_mm256_castps256_ps128(r), _mm256_extractf128_ps(r, 1))
    }
}

/// Writes the xyz lanes of `v` to `out[o]`: as one 16-byte store when `out[o + 1]` exists
/// (its first 4 bytes are overwritten now and rewritten by the next vertex), else as
/// three floats.
#[inline(always)]
unsafe fn store3(out: &mut [Vec3], o: usize, v: __m128) {
    if o + 1 < out.len() {
        // SAFETY: 16 bytes from out[o] stay inside out[o..o + 2], which exists.
        unsafe { _mm_storeu_ps(out.as_mut_ptr().add(o) as *mut f32, v) };
    } else {
        let mut t = [0f32; 4];
        // SAFETY: `t` has room for 4 floats.
        unsafe { _mm_storeu_ps(t.as_mut_ptr(), v) };
        out[o] = Vec3::new(t[0], t[1], t[2]);
    }
}

/// Writes the xyz lanes of `v` to `out[o]` exactly (12 bytes; for scattered writes).
#[inline(always)]
pub(crate) unsafe fn store3_exact(out: &mut [Vec3], o: usize, v: __m128) {
    let mut t = [0f32; 4];
    // SAFETY: `t` has room for 4 floats.
    unsafe { _mm_storeu_ps(t.as_mut_ptr(), v) };
    out[o] = Vec3::new(t[0], t[1], t[2]);
}

/// One influence group `K` (8: two blends of 4) over sorted vertices `lo..hi`. Output
/// index: `out0 + k` in sorted order, or the file index `order[lo + k]` with `SCATTER`
/// (then normals and tangents are written only where their output is not empty).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn group<const K: usize, const FULL: bool, const SCATTER: bool>(
    skin: &FastSkin,
    src: Src<'_>,
    pal: *const f32,
    lo: usize,
    hi: usize,
    out0: usize,
    p: &mut [Vec3],
    n: &mut [Vec3],
    t: &mut [Vec4],
) {
    let js = &skin.joints[lo..hi];
    let ws = &skin.weights[lo..hi];
    let ps = &src.positions[lo..hi];
    let order = &skin.order[lo..hi];
    let blended = |k: usize, j: &[u16; 4], w: &[f32; 4]| {
        // SAFETY: the caller guarantees the palette reads (see `blend`) and AVX2 + FMA.
        unsafe {
            if K == 8 {
                let h = lo + k - skin.group_ends[3];
                let (a0, b0) = blend::<4>(pal, j, w);
                let (a1, b1) = blend::<4>(pal, &skin.joints_hi[h], &skin.weights_hi[h]);
                (_mm256_add_ps(a0, a1), _mm256_add_ps(b0, b1))
            } else {
                blend::<K>(pal, j, w)
            }
        }
    };
    let (with_n, with_t) = (!SCATTER || !n.is_empty(), !SCATTER || !t.is_empty());
    if FULL {
        let ns = &src.normals[lo..hi];
        let ts = &src.tangents[lo..hi];
        let tws = &skin.tangent_w[lo..hi];
        for (k, (((j, w), pos), ((nrm, tan), tw))) in js
            .iter()
            .zip(ws)
            .zip(ps)
            .zip(ns.iter().zip(ts).zip(tws))
            .enumerate()
        {
            let (a, b) = blended(k, j, w);
            let o = if SCATTER { order[k] as usize } else { out0 + k };
            // SAFETY: AVX2 is enabled by the caller; indexing below is bounds-checked.
            unsafe {
                if SCATTER {
                    store3_exact(p, o, apply(a, b, pos));
                } else {
                    store3(p, o, apply(a, b, pos));
                }
                if with_n {
                    if SCATTER {
                        store3_exact(n, o, apply(a, b, nrm));
                    } else {
                        store3(n, o, apply(a, b, nrm));
                    }
                }
                if with_t {
                    let tv = _mm_blend_ps(apply(a, b, tan), _mm_set1_ps(*tw), 0b1000);
                    let tout: &mut Vec4 = &mut t[o];
                    _mm_storeu_ps(tout as *mut Vec4 as *mut f32, tv);
                }
            }
        }
    } else {
        for (k, ((j, w), pos)) in js.iter().zip(ws).zip(ps).enumerate() {
            let (a, b) = blended(k, j, w);
            // SAFETY: AVX2 is enabled by the caller.
            unsafe {
                if SCATTER {
                    store3_exact(p, order[k] as usize, apply(a, b, pos));
                } else {
                    store3(p, out0 + k, apply(a, b, pos));
                }
            }
        }
    }
}

/// Skins sorted vertices `start..start + p.len()`; with `FULL`, normals and tangents too.
///
/// # Safety
/// AVX2 and FMA must be available; every joint index must be < `palette.len()`;
/// `start + p.len() <= skin.len()` and, with `FULL`, `n` and `t` at least `p.len()` long.
/// With `SCATTER`, output is in file order (`start` must be 0 and `p` as long as the
/// mesh).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn skin<const FULL: bool, const SCATTER: bool>(
    skin: &FastSkin,
    src: Src<'_>,
    palette: &[Mat4],
    start: usize,
    p: &mut [Vec3],
    n: &mut [Vec3],
    t: &mut [Vec4],
) {
    let pal = palette.as_ptr() as *const f32;
    let end = start + p.len();
    let mut lo = start;
    for (g, &ge) in skin.group_ends.iter().enumerate() {
        let hi = ge.min(end);
        if lo < hi {
            let o = lo - start;
            // SAFETY: forwarded from this function's contract.
            unsafe {
                match g {
                    0 => group::<1, FULL, SCATTER>(skin, src, pal, lo, hi, o, p, n, t),
                    1 => group::<2, FULL, SCATTER>(skin, src, pal, lo, hi, o, p, n, t),
                    2 => group::<3, FULL, SCATTER>(skin, src, pal, lo, hi, o, p, n, t),
                    3 => group::<4, FULL, SCATTER>(skin, src, pal, lo, hi, o, p, n, t),
                    _ => group::<8, FULL, SCATTER>(skin, src, pal, lo, hi, o, p, n, t),
                }
            }
        }
        lo = lo.max(hi);
    }
}
