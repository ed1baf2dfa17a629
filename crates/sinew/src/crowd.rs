//! Many characters of one rig, each with its own layer stack (clips, times, speeds, fades,
//! root motion), posed per frame — serially, or spread over rayon's thread pool. A crowd is
//! a slice of [`Character`]s (posing-only ones, [`Character::playing`], when the GPU skins
//! them): the same type and the same fast path as a single character.

use crate::character::Character;
use crate::error::JobError;
use crate::rig::Rig;

/// Poses every character for one frame on the calling thread ([`Character::update`]).
pub fn update_crowd(rig: &Rig, characters: &mut [Character], dt: f32) -> Result<(), JobError> {
    characters.iter_mut().try_for_each(|c| c.update(rig, dt))
}

/// Poses every character for one frame, spread over rayon's thread pool in chunks of 64.
#[cfg(feature = "rayon")]
pub fn update_crowd_parallel(
    rig: &Rig,
    characters: &mut [Character],
    dt: f32,
) -> Result<(), JobError> {
    use rayon::prelude::*;
    characters
        .par_chunks_mut(64)
        .try_for_each(|chunk| chunk.iter_mut().try_for_each(|c| c.update(rig, dt)))
}
