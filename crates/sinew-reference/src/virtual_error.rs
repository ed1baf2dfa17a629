//! The virtual-vertex error of a sampled clip against the reference sampler, for the
//! compression tests: points at the shell distance along each bone's ± axes (scaled to
//! model units), in model space, at 240 Hz over the clip and at its last key.

use glam::DVec3;
use sinew::{Clip, Model, Transform};

use crate::pose::to_root;
use crate::sample::pose_at;

/// The largest distance any virtual vertex of `model`'s bones moves between `clip` sampled
/// by the reference sampler and by `sample(t, locals)`.
pub fn worst(
    model: &Model,
    clip: &Clip,
    shell: f32,
    mut sample: impl FnMut(f32, &mut [Transform]),
) -> f32 {
    let (start, end) = clip.time_range();
    let n = model.skeleton.len();
    let rest = &model.skeleton.rest;
    let mut b = rest.clone();
    let steps = ((end - start) * 240.0).ceil() as usize;
    let mut worst = 0.0f32;
    for i in 0..=steps {
        let t = (start + i as f32 / 240.0).min(end);
        let a = pose_at(clip, rest, t);
        b.copy_from_slice(rest);
        sample(t, &mut b);
        let ma = to_root(&model.skeleton.parents, &a);
        let mb = to_root(&model.skeleton.parents, &b);
        for k in 0..n {
            for axis in 0..3 {
                let len = ma[k].col(axis).truncate().length().max(1e-12);
                for sign in [-1.0f32, 1.0] {
                    let mut p = DVec3::ZERO;
                    p[axis] = f64::from(sign * shell) / len;
                    let e = (ma[k].transform_point3(p) - mb[k].transform_point3(p)).length();
                    worst = worst.max(e as f32);
                }
            }
        }
    }
    worst
}
