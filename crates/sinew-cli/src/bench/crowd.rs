//! The crowd figure: N characters, each its own clip, start time and speed, one frame, on
//! rayon's threads and on one. Its memory is known before anything is allocated: a crowd
//! past the budget is refused, with the numbers.

use anyhow::{Result, bail};
use sinew::crowd::{update_crowd, update_crowd_parallel};
use sinew::{Character, LoopMode, Model, Rig};

use super::median_ns;

/// Memory the crowd benchmark may use (2 GiB).
const MAX_CROWD_BYTES: u64 = 2 << 30;

/// One frame of the crowd (ns): on rayon's threads, and on one.
pub(crate) struct CrowdFigures {
    /// On rayon's threads.
    pub parallel_ns: f64,
    /// On the calling thread.
    pub serial_ns: f64,
}

/// Measures a crowd of `instances` characters (`mixer_heap_bytes`: one mixer's heap, for
/// the memory budget).
pub(crate) fn measure(
    model: &Model,
    rig: &Rig,
    instances: usize,
    mixer_heap_bytes: usize,
) -> Result<CrowdFigures> {
    let bones = model.skeleton.len();
    let per_instance = std::mem::size_of::<Character>()
        + model
            .skins
            .iter()
            .map(|s| s.joints.len() * std::mem::size_of::<glam::Mat4>() + 24)
            .sum::<usize>()
        + bones * (std::mem::size_of::<sinew::Transform>() + std::mem::size_of::<glam::Mat4>())
        + model
            .meshes
            .iter()
            .map(|m| m.morph_targets.len() * 4 + 24)
            .sum::<usize>()
        + mixer_heap_bytes;
    let need = per_instance as u64 * instances as u64;
    if need > MAX_CROWD_BYTES {
        bail!(
            "--instances {instances}: the crowd would need {need} bytes ({per_instance} per instance), more than the {MAX_CROWD_BYTES} bytes this benchmark allows"
        );
    }
    let mut crowd: Vec<Character> = (0..instances)
        .map(|i| {
            let c = i % rig.animations().len();
            let (s, e) = model.clips[c].time_range();
            Character::playing(
                rig,
                c,
                s + (e - s) * ((i * 7919) % 1000) as f32 / 1000.0,
                0.5 + (i % 5) as f32 * 0.25,
                LoopMode::Loop,
            )
        })
        .collect::<Result<_, _>>()?;
    let crowd_ns = median_ns(|| update_crowd_parallel(rig, &mut crowd, 1.0 / 60.0).unwrap());
    let crowd_serial_ns = median_ns(|| update_crowd(rig, &mut crowd, 1.0 / 60.0).unwrap());

    Ok(CrowdFigures {
        parallel_ns: crowd_ns,
        serial_ns: crowd_serial_ns,
    })
}
