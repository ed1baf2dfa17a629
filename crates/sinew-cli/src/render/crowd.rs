//! `render --crowd N`: instances on a grid, each at its own clip time, drawn in one
//! instanced draw.

use anyhow::Result;
use glam::{Mat4, Vec3};
use sinew::{Character, Rig};

/// Most instances `--crowd` draws.
pub const MAX_CROWD: u32 = 10_000;

/// The crowd's instances: where each stands, its clip-time offset, its pose.
pub struct Crowd {
    /// Each instance's world transform.
    pub worlds: Vec<Mat4>,
    /// Each instance's time offset as a fraction of the clip.
    offsets: Vec<f32>,
    /// Each instance's pose (palettes only: the GPU skins).
    pub characters: Vec<Character>,
}

impl Crowd {
    /// `n` instances of a character whose bounds are `lo..hi`, skinned by `skinning`.
    pub fn new(n: u32, (lo, hi): (Vec3, Vec3), rig: &Rig, skinning: sinew::Skinning) -> Self {
        let (worlds, offsets) = layout(n, lo, hi).into_iter().unzip();
        let characters = (0..n)
            .map(|_| {
                let mut c = Character::posing_only(rig);
                c.skinning = skinning;
                c
            })
            .collect();
        Crowd {
            worlds,
            offsets,
            characters,
        }
    }

    /// `bounds` (one character's) grown to hold every instance.
    pub fn bounds(&self, bounds: (Vec3, Vec3)) -> (Vec3, Vec3) {
        let (mut lo, mut hi) = bounds;
        for m in &self.worlds {
            let t = m.w_axis.truncate();
            lo = lo.min(bounds.0 + t);
            hi = hi.max(bounds.1 + t);
        }
        (lo, hi)
    }

    /// Poses every instance for frame time `t` of the clip `start..end`: an animation
    /// plays each from its own offset, a still spreads them over the clip.
    pub fn pose(
        &mut self,
        rig: &Rig,
        clip: Option<usize>,
        (start, end): (f32, f32),
        t: f32,
        animated: bool,
    ) -> Result<()> {
        for (c, k) in self.characters.iter_mut().zip(&self.offsets) {
            let tk = if animated {
                start + ((t - start) / (end - start).max(1e-6) + k).fract() * (end - start)
            } else {
                start + k * (end - start)
            };
            c.pose(rig, clip, tk)?;
        }
        Ok(())
    }
}

/// The crowd's grid: instance `i`'s world transform and its time offset as a fraction of
/// the clip (spread by the golden ratio so neighbours differ), for `n` instances of a
/// character whose bounds are `lo..hi` (y up).
fn layout(n: u32, lo: Vec3, hi: Vec3) -> Vec<(Mat4, f32)> {
    let side = (n as f32).sqrt().ceil() as u32;
    let ext = hi - lo;
    let step = 1.25 * ext.x.max(ext.z).max(ext.y * 0.35);
    let centre = Vec3::new(0.5 * (lo.x + hi.x), 0.0, 0.5 * (lo.z + hi.z));
    (0..n)
        .map(|i| {
            let (col, row) = ((i % side) as f32, (i / side) as f32);
            let half = (side as f32 - 1.0) * 0.5;
            let at = Vec3::new((col - half) * step, 0.0, (row - half) * step) - centre;
            (Mat4::from_translation(at), (i as f32 * 0.618_034).fract())
        })
        .collect()
}
