//! Surface frames for meshes whose files carry none (an offline builder): smooth normals
//! and tangents, as a converter writes them into formats that need them (M3D stores a
//! normal and a tangent per vertex).
//!
//! Model (bind) space, any handedness: `front_ccw` says which winding faces the viewer
//! (glTF: counter-clockwise; M3D numbers drawn by Direct3D: clockwise).

use glam::{Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// Smooth vertex normals: each triangle's unit normal (turned to the front by `front_ccw`),
/// weighted by the triangle's angle at the vertex (so that a face counts the same however it
/// is split into triangles), summed over every vertex at the same position (vertices split
/// for UV seams or flat files share one normal), then normalised. Vertices
/// on no triangle, or only on degenerate ones, get +Y. Indices past the vertices are skipped.
pub fn smooth_normals(positions: &[Vec3], indices: &[u32], front_ccw: bool) -> Vec<Vec3> {
    let n = positions.len();
    // Welded position of each vertex: the first vertex with the same bits.
    let mut first: HashMap<[u32; 3], usize> = HashMap::with_capacity(n);
    let weld: Vec<usize> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // -0.0 and 0.0 are one place.
            let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits);
            *first.entry(key).or_insert(i)
        })
        .collect();
    let mut sum = vec![Vec3::ZERO; n];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        if a >= n || b >= n || c >= n {
            continue;
        }
        let Some(mut f) = (positions[b] - positions[a])
            .cross(positions[c] - positions[a])
            .try_normalize()
        else {
            continue;
        };
        if !front_ccw {
            f = -f;
        }
        for (v, x, y) in [(a, b, c), (b, c, a), (c, a, b)] {
            let angle = (positions[x] - positions[v]).angle_between(positions[y] - positions[v]);
            if angle.is_finite() {
                sum[weld[v]] += f * angle;
            }
        }
    }
    (0..n)
        .map(|v| sum[weld[v]].try_normalize().unwrap_or(Vec3::Y))
        .collect()
}

/// Tangents along +u of the texture coordinates (per-triangle derivatives summed per
/// vertex, made perpendicular to the normal), with w = ±1 such that
/// `cross(normal, tangent.xyz) · w` runs along +v (glTF's convention). Where the UVs give
/// no direction, any unit vector perpendicular to the normal, with w = 1.
pub fn tangents(positions: &[Vec3], normals: &[Vec3], uvs: &[Vec2], indices: &[u32]) -> Vec<Vec4> {
    let n = positions.len().min(normals.len());
    let mut tan = vec![Vec3::ZERO; n];
    let mut bit = vec![Vec3::ZERO; n];
    if uvs.len() >= n {
        for t in indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            if a >= n || b >= n || c >= n {
                continue;
            }
            let (e1, e2) = (positions[b] - positions[a], positions[c] - positions[a]);
            let (d1, d2) = (uvs[b] - uvs[a], uvs[c] - uvs[a]);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-20 || !det.is_finite() {
                continue;
            }
            let r = 1.0 / det;
            let u = (e1 * d2.y - e2 * d1.y) * r;
            let v = (e2 * d1.x - e1 * d2.x) * r;
            if !(u.is_finite() && v.is_finite()) {
                continue;
            }
            for k in [a, b, c] {
                tan[k] += u;
                bit[k] += v;
            }
        }
    }
    (0..n)
        .map(|k| {
            let nn = normals[k].try_normalize().unwrap_or(Vec3::Y);
            let t = tan[k] - nn * nn.dot(tan[k]);
            match t.try_normalize() {
                Some(t) => {
                    let w = if nn.cross(t).dot(bit[k]) < 0.0 {
                        -1.0
                    } else {
                        1.0
                    };
                    t.extend(w)
                }
                None => nn.any_orthonormal_vector().extend(1.0),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube of 24 vertices (4 per face, split as flat files are), faces wound
    /// counter-clockwise seen from outside.
    fn cube() -> (Vec<Vec3>, Vec<u32>) {
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let (u, v) = (n.any_orthonormal_pair().0, n.any_orthonormal_pair().1);
                // (u, v, n) right-handed: u × v = n, so (0, u, u+v, v) is counter-clockwise.
                let v = if u.cross(v).dot(n) > 0.0 { v } else { -v };
                let base = p.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    p.push(n + u * a + v * b);
                }
                idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        (p, idx)
    }

    #[test]
    fn a_cube_has_corner_normals_along_its_diagonals() {
        let (p, idx) = cube();
        let n = smooth_normals(&p, &idx, true);
        for (v, n) in p.iter().zip(&n) {
            // Welded across the three faces meeting at a corner, each face weighted by its
            // right angle there (one triangle's or two halves'): along the diagonal.
            let want = v.normalize();
            assert!((*n - want).length() < 1e-5, "{v}: {n}");
        }
        // Clockwise fronts turn every normal inward.
        let inward = smooth_normals(&p, &idx, false);
        assert!(
            inward
                .iter()
                .zip(&n)
                .all(|(a, b)| (*a + *b).length() < 1e-6)
        );
    }

    #[test]
    fn a_plane_gets_its_uv_axes_and_their_handedness() {
        // The unit square in z = 0, facing +Z, u along +x; v along +y or (mirrored) -y.
        let p = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let idx = [0, 1, 2, 0, 2, 3];
        let normals = smooth_normals(&p, &idx, true);
        assert!(normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
        for (flip, w) in [(1.0, 1.0), (-1.0, -1.0)] {
            let uv: Vec<Vec2> = p.iter().map(|q| Vec2::new(q.x, flip * q.y)).collect();
            for t in tangents(&p, &normals, &uv, &idx) {
                assert!((t.truncate() - Vec3::X).length() < 1e-6, "{t}");
                assert_eq!(t.w, w);
            }
        }
        // No UVs: perpendicular to the normal.
        for t in tangents(&p, &normals, &[], &idx) {
            assert!(
                t.truncate().dot(Vec3::Z).abs() < 1e-6
                    && (t.truncate().length() - 1.0).abs() < 1e-6
            );
        }
    }

    #[test]
    fn bad_indices_and_degenerate_triangles_do_not_panic() {
        let p = [Vec3::ZERO, Vec3::ZERO, Vec3::ZERO];
        let n = smooth_normals(&p, &[0, 1, 2, 7, 8, 9], true);
        assert_eq!(n, vec![Vec3::Y; 3]);
        let t = tangents(&p, &n, &[Vec2::ZERO; 3], &[0, 1, 2, 0, 0, 99]);
        assert_eq!(t.len(), 3);
    }
}
