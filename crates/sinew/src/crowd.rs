//! Many instances of one model, each with its own clip, time and speed, posed per frame.

use glam::Mat4;

use crate::animation::{Animation, Cursor};
use crate::error::JobError;
use crate::model::Model;
use crate::player::{LoopMode, Player};
use crate::pose::{local_to_model, skinning_matrices};
use crate::transform::Transform;

/// One character instance: its player, sampling cursor and pose buffers.
#[derive(Clone, Debug)]
pub struct Instance {
    /// Playback state (clip index into the animations, time, speed, loop mode).
    pub player: Player,
    /// Sampling cursor for the player's animation.
    pub cursor: Cursor,
    /// Local (to-parent) transforms.
    pub locals: Vec<Transform>,
    /// Model-space (to-root) matrices.
    pub model: Vec<Mat4>,
    /// Skinning matrices of each skin (`to_root * inverse_bind`).
    pub palettes: Vec<Vec<Mat4>>,
}

impl Instance {
    /// An instance playing `animations[clip]` from time `start`, at `speed`.
    pub fn new(
        model: &Model,
        animations: &[Animation],
        clip: usize,
        start: f32,
        speed: f32,
        mode: LoopMode,
    ) -> Self {
        let mut player = Player::new(clip, &model.clips[clip], mode);
        player.speed = speed;
        player.seek(start);
        Self {
            player,
            cursor: animations[clip].cursor(),
            locals: model.skeleton.rest.clone(),
            model: vec![Mat4::IDENTITY; model.skeleton.len()],
            palettes: model
                .skins
                .iter()
                .map(|s| vec![Mat4::IDENTITY; s.joints.len()])
                .collect(),
        }
    }

    /// Advances the player by `dt` and computes the pose: sample → to-root → palettes.
    /// Allocates nothing.
    pub fn update(
        &mut self,
        model: &Model,
        animations: &[Animation],
        dt: f32,
    ) -> Result<(), JobError> {
        self.player.advance(dt);
        let anim = &animations[self.player.clip];
        anim.sample(
            &mut self.cursor,
            &model.skeleton.rest,
            self.player.time(),
            &mut self.locals,
        )?;
        local_to_model(
            &model.skeleton.parents,
            &self.locals,
            Mat4::IDENTITY,
            &mut self.model,
        )?;
        for (skin, palette) in model.skins.iter().zip(&mut self.palettes) {
            skinning_matrices(&self.model, &skin.joints, &skin.inverse_binds, palette)?;
        }
        Ok(())
    }
}

/// Poses every instance for one frame on the calling thread.
pub fn update_crowd(
    model: &Model,
    animations: &[Animation],
    instances: &mut [Instance],
    dt: f32,
) -> Result<(), JobError> {
    instances
        .iter_mut()
        .try_for_each(|i| i.update(model, animations, dt))
}

/// Poses every instance for one frame, spread over rayon's thread pool.
#[cfg(feature = "rayon")]
pub fn update_crowd_parallel(
    model: &Model,
    animations: &[Animation],
    instances: &mut [Instance],
    dt: f32,
) -> Result<(), JobError> {
    use rayon::prelude::*;
    instances
        .par_iter_mut()
        .with_min_len(64)
        .try_for_each(|i| i.update(model, animations, dt))
}
