//! Renders a character headless to a PNG: the renderer on whatever adapter there is (a GPU,
//! or Mesa's lavapipe/llvmpipe), the clip posed on the CPU, skinned on the GPU.
//!
//! Run: `cargo run -p sinew-render --example render_png [OUT.png]` (default `walk.png`).

use sinew::{Character, Rig};
use sinew_render::{Camera, RenderOptions, Renderer, Textures, bounds_over_clip, facing};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "walk.png".into());
    let model = sinew_offline::demo::build();
    let rig = Rig::build(&model).unwrap();
    let walk = model.find_clip("walk").ok_or("the demo has a walk")?;

    // Pose at 0.4 s: sample, to-root, palettes (the GPU skins from them).
    let mut frame = Character::new(&rig);
    frame.evaluate(&rig, Some(walk), 0.4, false)?;

    let mut renderer = Renderer::headless()?;
    println!("adapter: {}", renderer.gpu.describe());
    let uploaded = renderer.upload(&model, &Textures::default())?;
    // One framing for the whole clip, from the character's front.
    let bounds = bounds_over_clip(&model, Some(walk));
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&model));
    let options = RenderOptions {
        width: 480,
        height: 480,
        skeleton: true,
        ..Default::default()
    };
    let image = renderer.render(&uploaded, &model, &frame, &camera, bounds, &options)?;
    image.save(&out)?;
    println!("wrote {out} ({}x{})", image.width(), image.height());
    Ok(())
}
