//! Many characters of one rig, each with its own layer stack (clips, times, speeds, fades,
//! root motion), posed per frame — serially, or spread over rayon's thread pool. A crowd is
//! a slice of [`Character`]s (posing-only ones, [`Character::playing`], when the GPU skins
//! them): the same type and the same per-frame path ([`Character::update_into`]) as a
//! single character. What outlives the frame is kept per character (mixer, palettes, morph
//! weights); the local pose and to-root matrices of the character being posed are one
//! per-thread scratch pair, so a frame of 10,000 soldiers writes 10,000 palettes and little
//! else. A crowd member's own `locals` and `to_root` are left as they were: call
//! [`Character::update`] (or [`Character::pose_from_locals`]) on one whose bones you read.

use std::cell::RefCell;

use glam::Mat4;

use crate::character::Character;
use crate::error::JobError;
use crate::rig::Rig;
use crate::transform::Transform;

/// The local pose and to-root matrices of the character being posed, reused for the next.
#[derive(Default)]
struct Scratch {
    locals: Vec<Transform>,
    to_root: Vec<Mat4>,
}

impl Scratch {
    fn fit(&mut self, bones: usize) {
        if self.locals.len() != bones {
            self.locals.resize(bones, Transform::IDENTITY);
            self.to_root.resize(bones, Mat4::IDENTITY);
        }
    }

    fn pose(&mut self, rig: &Rig, characters: &mut [Character], dt: f32) -> Result<(), JobError> {
        self.fit(rig.bone_count());
        characters
            .iter_mut()
            .try_for_each(|c| c.update_into(rig, dt, &mut self.locals, &mut self.to_root))
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Poses every character for one frame on the calling thread (palettes and morph weights;
/// see the module note).
pub fn update_crowd(rig: &Rig, characters: &mut [Character], dt: f32) -> Result<(), JobError> {
    SCRATCH.with(|s| s.borrow_mut().pose(rig, characters, dt))
}

/// Poses every character for one frame, spread over rayon's thread pool in chunks of 64
/// (each worker thread with its own scratch).
#[cfg(feature = "rayon")]
pub fn update_crowd_parallel(
    rig: &Rig,
    characters: &mut [Character],
    dt: f32,
) -> Result<(), JobError> {
    use rayon::prelude::*;
    characters
        .par_chunks_mut(64)
        .try_for_each(|chunk| SCRATCH.with(|s| s.borrow_mut().pose(rig, chunk, dt)))
}
