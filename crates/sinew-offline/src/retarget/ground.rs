//! Where the characters stand: the source's floor is its rest pose's where its clip comes
//! down to it, else where its feet stand when planted (motion capture walks on a floor its
//! rest pose need not stand on: a CMU skeleton's rest pose hangs its feet below the hips at
//! the origin; see [`super::contact`]), else the lowest its feet go; the target's is where
//! its feet are at rest. The root's height is set at each key so that the target's lowest foot is as high
//! above its floor as the source's lowest foot above theirs (scaled), so the retargeted
//! feet touch the target's floor when the source's touch theirs.

use glam::{Mat4, Vec3};

use sinew::clip::Clip;
use sinew::interpolate::sample_track;
use sinew::model::Model;
use sinew::pose::local_to_model;

use super::BoneMap;
use super::map::canonical_joints;

/// The slots whose joints stand on the floor.
const FEET: [&str; 4] = ["foot_l", "foot_r", "toe_l", "toe_r"];
/// A clip whose lowest foot comes within this share of the source's size of its rest
/// pose's floor stands on that floor.
const SAME_FLOOR: f32 = 0.03;

/// The two floors, each a height along its character's up.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Ground {
    /// The source's floor: its rest pose's where its clip comes down to it, else where its
    /// feet stand when planted (set by the retargeting plan), else the lowest of its foot and
    /// toe joints over the clip.
    pub source: f32,
    /// The target's floor: the lowest of its foot and toe joints at rest.
    pub target: f32,
    /// The source's foot and toe bones.
    pub feet_s: Vec<usize>,
    /// The target's foot and toe bones (those mapped to the source's, else its own).
    pub feet_t: Vec<usize>,
    /// Whether the source's floor is its rest pose's (its clip comes down to it).
    pub at_rest: bool,
    /// The source's rest pose's floor: the lowest of its foot and toe joints at rest.
    pub rest: f32,
}

impl Ground {
    /// The floors of `clip` of `source` (rest matrices `rest_s`, up `up_s`, size `size_s`)
    /// and of `target` at rest (matrices `rest_t`, up `up_t`); `None` where either has no
    /// feet.
    #[allow(clippy::too_many_arguments)]
    pub fn find(
        source: &Model,
        clip: &Clip,
        rest_s: &[Mat4],
        up_s: Vec3,
        size_s: f32,
        target: &Model,
        rest_t: &[Mat4],
        up_t: Vec3,
        map: &BoneMap,
    ) -> Option<Self> {
        let cs = canonical_joints(source);
        let feet_s: Vec<usize> = (0..cs.len())
            .filter(|&b| cs[b].is_some_and(|c| FEET.contains(&c)))
            .collect();
        let mapped: Vec<usize> = (map.pairs.iter())
            .filter(|(_, s)| feet_s.contains(s))
            .map(|p| p.0)
            .collect();
        let feet_t: Vec<usize> = if mapped.is_empty() {
            let ct = canonical_joints(target);
            (0..ct.len())
                .filter(|&b| ct[b].is_some_and(|c| FEET.contains(&c)))
                .collect()
        } else {
            mapped
        };
        if feet_s.is_empty() || feet_t.is_empty() {
            return None;
        }
        let target_floor = (feet_t.iter())
            .map(|&f| rest_t[f].w_axis.truncate().dot(up_t))
            .fold(f32::INFINITY, f32::min);
        let sk = &source.skeleton;
        let mut locals = sk.rest.clone();
        let mut mats = vec![Mat4::IDENTITY; sk.len()];
        let mut floor = f32::INFINITY;
        let times = clip.key_times(None);
        let times = if times.is_empty() {
            vec![clip.start_time()]
        } else {
            times
        };
        for &t in &times {
            for (b, l) in locals.iter_mut().enumerate() {
                *l = sample_track(&clip.tracks[b], t, &sk.rest[b]);
            }
            let _ = local_to_model(&sk.parents, &locals, Mat4::IDENTITY, &mut mats);
            for &f in &feet_s {
                floor = floor.min(mats[f].w_axis.truncate().dot(up_s));
            }
        }
        // Where the clip's feet come down to the rest pose's floor, that is the floor (a
        // model's own clip onto it is then exactly itself).
        let rest_floor = (feet_s.iter())
            .map(|&f| rest_s[f].w_axis.truncate().dot(up_s))
            .fold(f32::INFINITY, f32::min);
        let at_rest = (rest_floor - floor).abs() <= SAME_FLOOR * size_s;
        if at_rest {
            floor = rest_floor;
        }
        (floor.is_finite() && target_floor.is_finite()).then_some(Self {
            source: floor,
            target: target_floor,
            feet_s,
            feet_t,
            at_rest,
            rest: rest_floor,
        })
    }
}

impl Ground {
    /// How far (along the target's up) to raise the target so that its lowest foot, at
    /// target model matrices `tgt` and up `up_t`, is `scale` times as high above its floor
    /// as the source's lowest foot (source matrices `src`, up `up_s`) above theirs.
    pub fn lift(&self, src: &[Mat4], up_s: Vec3, tgt: &[Mat4], up_t: Vec3, scale: f32) -> f32 {
        let lowest = |mats: &[Mat4], feet: &[usize], up: Vec3| {
            (feet.iter())
                .map(|&f| mats[f].w_axis.truncate().dot(up))
                .fold(f32::INFINITY, f32::min)
        };
        let above_s = lowest(src, &self.feet_s, up_s) - self.source;
        let above_t = lowest(tgt, &self.feet_t, up_t) - self.target;
        let lift = above_s * scale - above_t;
        if lift.is_finite() { lift } else { 0.0 }
    }
}
