//! Plays a clip: build the runtime form of a model once (the rig), give a character its
//! mixer and buffers, then per frame advance it (layers, to-root, palettes) and skin its
//! vertices on the CPU.
//!
//! Run: `cargo run -p sinew --example play_clip`

use sinew::{Character, LoopMode, Rig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The built-in character (a file would come from `sinew_formats::load`).
    let model = sinew_offline::demo::build();
    let rig = Rig::build(&model).unwrap();
    let walk = model.find_clip("walk").ok_or("the demo has a walk")?;

    // Per character: its mixer (what plays) and buffers, allocated once.
    let mut frame = Character::new(&rig);
    frame.mixer.play(&rig, walk, LoopMode::Loop)?;

    let hand = model
        .skeleton
        .find("hand_l")
        .ok_or("the demo has a left hand")?;
    for step in 0..=60 {
        frame.update(&rig, 1.0 / 60.0)?;
        frame.skin(&rig, true)?;
        if step % 15 == 0 {
            let p = frame.to_root[hand].w_axis;
            println!(
                "t = {:.2} s: left hand at ({:+.3}, {:+.3}, {:+.3}) m, first vertex at {:.3?}",
                step as f32 / 60.0,
                p.x,
                p.y,
                p.z,
                frame.skinned[0].positions[0]
            );
        }
    }
    Ok(())
}
