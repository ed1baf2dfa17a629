//! The humanoid's shape in a skeleton: limbs (branches reaching far from where they start),
//! junctions (bones where two or more limbs start), the hips and chest junctions, and each
//! limb's chain cut into its segments by length.

use glam::{Mat4, Vec3};
use sinew::model::{Handedness, Model};

use super::{Found, Humanoid, HumanoidBone, HumanoidError, MAX_DEPTH, canonical};

/// A branch is a limb when it reaches this far (a fraction of the skeleton's size) from
/// the bone it starts at: legs, arms, the neck and head do; fingers, toes and face bones
/// do not.
const LIMB: f32 = 0.12;
/// Joints closer than this (a fraction of the skeleton's size) to the one before count as
/// one (a CMU `LHipJoint` at the hips, stacked twist bones).
const SAME_PLACE: f32 = 0.02;
/// Legs hang from the hips away from the chest: the worse leg's direction against the hips
/// → chest direction (plus how much the two differ) must be below this cosine.
const LEGS_HANG: f32 = -0.3;
/// Most degrees between a humanoid's feet → hips direction and its hips → chest one.
const MAX_LEAN: f32 = 40.0;

/// The skeleton as recognition sees it: the bones that matter (skin joints and their
/// ancestors), their children among them and positions, and how far each branch reaches.
struct Tree {
    parents: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    pos: Vec<Vec3>,
    /// Per bone: the farthest distance from its own position to its subtree's.
    ext: Vec<f32>,
    /// Per bone: the farthest distance from its parent's position to this bone's subtree,
    /// and the subtree bone that is that far.
    reach: Vec<(f32, usize)>,
    /// The diagonal of the box around every bone that matters.
    size: f32,
}

impl Tree {
    fn new(m: &Model, pos: &[Vec3]) -> Result<Self, HumanoidError> {
        let parents = &m.skeleton.parents;
        let n = parents.len();
        let mut keep = vec![m.skins.is_empty(); n];
        for j in m.skins.iter().flat_map(|s| s.joints.iter().copied()) {
            let mut b = Some(j);
            let mut steps = 0;
            while let Some(x) = b.filter(|&x| x < n && !keep[x]) {
                keep[x] = true;
                b = parents[x];
                steps += 1;
                if steps > MAX_DEPTH {
                    return Err(too_deep());
                }
            }
        }
        // Bones below a joint that carry no mesh are kept too: glTF's `_end` nodes mark
        // where a chain ends (RobotExpressive's shins end at one).
        let carries_mesh: Vec<bool> = (0..n)
            .map(|b| m.meshes.iter().any(|me| me.node == Some(b)))
            .collect();
        for b in 0..n {
            if !keep[b] && !carries_mesh[b] && parents[b].is_some_and(|p| p < b && keep[p]) {
                keep[b] = true;
            }
        }
        let parents: Vec<Option<usize>> = (0..n).map(|b| parents[b].filter(|_| keep[b])).collect();
        let mut children = vec![Vec::new(); n];
        for b in (0..n).filter(|&b| keep[b]) {
            if let Some(p) = parents[b] {
                children[p].push(b);
            }
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for b in (0..n).filter(|&b| keep[b]) {
            lo = lo.min(pos[b]);
            hi = hi.max(pos[b]);
        }
        let size = (hi - lo).length();
        if !(size.is_finite() && size > 0.0) {
            return Err(HumanoidError::NotHumanoid(
                "its bones are all at one place (or not finite)".into(),
            ));
        }
        let mut ext = vec![0.0f32; n];
        let mut reach: Vec<(f32, usize)> = (0..n).map(|b| (0.0, b)).collect();
        for x in (0..n).filter(|&b| keep[b]) {
            let (mut a, mut steps) = (x, 0);
            while let Some(p) = parents[a] {
                let d = pos[x].distance(pos[p]);
                if d > reach[a].0 {
                    reach[a] = (d, x);
                }
                ext[p] = ext[p].max(d);
                a = p;
                steps += 1;
                if steps > MAX_DEPTH {
                    return Err(too_deep());
                }
            }
        }
        Ok(Self {
            parents,
            children,
            pos: pos.to_vec(),
            ext,
            reach,
            size,
        })
    }

    /// The children of `b` that are limbs.
    fn limbs(&self, b: usize) -> Vec<usize> {
        (self.children[b].iter().copied())
            .filter(|&c| self.reach[c].0 >= LIMB * self.size)
            .collect()
    }

    /// Whether `a` is `b` or one of its ancestors.
    fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.parents[b] {
                Some(p) => b = p,
                None => return false,
            }
        }
    }

    /// The deepest bone that is an ancestor of (or is) both `a` and `b`.
    fn common_ancestor(&self, a: usize, b: usize) -> Option<usize> {
        let mut x = Some(a);
        while let Some(c) = x {
            if self.is_ancestor(c, b) {
                return Some(c);
            }
            x = self.parents[c];
        }
        None
    }

    /// From limb `c` down: at each bone its child reaching farthest; of joints at one
    /// place only the deepest, and none at `from`'s place.
    fn chain(&self, c: usize, from: usize) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        let mut b = Some(c);
        while let Some(x) = b {
            let last = out.last().map_or(self.pos[from], |&l| self.pos[l]);
            if self.pos[x].distance(last) >= SAME_PLACE * self.size {
                out.push(x);
            } else if let Some(l) = out.last_mut() {
                // Of joints at one place the deepest counts: its segment leads on.
                *l = x;
            }
            b = (self.children[x].iter().copied())
                .max_by(|p, q| self.reach[*p].0.total_cmp(&self.reach[*q].0));
        }
        out
    }

    /// The unit direction from `from` to where limb `c` reaches farthest.
    fn direction(&self, c: usize, from: usize) -> Vec3 {
        (self.pos[self.reach[c].1] - self.pos[from]).normalize_or_zero()
    }

    /// Index in `chain` of the joint where the limb's end part starts (the ankle, the
    /// wrist): the first after the start whose remaining reach is at most `share` of the
    /// limb's, or shorter than the segment leading to it; else the last joint.
    fn end_joint(&self, chain: &[usize], limb_reach: f32, share: f32) -> usize {
        (1..chain.len())
            .find(|&k| {
                let rest = self.ext[chain[k]];
                let into = self.pos[chain[k]].distance(self.pos[chain[k - 1]]);
                rest <= share * limb_reach || rest <= 0.7 * into
            })
            .unwrap_or(chain.len().saturating_sub(1))
    }
}

fn too_deep() -> HumanoidError {
    HumanoidError::NotHumanoid(format!("a chain deeper than {MAX_DEPTH} bones"))
}

/// A leg's bones, hip socket first.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Leg {
    /// The limb's first bone (its subtree is the leg).
    pub root: usize,
    pub upper: Option<usize>,
    pub lower: Option<usize>,
    pub foot: Option<usize>,
    pub toe: Option<usize>,
}

/// An arm's bones, from the chest out.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Arm {
    /// The limb's first bone (its subtree is the arm).
    pub root: usize,
    pub shoulder: Option<usize>,
    pub upper: Option<usize>,
    pub lower: Option<usize>,
    pub hand: Option<usize>,
}

/// A humanoid's parts as the skeleton's shape gives them.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Body {
    pub hips: usize,
    pub chest: usize,
    /// The bones from the hips up to the chest, both included.
    pub torso: Vec<usize>,
    /// Left, right.
    pub legs: [Leg; 2],
    /// Left, right.
    pub arms: [Arm; 2],
    /// The neck and head branch's first bone.
    pub head_root: Option<usize>,
    pub neck: Option<usize>,
    pub head: Option<usize>,
    /// How left and right were told apart.
    pub sides_from: &'static str,
}

impl Body {
    /// The parts of `m`'s skeleton with bones at `pos` (model space).
    pub fn find(m: &Model, pos: &[Vec3]) -> Result<Self, HumanoidError> {
        let t = Tree::new(m, pos)?;
        let (hips_j, chest_j, legs, score) = hips_and_chest(&t)?;
        if score > LEGS_HANG {
            let angle = score.clamp(-1.0, 1.0).acos().to_degrees();
            return Err(HumanoidError::NotHumanoid(format!(
                "no two limbs hang from the spine as legs (the best pair runs at {angle:.0}° to the spine, a humanoid's near 180°)"
            )));
        }
        let hips = t
            .common_ancestor(hips_j, chest_j)
            .ok_or_else(|| HumanoidError::NotHumanoid("legs and chest share no root".into()))?;
        let up = (t.pos[chest_j] - t.pos[hips]).normalize_or_zero();
        // A humanoid's spine rises above its legs: the feet → hips direction and the
        // hips → chest one agree (a four-legged skeleton's spine runs across it).
        let feet = (t.pos[t.reach[legs[0]].1] + t.pos[t.reach[legs[1]].1]) / 2.0;
        let stand = (t.pos[hips] - feet).normalize_or_zero();
        let lean = stand.dot(up).clamp(-1.0, 1.0).acos().to_degrees();
        if lean > MAX_LEAN {
            return Err(HumanoidError::NotHumanoid(format!(
                "its spine runs at {lean:.0}° from the legs' up (at most {MAX_LEAN:.0}° for a humanoid standing: a four-legged skeleton?)"
            )));
        }
        let mut torso = Vec::new();
        let mut b = Some(chest_j);
        while let Some(x) = b {
            torso.push(x);
            if x == hips {
                break;
            }
            b = t.parents[x];
        }
        torso.reverse();
        let (arm_roots, head_root) = arms_and_head(&t, chest_j, &legs, up)?;
        let mut legs = legs.map(|c| leg(&t, c, hips_j));
        let mut arms = arm_roots.map(|c| arm(&t, c, chest_j));
        let (left, sides_from) = left_of(m, &t, &legs, up);
        let lateral = |b: usize, from: usize| (t.pos[b] - t.pos[from]).dot(left);
        let leg_side = |l: &Leg| lateral(l.upper.unwrap_or(l.root), hips);
        if leg_side(&legs[0]) < leg_side(&legs[1]) {
            legs.swap(0, 1);
        }
        // Where the arm starts (its shoulder or upper arm), not its hand: hands may cross.
        let arm_side = |a: &Arm| lateral(a.upper.unwrap_or(a.root), chest_j);
        if arm_side(&arms[0]) < arm_side(&arms[1]) {
            arms.swap(0, 1);
        }
        let (neck, head) = match head_root {
            Some(r) => neck_and_head(&t, r, chest_j),
            None => (None, None),
        };
        Ok(Self {
            hips,
            chest: chest_j,
            torso,
            legs,
            arms,
            head_root,
            neck,
            head,
            sides_from,
        })
    }

    /// The bones as slots, all found by structure.
    pub fn humanoid(&self) -> Humanoid {
        let mut h = Humanoid::default();
        let mut put = |slot: &'static str, b: Option<usize>| {
            if let Some(bone) = b
                && h.slot_of(bone).is_none()
            {
                h.bones.push(HumanoidBone {
                    slot,
                    bone,
                    found: Found::Structure,
                });
            }
        };
        put("hips", Some(self.hips));
        put("spine", self.torso.get(1).copied());
        put("chest", (self.torso.len() > 2).then_some(self.chest));
        put("neck", self.neck);
        put("head", self.head);
        for (leg, side) in self.legs.iter().zip(["l", "r"]) {
            let slots = if side == "l" {
                ["upper_leg_l", "lower_leg_l", "foot_l", "toe_l"]
            } else {
                ["upper_leg_r", "lower_leg_r", "foot_r", "toe_r"]
            };
            for (s, b) in slots
                .into_iter()
                .zip([leg.upper, leg.lower, leg.foot, leg.toe])
            {
                put(s, b);
            }
        }
        for (arm, side) in self.arms.iter().zip(["l", "r"]) {
            let slots = if side == "l" {
                ["shoulder_l", "upper_arm_l", "lower_arm_l", "hand_l"]
            } else {
                ["shoulder_r", "upper_arm_r", "lower_arm_r", "hand_r"]
            };
            for (s, b) in slots
                .into_iter()
                .zip([arm.shoulder, arm.upper, arm.lower, arm.hand])
            {
                put(s, b);
            }
        }
        let order = |s: &str| super::SLOTS.iter().position(|x| *x == s).unwrap_or(99);
        h.bones.sort_by_key(|b| order(b.slot));
        h.notes
            .push(format!("left and right told apart by {}", self.sides_from));
        h
    }
}

/// The junction the legs hang from, the chest junction, the two legs (limb bones) and
/// how they hang: the larger cosine of the two legs' directions against hips → chest (−1:
/// straight down from a vertical spine) plus how much the two differ. The pair with the
/// lowest is taken.
fn hips_and_chest(t: &Tree) -> Result<(usize, usize, [usize; 2], f32), HumanoidError> {
    let n = t.parents.len();
    // Junctions: bones where two or more limbs start.
    let junction: Vec<bool> = (0..n).map(|b| t.limbs(b).len() >= 2).collect();
    let hosts: Vec<usize> = (0..n).filter(|&b| junction[b]).collect();
    // The limbs of junction `j` away from junction `other` (not leading to it).
    let away = |j: usize, other: usize| -> Vec<usize> {
        (t.limbs(j).into_iter())
            .filter(|&c| !t.is_ancestor(c, other))
            .collect()
    };
    let mut best: Option<(usize, usize, [usize; 2], f32)> = None;
    for &x in &hosts {
        for &y in hosts.iter().filter(|&&y| y != x) {
            let u = t.pos[y] - t.pos[x];
            let spine = u.length();
            if spine < 0.05 * t.size || away(y, x).len() < 2 {
                continue;
            }
            let u = u / spine;
            // Legs are long: each reaches at least 0.6 of the hips-to-chest length (fingers
            // at a hand do not).
            let by: Vec<(f32, usize)> = (away(x, y).into_iter())
                .filter(|&c| t.reach[c].0 >= 0.6 * spine)
                .map(|c| (t.direction(c, x).dot(u), c))
                .collect();
            if by.len() < 2 {
                continue;
            }
            // The legs are a pair: both hang (the worse one counts), alike (a tail beside a
            // leg hangs differently) and of one length within a quarter.
            for i in 0..by.len() {
                for j in i + 1..by.len() {
                    let ((di, ci), (dj, cj)) = (by[i], by[j]);
                    let (ri, rj) = (t.reach[ci].0, t.reach[cj].0);
                    if ri.min(rj) < 0.75 * ri.max(rj) {
                        continue;
                    }
                    let score = di.max(dj) + (di - dj).abs();
                    if best.as_ref().is_none_or(|b| score < b.3) {
                        best = Some((x, y, [ci, cj], score));
                    }
                }
            }
        }
    }
    best.ok_or_else(|| {
        HumanoidError::NotHumanoid(format!(
            "it has {} bones where two or more limbs start (a humanoid has two: the hips and the chest)",
            hosts.len()
        ))
    })
}

/// The two arms (limb bones at the chest, not the legs' side of it) and the neck and head
/// branch (the chest's child reaching farthest along the spine).
fn arms_and_head(
    t: &Tree,
    chest: usize,
    legs: &[usize; 2],
    up: Vec3,
) -> Result<([usize; 2], Option<usize>), HumanoidError> {
    let toward_hips = |c: &usize| legs.iter().any(|l| t.is_ancestor(*c, *l));
    let mut limbs: Vec<(f32, usize)> = (t.limbs(chest).into_iter())
        .filter(|c| !toward_hips(c))
        .map(|c| (t.direction(c, chest).dot(up), c))
        .collect();
    limbs.sort_by(|a, b| a.0.total_cmp(&b.0));
    if limbs.len() < 2 {
        return Err(HumanoidError::NotHumanoid(
            "fewer than two arms start at the chest".into(),
        ));
    }
    let arms = [limbs[0].1, limbs[1].1];
    let head = (t.children[chest].iter().copied())
        .filter(|c| !arms.contains(c) && !toward_hips(c))
        .map(|c| (t.direction(c, chest).dot(up), c))
        .filter(|(d, _)| *d > 0.0)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c);
    Ok((arms, head))
}

/// A leg from its limb bone `c` at junction `from`: the hip socket, the knee (the joint
/// nearest halfway between socket and ankle), the ankle and the toe.
fn leg(t: &Tree, c: usize, from: usize) -> Leg {
    let chain = t.chain(c, from);
    let mut leg = Leg {
        root: c,
        ..Leg::default()
    };
    if chain.len() < 3 {
        return leg;
    }
    let ankle = t.end_joint(&chain, t.reach[c].0, 0.38).max(2);
    let socket = chain[0];
    let knee = (1..ankle)
        .min_by(|&p, &q| {
            let off = |k: usize| {
                let a = t.pos[chain[k]].distance(t.pos[socket]);
                let b = t.pos[chain[k]].distance(t.pos[chain[ankle]]);
                (a - b).abs()
            };
            off(p).total_cmp(&off(q))
        })
        .unwrap_or(1);
    leg.upper = Some(socket);
    leg.lower = Some(chain[knee]);
    leg.foot = chain.get(ankle).copied();
    leg.toe = chain.get(ankle + 1).copied();
    leg
}

/// An arm from its limb bone `c` at the chest `from`: an optional collar bone, the upper
/// arm and the forearm (the pair whose lengths are most like an arm's, upper about 1.15
/// times the forearm) and the hand (where the fingers start).
fn arm(t: &Tree, c: usize, from: usize) -> Arm {
    let chain = t.chain(c, from);
    let mut arm = Arm {
        root: c,
        ..Arm::default()
    };
    if chain.len() < 3 {
        return arm;
    }
    let hand = t.end_joint(&chain, t.reach[c].0, 0.32).max(2);
    let d = |a: usize, b: usize| t.pos[chain[a]].distance(t.pos[chain[b]]);
    let mut best: Option<(f32, usize, usize)> = None;
    for u in 0..hand.min(2) {
        for e in u + 1..hand {
            let (upper, fore) = (d(u, e), d(e, hand));
            if upper <= 0.0 || fore <= 0.0 {
                continue;
            }
            let off = ((upper / fore) / 1.15).ln().abs();
            if best.is_none_or(|b| off < b.0) {
                best = Some((off, u, e));
            }
        }
    }
    let Some((_, u, e)) = best else {
        return arm;
    };
    arm.shoulder = (u == 1).then_some(chain[0]);
    arm.upper = Some(chain[u]);
    arm.lower = Some(chain[e]);
    arm.hand = Some(chain[hand]);
    arm
}

/// The neck and the head in the branch starting at `r`: the head is the deepest bone of
/// the branch's chain that has children, at most the third; the neck its first bone where
/// that is not the head.
fn neck_and_head(t: &Tree, r: usize, chest: usize) -> (Option<usize>, Option<usize>) {
    let chain = t.chain(r, chest);
    let inner: Vec<usize> = (chain.iter().copied())
        .take_while(|&b| !t.children[b].is_empty())
        .take(3)
        .collect();
    let head = inner.last().copied().or(chain.first().copied());
    let neck = chain.first().copied().filter(|n| Some(*n) != head);
    (neck, head)
}

/// The character's left (model space) and what told it: heel-to-toe facing where the feet
/// have toes, else the legs' names, else the file's convention (glTF faces +Z, M3D −Z).
fn left_of(m: &Model, t: &Tree, legs: &[Leg; 2], up: Vec3) -> (Vec3, &'static str) {
    let flat = |v: Vec3| {
        let f = v - up * v.dot(up);
        (f.length() > SAME_PLACE * t.size).then(|| f.normalize())
    };
    // Both formats' numbers are right-handed (an M3D file's too; see the retargeting
    // module's note): the left is up × forward.
    let cross = |forward: Vec3| up.cross(forward).normalize_or_zero();
    let toes: Vec<Vec3> = (legs.iter())
        .filter_map(|l| Some(t.pos[l.toe?] - t.pos[l.foot?]))
        .filter_map(flat)
        .collect();
    if !toes.is_empty() {
        let forward = toes.iter().sum::<Vec3>().normalize_or_zero();
        if forward != Vec3::ZERO {
            return (cross(forward), "the feet's facing (heel to toe)");
        }
    }
    // The legs' names: the one a name calls left is the left.
    let named_left = |l: &Leg| {
        let mut b = l.upper.or(Some(l.root));
        let mut left = 0i32;
        while let Some(x) = b {
            if let Some(c) = canonical(&m.skeleton.names[x]) {
                left += if c.ends_with("_l") { 1 } else { -1 };
            }
            b = (t.children[x].iter().copied())
                .max_by(|p, q| t.reach[*p].0.total_cmp(&t.reach[*q].0));
        }
        left
    };
    let (a, b) = (named_left(&legs[0]), named_left(&legs[1]));
    if a != b {
        let (l, r) = if a > b { (0, 1) } else { (1, 0) };
        let across = t.pos[legs[l].upper.unwrap_or(legs[l].root)]
            - t.pos[legs[r].upper.unwrap_or(legs[r].root)];
        if let Some(left) = flat(across) {
            return (left, "the legs' names");
        }
    }
    let forward = match m.handedness {
        Handedness::Left => Vec3::NEG_Z,
        Handedness::Right => Vec3::Z,
    };
    let forward = flat(forward).unwrap_or_else(|| up.any_orthonormal_vector());
    (cross(forward), "the file's convention (no toes, no names)")
}

/// Whether the pose of model matrices `mats` (bones with `parents`) has no shape to read:
/// three in five bone segments pointing within 30° of one direction (the zero pose of some
/// BVH files stacks every bone along +Y, legs and arms too).
pub(super) fn degenerate(parents: &[Option<usize>], mats: &[Mat4]) -> bool {
    let dirs: Vec<Vec3> = (0..parents.len().min(mats.len()))
        .filter_map(|b| {
            let p = parents[b]?;
            let d = mats[b].w_axis.truncate() - mats.get(p)?.w_axis.truncate();
            (d.length() > 1e-6).then(|| d.normalize())
        })
        .filter(|d| d.is_finite())
        .collect();
    if dirs.len() < 4 {
        return false;
    }
    let mean = dirs.iter().sum::<Vec3>().normalize_or_zero();
    let along = dirs
        .iter()
        .filter(|d| d.dot(mean) > 30f32.to_radians().cos())
        .count();
    along * 5 >= dirs.len() * 3
}
