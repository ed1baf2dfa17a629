//! Delaunay triangulation of a 2D blend space's points (Bowyer–Watson, in f64): the
//! triangles [`sinew::graph::SpaceKind::Triangles`] looks weights up in.
//!
//! ```
//! use glam::Vec2;
//! let square = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
//! let triangles = sinew_offline::triangulate::delaunay(&square).unwrap();
//! assert_eq!(triangles.len(), 2);
//! ```

use glam::{DVec2, Vec2};
use thiserror::Error;

/// Most points a blend space triangulates (the triangulation is quadratic in them).
pub const MAX_POINTS: usize = 1024;

/// Why points cannot be triangulated.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TriangulateError {
    /// Fewer than three points, or all on one line.
    #[error("the points lie on one line (or are fewer than 3): a 2D blend space needs a triangle")]
    Collinear,
    /// Two points at the same position.
    #[error("points {0} and {1} are at the same position")]
    Duplicate(usize, usize),
    /// A position is not finite.
    #[error("point {0} is not at a finite position")]
    NotFinite(usize),
    /// More than [`MAX_POINTS`] points.
    #[error("{0} points: at most {MAX_POINTS}")]
    TooMany(usize),
}

/// The Delaunay triangles of `points`, counter-clockwise, as point indices.
pub fn delaunay(points: &[Vec2]) -> Result<Vec<[u16; 3]>, TriangulateError> {
    check(points)?;
    let p: Vec<DVec2> = points.iter().map(|v| v.as_dvec2()).collect();
    let (lo, hi) = p
        .iter()
        .fold((p[0], p[0]), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let centre = (lo + hi) * 0.5;
    let size = (hi - lo).max_element().max(1e-9) * 1e4;
    // A triangle far around every point; its corners are indices n, n + 1, n + 2.
    let n = p.len();
    let mut all = p.clone();
    all.push(centre + DVec2::new(-2.0 * size, -size));
    all.push(centre + DVec2::new(2.0 * size, -size));
    all.push(centre + DVec2::new(0.0, 2.0 * size));
    let mut tris: Vec<[usize; 3]> = vec![[n, n + 1, n + 2]];
    for i in 0..n {
        insert(&all, &mut tris, i);
    }
    // Triangles of the points alone, less any flat one (points on a line: the triangles
    // beside it cover the same ground).
    let flat = 1e-12 * (hi - lo).length_squared();
    let out: Vec<[u16; 3]> = tris
        .into_iter()
        .filter(|t| t.iter().all(|&v| v < n))
        .filter(|t| orient(all[t[0]], all[t[1]], all[t[2]]).abs() > flat)
        .map(|t| ccw(&all, t).map(|v| v as u16))
        .collect();
    if out.is_empty() {
        return Err(TriangulateError::Collinear);
    }
    Ok(out)
}

fn check(points: &[Vec2]) -> Result<(), TriangulateError> {
    if points.len() > MAX_POINTS {
        return Err(TriangulateError::TooMany(points.len()));
    }
    if let Some(i) = points.iter().position(|p| !p.is_finite()) {
        return Err(TriangulateError::NotFinite(i));
    }
    for i in 0..points.len() {
        if let Some(j) = (0..i).find(|&j| points[j] == points[i]) {
            return Err(TriangulateError::Duplicate(j, i));
        }
    }
    if points.len() < 3 {
        return Err(TriangulateError::Collinear);
    }
    Ok(())
}

/// Adds point `i`: removes the triangles whose circumcircle holds it and fans the hole's
/// boundary to it.
fn insert(p: &[DVec2], tris: &mut Vec<[usize; 3]>, i: usize) {
    let mut edges: Vec<[usize; 2]> = Vec::new();
    tris.retain(|t| {
        if in_circumcircle(p, *t, p[i]) {
            for e in [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]] {
                edges.push(e);
            }
            false
        } else {
            true
        }
    });
    // The hole's boundary: edges of exactly one removed triangle.
    let key = |e: &[usize; 2]| (e[0].min(e[1]), e[0].max(e[1]));
    for e in &edges {
        if edges.iter().filter(|f| key(f) == key(e)).count() == 1 {
            tris.push([e[0], e[1], i]);
        }
    }
}

/// Twice the signed area of `a, b, c` (positive counter-clockwise).
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// The triangle's corners in counter-clockwise order.
fn ccw(p: &[DVec2], t: [usize; 3]) -> [usize; 3] {
    if orient(p[t[0]], p[t[1]], p[t[2]]) < 0.0 {
        [t[0], t[2], t[1]]
    } else {
        t
    }
}

/// Whether `x` lies strictly inside the circumcircle of triangle `t`: the sign of the
/// in-circle determinant, counted only beyond its rounding error (bounded by the sum of
/// its terms' magnitudes, so the far corners of the enclosing triangle do not drown the
/// test of a point on an edge).
fn in_circumcircle(p: &[DVec2], t: [usize; 3], x: DVec2) -> bool {
    let [a, b, c] = ccw(p, t).map(|v| p[v] - x);
    let cross_abs = |u: DVec2, v: DVec2| (u.x * v.y).abs() + (u.y * v.x).abs();
    let (la, lb, lc) = (a.length_squared(), b.length_squared(), c.length_squared());
    let det = la * b.perp_dot(c) - lb * a.perp_dot(c) + lc * a.perp_dot(b);
    let bound = la * cross_abs(b, c) + lb * cross_abs(a, c) + lc * cross_abs(a, b);
    det > 1e-12 * bound
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Twice the area of the points' convex hull (gift wrapping), in f64.
    fn hull_area2(p: &[Vec2]) -> f64 {
        let p: Vec<DVec2> = p.iter().map(|v| v.as_dvec2()).collect();
        let start = (0..p.len())
            .min_by(|&a, &b| p[a].x.total_cmp(&p[b].x).then(p[a].y.total_cmp(&p[b].y)))
            .unwrap();
        let mut hull = vec![start];
        loop {
            let cur = *hull.last().unwrap();
            let mut next = (cur + 1) % p.len();
            for k in 0..p.len() {
                let o = (p[next] - p[cur]).perp_dot(p[k] - p[cur]);
                let farther = (p[k] - p[cur]).length() > (p[next] - p[cur]).length();
                if o < 0.0 || (o == 0.0 && farther) {
                    next = k;
                }
            }
            if next == start {
                break;
            }
            hull.push(next);
        }
        let n = hull.len();
        (0..n)
            .map(|i| p[hull[i]].perp_dot(p[hull[(i + 1) % n]]))
            .sum::<f64>()
            .abs()
    }

    /// Point orders that put a point on an edge already made: every triangle has an area and
    /// together they cover the hull.
    #[test]
    fn points_on_edges_in_any_order_tile_the_hull() {
        let v = |x: f32, y: f32| Vec2::new(x, y);
        let grid: Vec<Vec2> = [
            (0, 0),
            (2, 0),
            (2, 2),
            (0, 2),
            (1, 0),
            (2, 1),
            (1, 2),
            (0, 1),
            (1, 1),
        ]
        .iter()
        .map(|&(x, y)| v(x as f32, y as f32))
        .collect();
        let fan: Vec<Vec2> = (0..=6)
            .map(|k| {
                let a = std::f32::consts::PI * k as f32 / 6.0;
                v(a.cos(), a.sin())
            })
            .chain([v(0.0, 0.0)])
            .collect();
        let cases = [
            vec![
                v(-1.2, 0.0),
                v(1.2, 0.0),
                v(0.0, 1.4),
                v(0.0, 3.5),
                v(0.0, 0.0),
            ],
            vec![v(-1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0), v(0.0, 0.0)],
            grid,
            fan,
        ];
        for (i, pts) in cases.iter().enumerate() {
            let tris = delaunay(pts).unwrap();
            let d: Vec<DVec2> = pts.iter().map(|p| p.as_dvec2()).collect();
            let mut area = 0.0;
            for t in &tris {
                let a = orient(d[t[0] as usize], d[t[1] as usize], d[t[2] as usize]);
                assert!(a > 1e-9, "case {i}: flat or clockwise triangle {t:?}");
                area += a;
            }
            let hull = hull_area2(pts);
            // Slivers thinner than float noise (sin(π) in f32) may be left out.
            assert!(
                (area - hull).abs() < 1e-6 * hull,
                "case {i}: {area} vs hull {hull}"
            );
        }
    }
}
