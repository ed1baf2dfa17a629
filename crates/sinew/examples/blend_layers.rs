//! Blends layers: a walk on the whole body, a wave on the upper body only (a mask from the
//! spine down its subtree), and an additive nod of the head on top, then a cross-fade.
//!
//! Run: `cargo run -p sinew --example blend_layers`

use sinew::mask::build_mask;
use sinew::mixer::{CrossFade, LayerOptions};
use sinew::{Character, LoopMode, Mixer, Rig};
use sinew_offline::additive::{Reference, add_to_rig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = sinew_offline::demo::build();
    let mut rig = Rig::build(&model).unwrap();
    let walk = model.find_clip("walk").ok_or("walk")?;
    let wave = model.find_clip("wave").ok_or("wave")?;
    // The wave's deltas from its first frame, built offline, played as an additive layer.
    let wave_delta = add_to_rig(&mut rig, &model, wave, Reference::Start)?;

    let mut mixer = Mixer::new(&rig);
    let mut frame = Character::new(&rig);
    mixer.play(&rig, walk, LoopMode::Loop)?;
    // Upper body: weight 1 from the spine down, 0 elsewhere.
    let upper = build_mask(&model.skeleton, 0.0, &[("spine", 1.0)])?;
    let masked = LayerOptions {
        weight: 0.7,
        mask: Some(upper.into()),
        ..Default::default()
    };
    mixer.add_layer(&rig, wave, masked)?;
    let additive = LayerOptions {
        weight: 0.5,
        ..Default::default()
    };
    mixer.add_layer(&rig, wave_delta, additive)?;

    let head = model.skeleton.find("head").ok_or("head")?;
    let thigh = model.skeleton.find("thigh_l").ok_or("thigh")?;
    for step in 0..90 {
        if step == 45 {
            // Walk → wave over 0.3 s, in phase.
            mixer.cross_fade(&rig, wave, CrossFade::new(0.3).synced())?;
        }
        mixer.update(&rig, 1.0 / 60.0, &mut frame.locals)?;
        frame.pose_from_locals(&rig)?;
        if step % 15 == 0 {
            println!(
                "step {step:2}: {} layers, head rotation {:.3?}, left thigh rotation {:.3?}",
                mixer.layers().len(),
                frame.locals[head].rotation,
                frame.locals[thigh].rotation
            );
        }
    }
    Ok(())
}
