//! Blend-space weights: from a parameter position to at most [`MAX_ACTIVE`] weighted points,
//! never negative, summing to 1, exactly one point at weight 1 when the position is that
//! point's.
//!
//! - Linear (1D): the two neighbours, `(1 - s, s)` with `s = (x - x0) / (x1 - x0)`; clamped
//!   to the first and last point outside.
//! - Triangles (2D): barycentric coordinates in the triangle that holds the position (signed
//!   areas); outside the triangulation, the nearest point of its boundary, blended along that
//!   edge.
//! - Directional (2D, direction × speed): the input's angle picks the two directions next to
//!   it (linear in angle between them; the nearer one alone when they are half a turn or more
//!   apart); along each direction the weights are 1D in the radius, from the centre point
//!   (radius 0) if there is one. Opposite directions never mix.

use glam::Vec2;

use super::GraphError;
use super::def::{BlendSpace, SpaceKind};

/// Most points a blend space blends at once (two directions × two radii).
pub const MAX_ACTIVE: usize = 4;

/// Most points a blend space holds.
pub const MAX_POINTS: usize = 1024;

/// Weights below this are dropped (and the rest renormalised).
const NEGLIGIBLE: f32 = 1e-6;

/// Two points closer than this (in the parameter space) are the same point.
const SAME_POINT: f32 = 1e-5;

/// Two directions closer than this (radians) are the same direction.
const SAME_ANGLE: f32 = 1e-4;

/// The weighted points of one evaluation: `point[..n]` with `weight[..n]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Weights {
    /// How many entries are used.
    pub n: usize,
    /// Point indices (into the blend space's points).
    pub point: [u16; MAX_ACTIVE],
    /// Their weights (> 0, summing to 1).
    pub weight: [f32; MAX_ACTIVE],
}

impl Weights {
    /// The one point `p` at weight 1.
    pub fn single(p: usize) -> Self {
        let mut w = Self::default();
        w.push(p, 1.0);
        w
    }

    /// The used entries as `(point, weight)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f32)> + '_ {
        (0..self.n).map(|i| (self.point[i] as usize, self.weight[i]))
    }

    /// The weight of point `p` (0 when it is not blended).
    pub fn of(&self, p: usize) -> f32 {
        self.iter().filter(|e| e.0 == p).map(|e| e.1).sum()
    }

    /// Adds `w` to point `p` (merging with an entry for the same point).
    fn push(&mut self, p: usize, w: f32) {
        if w <= 0.0 {
            return;
        }
        if let Some(i) = (0..self.n).find(|&i| self.point[i] as usize == p) {
            self.weight[i] += w;
        } else if self.n < MAX_ACTIVE {
            self.point[self.n] = p as u16;
            self.weight[self.n] = w;
            self.n += 1;
        }
    }

    /// Drops negligible weights and scales the rest to sum to 1.
    fn normalized(mut self) -> Self {
        let mut k = 0;
        for i in 0..self.n {
            if self.weight[i] > NEGLIGIBLE {
                self.point[k] = self.point[i];
                self.weight[k] = self.weight[i];
                k += 1;
            }
        }
        if k == 0 && self.n > 0 {
            // All negligible: the heaviest alone.
            let best = (0..self.n).max_by(|&a, &b| self.weight[a].total_cmp(&self.weight[b]));
            let i = best.unwrap_or(0);
            (self.point[0], self.weight[0]) = (self.point[i], 1.0);
            k = 1;
        }
        self.n = k;
        let sum: f32 = self.weight[..k].iter().sum();
        if k == 1 {
            self.weight[0] = 1.0;
        } else if sum > 0.0 {
            for w in &mut self.weight[..k] {
                *w /= sum;
            }
        }
        self
    }
}

/// A blend space made ready for lookups: the positions, and what the kind needs beyond them
/// (the triangulation's boundary edges; the directions and their points by radius).
#[derive(Clone, Debug, PartialEq)]
pub struct SpaceWeights {
    at: Vec<Vec2>,
    lookup: Lookup,
}

#[derive(Clone, Debug, PartialEq)]
enum Lookup {
    /// Points sorted by x.
    Linear,
    Triangles {
        triangles: Vec<[u16; 3]>,
        /// One over each triangle's doubled area.
        inverse_areas: Vec<f32>,
        hull: Vec<[u16; 2]>,
    },
    Directional {
        centre: Option<u16>,
        /// Sorted by angle in `(-π, π]`.
        directions: Vec<Direction>,
    },
}

/// The points along one direction of a directional space, by increasing radius.
#[derive(Clone, Debug, PartialEq)]
struct Direction {
    angle: f32,
    points: Vec<(u16, f32)>,
}

impl SpaceWeights {
    /// Checks `space` (finite positions, distinct points, a valid triangulation) and
    /// prepares its lookups; `what` names the space in errors.
    pub fn new(space: &BlendSpace, what: &str) -> Result<Self, GraphError> {
        let invalid = |message: String| GraphError::Invalid {
            what: what.to_string(),
            message,
        };
        let at: Vec<Vec2> = space.points.iter().map(|p| p.at).collect();
        if at.is_empty() || at.len() > MAX_POINTS {
            return Err(invalid(format!(
                "{} points: expected 1 to {MAX_POINTS}",
                at.len()
            )));
        }
        if let Some(i) = at.iter().position(|p| !p.is_finite()) {
            return Err(invalid(format!("point {i} is not at a finite position")));
        }
        for i in 0..at.len() {
            if let Some(j) = (0..i).find(|&j| at[j].distance(at[i]) < SAME_POINT) {
                return Err(invalid(format!(
                    "points {j} and {i} are at the same position"
                )));
            }
        }
        let lookup = match &space.kind {
            SpaceKind::Linear { .. } => {
                if let Some(i) = (1..at.len()).find(|&i| at[i].x <= at[i - 1].x) {
                    return Err(invalid(format!(
                        "point {i} is not after point {}: 1D points go in increasing order",
                        i - 1
                    )));
                }
                Lookup::Linear
            }
            SpaceKind::Triangles { triangles, .. } => {
                check_triangles(&at, triangles).map_err(invalid)?;
                Lookup::Triangles {
                    hull: boundary(triangles),
                    inverse_areas: (triangles.iter())
                        .map(|t| {
                            let [a, b, c] = t.map(|i| at[i as usize]);
                            1.0 / cross(b - a, c - a)
                        })
                        .collect(),
                    triangles: triangles.clone(),
                }
            }
            SpaceKind::Directional { .. } => directional(&at).map_err(invalid)?,
        };
        Ok(Self { at, lookup })
    }

    /// The weights at parameter position `p` (1D spaces read `p.x`); a non-finite position
    /// reads as the origin.
    pub fn weights(&self, p: Vec2) -> Weights {
        self.weights_near(p, &mut 0)
    }

    /// [`SpaceWeights::weights`], trying triangle `hint` first (2D spaces) and leaving in it
    /// the triangle the position was found in: positions that move little between frames
    /// are found at the first try.
    pub fn weights_near(&self, p: Vec2, hint: &mut u16) -> Weights {
        // Beyond every float's reach distances overflow: such a position is far outside.
        let p = if p.is_finite() {
            p.clamp(Vec2::splat(-1e15), Vec2::splat(1e15))
        } else {
            Vec2::ZERO
        };
        match &self.lookup {
            Lookup::Linear => self.linear(p.x).normalized(),
            Lookup::Triangles {
                triangles,
                inverse_areas,
                hull,
            } => self.triangles(triangles, inverse_areas, hull, p, hint),
            Lookup::Directional { centre, directions } => {
                self.directional(*centre, directions, p).normalized()
            }
        }
    }

    fn linear(&self, x: f32) -> Weights {
        let at = &self.at;
        let last = at.len() - 1;
        if x <= at[0].x {
            return Weights::single(0);
        }
        if x >= at[last].x {
            return Weights::single(last);
        }
        // Few points: a scan beats a search.
        let i = (0..last).rfind(|&i| at[i].x <= x).unwrap_or(0);
        let s = (x - at[i].x) / (at[i + 1].x - at[i].x);
        let mut w = Weights::default();
        w.push(i, 1.0 - s);
        w.push(i + 1, s);
        w
    }

    fn triangles(
        &self,
        triangles: &[[u16; 3]],
        inverse_areas: &[f32],
        hull: &[[u16; 2]],
        p: Vec2,
        hint: &mut u16,
    ) -> Weights {
        let at = &self.at;
        let inside = |k: usize| {
            let t = &triangles[k];
            let [a, b, c] = t.map(|i| at[i as usize]);
            let inv = inverse_areas[k];
            let bary = [
                cross(b - p, c - p) * inv,
                cross(c - p, a - p) * inv,
                cross(a - p, b - p) * inv,
            ];
            bary.iter().all(|&x| x >= -1e-6).then_some(bary)
        };
        let first = (*hint as usize).min(triangles.len() - 1);
        let found = inside(first).map(|b| (first, b)).or_else(|| {
            (0..triangles.len())
                .filter(|&k| k != first)
                .find_map(|k| inside(k).map(|b| (k, b)))
        });
        if let Some((k, bary)) = found {
            *hint = k as u16;
            // Distinct corners: no merging; drop what is negligible and renormalise.
            let mut out = Weights::default();
            let mut sum = 0.0;
            for (&i, &x) in triangles[k].iter().zip(&bary) {
                if x > NEGLIGIBLE {
                    out.point[out.n] = i;
                    out.weight[out.n] = x;
                    out.n += 1;
                    sum += x;
                }
            }
            if out.n == 1 {
                out.weight[0] = 1.0;
            } else if (sum - 1.0).abs() > 1e-6 {
                for w in &mut out.weight[..out.n] {
                    *w /= sum;
                }
            }
            if out.n > 0 {
                return out;
            }
        }
        // Outside: the nearest point on the boundary.
        let mut best = (f32::INFINITY, Weights::single(0));
        for e in hull {
            let (a, b) = (at[e[0] as usize], at[e[1] as usize]);
            let d = b - a;
            let s = ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
            let dist = p.distance_squared(a + d * s);
            if dist < best.0 {
                let mut w = Weights::default();
                w.push(e[0] as usize, 1.0 - s);
                w.push(e[1] as usize, s);
                best = (dist, w);
            }
        }
        best.1.normalized()
    }

    fn directional(&self, centre: Option<u16>, directions: &[Direction], p: Vec2) -> Weights {
        let r = p.length();
        if directions.is_empty() || (r < SAME_POINT && centre.is_some()) {
            return Weights::single(centre.unwrap_or(0) as usize);
        }
        let angle = p.y.atan2(p.x);
        // The directions on either side of the angle (cyclically).
        let n = directions.len();
        let after = directions
            .iter()
            .position(|d| d.angle >= angle)
            .unwrap_or(n);
        let (lo, hi) = (&directions[(after + n - 1) % n], &directions[after % n]);
        let span = (hi.angle - lo.angle).rem_euclid(std::f32::consts::TAU);
        let into = (angle - lo.angle).rem_euclid(std::f32::consts::TAU);
        let s = if n == 1 || span < SAME_ANGLE {
            0.0
        } else if span >= std::f32::consts::PI - SAME_ANGLE {
            // Directions half a turn or more apart are not blended (that would mix
            // opposite motions): the nearer one alone.
            if into <= span - into { 0.0 } else { 1.0 }
        } else {
            (into / span).clamp(0.0, 1.0)
        };
        let mut w = Weights::default();
        radial(centre, lo, r, 1.0 - s, &mut w);
        radial(centre, hi, r, s, &mut w);
        w
    }
}

/// Adds the weights along direction `d` at radius `r`, scaled by `scale`.
fn radial(centre: Option<u16>, d: &Direction, r: f32, scale: f32, out: &mut Weights) {
    if scale <= 0.0 {
        return;
    }
    let pts = &d.points;
    let (r0, p0) = match centre {
        Some(c) => (0.0, c as usize),
        None => (pts[0].1, pts[0].0 as usize),
    };
    if r <= r0 {
        out.push(p0, scale);
        return;
    }
    let mut prev = (p0, r0);
    for &(p, pr) in pts {
        if r <= pr {
            let s = if pr > prev.1 {
                (r - prev.1) / (pr - prev.1)
            } else {
                1.0
            };
            out.push(prev.0, scale * (1.0 - s));
            out.push(p as usize, scale * s);
            return;
        }
        prev = (p as usize, pr);
    }
    out.push(prev.0, scale);
}

fn cross(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Every triangle's indices in range and its area positive (counter-clockwise), and at
/// least one triangle.
fn check_triangles(at: &[Vec2], triangles: &[[u16; 3]]) -> Result<(), String> {
    if triangles.is_empty() {
        return Err("no triangles: 2D points must not all lie on one line".into());
    }
    for (k, t) in triangles.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= at.len()) {
            return Err(format!(
                "triangle {k}: point {i} out of range ({} points)",
                at.len()
            ));
        }
        let [a, b, c] = t.map(|i| at[i as usize]);
        if cross(b - a, c - a).is_nan() || cross(b - a, c - a) <= 0.0 {
            return Err(format!(
                "triangle {k} is not counter-clockwise with an area"
            ));
        }
    }
    Ok(())
}

/// The edges that belong to one triangle only (the triangulation's boundary).
fn boundary(triangles: &[[u16; 3]]) -> Vec<[u16; 2]> {
    let edges = |t: &[u16; 3]| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]];
    let key = |e: [u16; 2]| (e[0].min(e[1]), e[0].max(e[1]));
    let all: Vec<[u16; 2]> = triangles.iter().flat_map(edges).collect();
    all.iter()
        .copied()
        .filter(|&e| all.iter().filter(|&&f| key(f) == key(e)).count() == 1)
        .collect()
}

/// Groups the points by direction: at most one at the centre, the others by angle, each
/// direction's points by radius.
fn directional(at: &[Vec2]) -> Result<Lookup, String> {
    let mut centre = None;
    let mut directions: Vec<Direction> = Vec::new();
    for (i, p) in at.iter().enumerate() {
        let r = p.length();
        if r < SAME_POINT {
            centre = Some(i as u16);
            continue;
        }
        let angle = p.y.atan2(p.x);
        let close = |d: &Direction| {
            let diff = (d.angle - angle).rem_euclid(std::f32::consts::TAU);
            diff.min(std::f32::consts::TAU - diff) < SAME_ANGLE
        };
        match directions.iter_mut().find(|d| close(d)) {
            Some(d) => d.points.push((i as u16, r)),
            None => directions.push(Direction {
                angle,
                points: vec![(i as u16, r)],
            }),
        }
    }
    for d in &mut directions {
        d.points.sort_by(|a, b| a.1.total_cmp(&b.1));
    }
    directions.sort_by(|a, b| a.angle.total_cmp(&b.angle));
    if directions.is_empty() && centre.is_none() {
        return Err("no points".into());
    }
    Ok(Lookup::Directional { centre, directions })
}
