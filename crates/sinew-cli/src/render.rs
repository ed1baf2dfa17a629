//! `sinew render`: a PNG of one frame or an animated GIF of a clip, on the GPU.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame as GifFrame};
use sinew::{Frame, Model};
use sinew_render::texture::Image;
use sinew_render::{Camera, RenderOptions, Renderer, bounds_over_clip};

use crate::load::{load, model_name};

/// Arguments of `sinew render`.
pub struct Args {
    pub model: Option<PathBuf>,
    pub clip: Option<String>,
    pub time: Option<f32>,
    pub frames: Option<usize>,
    pub fps: f32,
    pub size: Option<String>,
    pub out: PathBuf,
    pub skeleton: bool,
    pub textures: Option<PathBuf>,
}

/// Decoded textures for every map a material names: embedded images first, then files
/// beside the model and in `extra`; a missing one is a warning (the colour is used).
pub fn load_textures(
    model: &Model,
    model_path: Option<&Path>,
    extra: Option<&Path>,
) -> HashMap<String, Image> {
    let mut dirs: Vec<&Path> = Vec::new();
    if let Some(d) = model_path.and_then(Path::parent) {
        dirs.push(d);
    }
    if let Some(d) = extra {
        dirs.push(d);
    }
    let mut out = HashMap::new();
    let names = model
        .materials
        .iter()
        .flat_map(|m| [&m.diffuse_map, &m.normal_map])
        .flatten();
    for name in names {
        if out.contains_key(name) {
            continue;
        }
        let bytes = match model.images.iter().find(|i| &i.name == name) {
            Some(img) => Some(img.bytes.clone()),
            None => sinew_formats::texture::find(name, &dirs).and_then(|p| std::fs::read(p).ok()),
        };
        match bytes.map(|b| (sinew_formats::texture::decode(name, &b), b)) {
            Some((Ok(t), b)) => {
                // BC1/BC3/BC5 DDS blocks go to the GPU as they are where it samples them.
                let bc = sinew_formats::texture::dds_blocks(&b).map(|x| (x.bc, x.blocks));
                out.insert(
                    name.clone(),
                    Image {
                        width: t.width,
                        height: t.height,
                        rgba: t.pixels,
                        bc,
                    },
                );
            }
            Some((Err(e), _)) => eprintln!("warning: texture {e}; using the material colour"),
            None => eprintln!(
                "warning: texture '{name}' not found (looked in {}); using the material colour",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
    out
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| anyhow!("--size: expected WIDTHxHEIGHT, found '{s}'"))?;
    let (w, h): (u32, u32) = (w.trim().parse()?, h.trim().parse()?);
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        bail!("--size: {w}x{h} is outside 16..=8192");
    }
    Ok((w, h))
}

/// `sinew render`.
pub fn run(a: Args) -> Result<()> {
    let model = load(a.model.as_deref())?;
    let clip = match &a.clip {
        Some(c) => Some(
            model
                .find_clip(c)
                .ok_or_else(|| anyhow!("no clip '{c}' in {}", model_name(a.model.as_deref())))?,
        ),
        None if model.clips.is_empty() => None,
        None => Some(0),
    };
    let gif = a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    let (w, h) = match &a.size {
        Some(s) => parse_size(s)?,
        None if gif => (400, 400),
        None => (800, 800),
    };
    let textures = load_textures(&model, a.model.as_deref(), a.textures.as_deref());
    let mut renderer = Renderer::headless()?;
    let gpu = renderer.upload(&model, &textures)?;
    let bounds = bounds_over_clip(&model, clip);
    let camera = Camera::framing(
        bounds.0,
        bounds.1,
        w as f32 / h as f32,
        sinew_render::facing(&model),
    );
    let opts = RenderOptions {
        width: w,
        height: h,
        skeleton: a.skeleton,
        ..Default::default()
    };
    let mut frame = Frame::new(&model);
    let (start, end) = clip.map_or((0.0, 0.0), |c| model.clips[c].time_range());
    if gif {
        let n = a
            .frames
            .unwrap_or(((end - start) * a.fps).round().max(1.0) as usize)
            .max(1);
        let bar = indicatif::ProgressBar::new(n as u64)
            .with_message(format!("rendering {}", a.out.display()));
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} {bar:40} {pos}/{len} frames, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let file = std::fs::File::create(&a.out)
            .with_context(|| format!("creating {}", a.out.display()))?;
        let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
        enc.set_repeat(Repeat::Infinite)?;
        for i in 0..n {
            let t = start + (end - start) * i as f32 / n as f32;
            frame.evaluate(&model, clip, t, false)?;
            let img = renderer.render(&gpu, &model, &frame, &camera, bounds, &opts)?;
            enc.encode_frame(GifFrame::from_parts(
                img,
                0,
                0,
                Delay::from_numer_denom_ms(1000, a.fps.max(1.0) as u32),
            ))?;
            bar.inc(1);
        }
        bar.finish_and_clear();
        eprintln!(
            "wrote {} ({n} frames, {w}x{h}, {})",
            a.out.display(),
            renderer.gpu.describe()
        );
    } else {
        let t = a.time.unwrap_or(start + (end - start) / 3.0);
        frame.evaluate(&model, clip, t, false)?;
        let img = renderer.render(&gpu, &model, &frame, &camera, bounds, &opts)?;
        img.save(&a.out)
            .with_context(|| format!("writing {}", a.out.display()))?;
        eprintln!(
            "wrote {} (t = {t}, {w}x{h}, {})",
            a.out.display(),
            renderer.gpu.describe()
        );
    }
    Ok(())
}
