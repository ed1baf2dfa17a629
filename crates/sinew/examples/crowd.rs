//! A crowd: 200 characters of one model, each with its own clip, start time and speed,
//! posed every frame on rayon's thread pool (palettes only; skin on the GPU or on the CPU).
//!
//! Run: `cargo run -p sinew --release --example crowd`

use std::time::Instant;

use sinew::crowd::{update_crowd, update_crowd_parallel};
use sinew::{Character, LoopMode, Rig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = sinew_offline::demo::build();
    let rig = Rig::build(&model).unwrap();
    let clips = model.clips.len();
    let mut crowd = (0..200)
        .map(|i| {
            let speed = 0.8 + 0.002 * i as f32;
            Character::playing(&rig, i % clips, 0.01 * i as f32, speed, LoopMode::Loop)
        })
        .collect::<Result<Vec<_>, _>>()?;

    let frames = 60;
    let serial = Instant::now();
    for _ in 0..frames {
        update_crowd(&rig, &mut crowd, 1.0 / 60.0)?;
    }
    let serial = serial.elapsed();
    let parallel = Instant::now();
    for _ in 0..frames {
        update_crowd_parallel(&rig, &mut crowd, 1.0 / 60.0)?;
    }
    let parallel = parallel.elapsed();
    println!(
        "{} characters, {frames} frames: {:.1} µs per frame serially, {:.1} µs on rayon's pool",
        crowd.len(),
        serial.as_secs_f64() * 1e6 / frames as f64,
        parallel.as_secs_f64() * 1e6 / frames as f64
    );
    // Each instance holds its skinning palettes, ready for upload or CPU skinning.
    let skin = rig.fast_skins()[0]
        .as_ref()
        .ok_or("the demo's mesh is skinned")?;
    let mut vertices = skin.output();
    skin.skin_mesh_order(&crowd[7].palettes[0], &mut vertices)?;
    println!("character 7's first vertex: {:.3?}", vertices.positions[0]);
    Ok(())
}
