//! Many instances of one model, each with its own layer stack (clips, times, speeds, fades,
//! root motion), posed per frame, serially or on rayon's pool.
//!
//! An instance keeps only what outlives a frame: its [`Mixer`] and skinning palettes. Local transforms and to-root matrices are per-thread scratch ([`Scratch`]),
//! so a frame of 10,000 soldiers writes 10,000 palettes and nothing else.

use std::cell::RefCell;

use glam::Mat4;

use crate::error::JobError;
use crate::mixer::Mixer;
use crate::player::LoopMode;
use crate::pose::{local_to_model, model_and_palette, skinning_matrices};
use crate::rig::Rig;
use crate::transform::Transform;

/// Working buffers for posing one instance at a time (sized on first use, then reused).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    /// Local (to-parent) transforms of the instance being posed.
    pub locals: Vec<Transform>,
    /// Model-space (to-root) matrices of the instance being posed.
    pub model: Vec<Mat4>,
}

impl Scratch {
    fn fit(&mut self, bones: usize) {
        if self.locals.len() != bones {
            self.locals.resize(bones, Transform::IDENTITY);
            self.model.resize(bones, Mat4::IDENTITY);
        }
    }
}

/// One character instance: its layer stack (players, cursors, fades, root motion) and its
/// skinning palettes.
#[derive(Clone, Debug)]
pub struct Instance {
    /// Animation state: layers, events, root motion and world placement.
    pub mixer: Mixer,
    /// Skinning matrices of each skin (`to_root * inverse_bind`), column vectors.
    pub palettes: Vec<Vec<Mat4>>,
}

impl Instance {
    /// An instance playing animation `clip` of `rig` from clip time `start`, at `speed`.
    pub fn new(
        rig: &Rig,
        clip: usize,
        start: f32,
        speed: f32,
        mode: LoopMode,
    ) -> Result<Self, JobError> {
        let mut mixer = Mixer::new(rig);
        let layer = mixer.play(rig, clip, mode)?;
        if let Some(l) = mixer.layer_mut(layer) {
            l.player.speed = speed;
            l.player.seek(start);
        }
        Ok(Self {
            mixer,
            palettes: rig
                .skins()
                .iter()
                .map(|s| vec![Mat4::IDENTITY; s.joints.len()])
                .collect(),
        })
    }

    /// Advances the layers by `dt` and computes the palettes: sample and blend → to-root →
    /// palette. `scratch` receives the local and to-root transforms. Allocates nothing once
    /// `scratch` has been used for this model.
    pub fn update(&mut self, rig: &Rig, dt: f32, scratch: &mut Scratch) -> Result<(), JobError> {
        scratch.fit(rig.skeleton().len());
        self.mixer.update(rig, dt, &mut scratch.locals)?;
        // One pass when the only skin's joints are the bones in order (M3D-shaped models).
        if rig.bones_are_joints()
            && let ([skin], [palette]) = (rig.skins(), self.palettes.as_mut_slice())
        {
            return model_and_palette(
                &rig.skeleton().parents,
                &scratch.locals,
                &skin.inverse_binds,
                &mut scratch.model,
                palette,
            );
        }
        local_to_model(
            &rig.skeleton().parents,
            &scratch.locals,
            Mat4::IDENTITY,
            &mut scratch.model,
        )?;
        for (skin, palette) in rig.skins().iter().zip(&mut self.palettes) {
            skinning_matrices(&scratch.model, &skin.joints, &skin.inverse_binds, palette)?;
        }
        Ok(())
    }
}

/// Poses every instance for one frame on the calling thread.
pub fn update_crowd(
    rig: &Rig,
    instances: &mut [Instance],
    dt: f32,
    scratch: &mut Scratch,
) -> Result<(), JobError> {
    instances
        .iter_mut()
        .try_for_each(|i| i.update(rig, dt, scratch))
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Poses every instance for one frame, spread over rayon's thread pool (each worker thread
/// keeps its own [`Scratch`]).
#[cfg(feature = "rayon")]
pub fn update_crowd_parallel(
    rig: &Rig,
    instances: &mut [Instance],
    dt: f32,
) -> Result<(), JobError> {
    use rayon::prelude::*;
    instances.par_chunks_mut(64).try_for_each(|chunk| {
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            chunk.iter_mut().try_for_each(|i| i.update(rig, dt, &mut s))
        })
    })
}
