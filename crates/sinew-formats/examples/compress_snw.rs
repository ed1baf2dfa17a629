//! Compresses a model's clips within an error bound, writes them with the model as a `.snw`
//! runtime file, reads it back (the clips sample the file's buffer in place) and plays it.
//!
//! Run: `cargo run -p sinew-formats --example compress_snw [MODEL]` (default: the built-in
//! character).

use sinew::{Character, LoopMode, Mixer, Rig};
use sinew_offline::compress::{Settings, compress};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = match std::env::args().nth(1) {
        Some(path) => sinew_formats::load(&path)?,
        None => sinew_offline::demo::build(),
    };
    // ACL's defaults (0.01 cm measured 3 cm from every joint, through the whole chain),
    // in the model's own units.
    let settings = Settings::for_model(&model);
    let mut clips = Vec::new();
    for i in 0..model.clips.len() {
        let (clip, report) = compress(&model, i, &settings)?;
        println!(
            "clip {:?}: {} → {} bytes, worst error {:.2e} (tolerance {:.2e})",
            model.clips[i].name,
            report.raw_bytes,
            report.compressed_bytes,
            report.virtual_error.max,
            settings.tolerance
        );
        clips.push(clip);
    }

    let bytes = sinew_formats::snw::write_snw(&model, &clips)?;
    let snw = sinew_formats::snw::read_snw("in memory.snw", &bytes)?;
    println!("the .snw file: {} bytes", bytes.len());

    // Play the compressed clips with the same mixer and frame as raw ones. The rig samples
    // the file's blocks; the model keeps the clips' names and ranges, decoded once.
    let model = snw.model_with_clips();
    let rig = Rig::with_compressed(&model, snw.clips)?;
    let mut mixer = Mixer::new(&rig);
    let mut frame = Character::new(&rig);
    if rig.animations().is_empty() {
        return Ok(());
    }
    mixer.play(&rig, 0, LoopMode::Loop)?;
    for _ in 0..30 {
        mixer.update(&rig, 1.0 / 30.0, &mut frame.locals)?;
        frame.pose_from_locals(&rig)?;
    }
    println!(
        "played 1 s of the first compressed clip; root at {:.3}",
        frame.to_root[0].w_axis
    );
    Ok(())
}
