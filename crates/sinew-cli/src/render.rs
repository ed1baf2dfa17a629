//! `sinew render`: a PNG of one frame or an animated GIF of a clip, on the GPU.

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame as GifFrame};
use sinew::Frame;
use sinew_formats::file::AtomicFile;
use sinew_render::{Camera, RenderOptions, Renderer, bounds_of_frame, bounds_over_clip};

use crate::load::model_name;
use crate::textures::load_textures;

/// Arguments of `sinew render`.
pub struct Args {
    pub model: Option<PathBuf>,
    pub clip: Option<String>,
    pub time: Option<f32>,
    pub frames: Option<usize>,
    pub fps: f32,
    pub size: Option<String>,
    pub out: PathBuf,
    /// True when `--out` was given (an existing file is replaced only then, or with --force).
    pub out_named: bool,
    pub force: bool,
    pub skeleton: bool,
    pub textures: Option<PathBuf>,
    /// A layer-stack spec for a still (see `pose_spec`).
    pub pose: Option<PathBuf>,
    /// Linear or dual-quaternion skinning.
    pub skinning: sinew::Skinning,
    /// Draw this many instances on a grid, each at its own clip time.
    pub crowd: Option<u32>,
}

/// Most instances `--crowd` draws.
pub const MAX_CROWD: u32 = 10_000;

/// The crowd's grid: instance `i`'s world transform and its time offset as a fraction of
/// the clip (spread by the golden ratio so neighbours differ), for `n` instances of a
/// character whose bounds are `lo..hi` (y up, facing `front`).
fn crowd_layout(n: u32, lo: glam::Vec3, hi: glam::Vec3) -> Vec<(glam::Mat4, f32)> {
    let side = (n as f32).sqrt().ceil() as u32;
    let ext = hi - lo;
    let step = 1.25 * ext.x.max(ext.z).max(ext.y * 0.35);
    let centre = glam::Vec3::new(0.5 * (lo.x + hi.x), 0.0, 0.5 * (lo.z + hi.z));
    (0..n)
        .map(|i| {
            let (col, row) = ((i % side) as f32, (i / side) as f32);
            let half = (side as f32 - 1.0) * 0.5;
            let at = glam::Vec3::new((col - half) * step, 0.0, (row - half) * step) - centre;
            (
                glam::Mat4::from_translation(at),
                (i as f32 * 0.618_034).fract(),
            )
        })
        .collect()
}

/// Most frames one GIF may hold (at the default 25 fps, 400 s of animation).
pub const MAX_FRAMES: usize = 10_000;

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| anyhow!("--size: expected WIDTHxHEIGHT, found '{s}'"))?;
    let side = |v: &str, what: &str| -> Result<u32> {
        v.trim().parse().map_err(|_| {
            anyhow!("--size: expected WIDTHxHEIGHT with whole numbers, found '{s}' (the {what} '{v}' is not one)")
        })
    };
    let (w, h) = (side(w, "width")?, side(h, "height")?);
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        bail!("--size: {w}x{h} is outside 16..=8192");
    }
    Ok((w, h))
}

/// Frames of a GIF: `--frames`, else the clip at `fps`; refused past [`MAX_FRAMES`].
fn frame_count(frames: Option<usize>, start: f32, end: f32, fps: f32) -> Result<usize> {
    let n = match frames {
        Some(n) => n as f64,
        None => ((end as f64 - start as f64) * fps as f64).round().max(1.0),
    };
    if !(1.0..=MAX_FRAMES as f64).contains(&n) {
        bail!(
            "--frames: {n} frames ({:.3} s at {fps} fps) is outside 1..={MAX_FRAMES}; pass a smaller --frames or --fps",
            end as f64 - start as f64
        );
    }
    Ok(n as usize)
}

/// `sinew render`.
pub fn run(a: Args) -> Result<()> {
    // Everything that can be refused is refused before the GPU or the output file is touched.
    let ext = a
        .out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let gif = match ext.as_str() {
        "png" => false,
        "gif" => true,
        other => bail!(
            "--out {}: cannot write '.{other}' images (expected .png for a frame or .gif for the clip)",
            a.out.display()
        ),
    };
    if a.pose.is_some() && (gif || a.clip.is_some() || a.time.is_some()) {
        bail!(
            "--pose renders one still of its own layers: it takes a .png --out and neither --clip nor --time"
        );
    }
    if a.crowd.is_some() && a.pose.is_some() {
        bail!("--crowd plays the clip on every instance: it does not take --pose");
    }
    if let Some(c) = a.crowd
        && !(1..=MAX_CROWD).contains(&c)
    {
        bail!("--crowd {c}: expected 1..={MAX_CROWD} instances");
    }
    crate::load::check_output(&a.out, a.out_named, a.force)?;
    let crate::load::Loaded { model, compressed } = crate::load::load_runtime(a.model.as_deref())?;
    let mut frame_rig = crate::load::rig(&model, compressed)?;
    let mut spec = match &a.pose {
        Some(p) => Some(crate::pose_spec::load(p, &model, &mut frame_rig)?),
        None => None,
    };
    let clip = match &a.clip {
        Some(c) => Some(
            model
                .find_clip(c)
                .ok_or_else(|| anyhow!("no clip '{c}' in {}", model_name(a.model.as_deref())))?,
        ),
        None if model.clips.is_empty() => None,
        None => Some(0),
    };
    let (w, h) = match &a.size {
        Some(s) => parse_size(s)?,
        None if gif => (400, 400),
        None => (800, 800),
    };
    let (start, end) = clip.map_or((0.0, 0.0), |c| model.clips[c].time_range());
    let n = if gif {
        frame_count(a.frames, start, end, a.fps)?
    } else {
        1
    };
    let textures = load_textures(&model, a.model.as_deref(), a.textures.as_deref());
    let mut renderer = Renderer::headless()?;
    let mut gpu = renderer.upload(&model, &textures)?;
    for w in &gpu.warnings {
        eprintln!("warning: {w}");
    }
    let mut frame = Frame::new(&model);
    frame.skinning = a.skinning;
    // A still of a layer stack is framed on that pose; a clip on its whole motion.
    let bounds = match &mut spec {
        Some(spec) => {
            spec.evaluate(&model, &frame_rig, &mut frame)?;
            frame.skin(&model, &frame_rig, false)?;
            bounds_of_frame(&model, &frame)
        }
        None => bounds_over_clip(&model, clip),
    };
    let crowd = a.crowd.map(|n| crowd_layout(n, bounds.0, bounds.1));
    let mut crowd_frames: Vec<Frame> = crowd.as_ref().map_or_else(Vec::new, |c| {
        c.iter()
            .map(|_| {
                let mut f = Frame::posing_only(&model);
                f.skinning = a.skinning;
                f
            })
            .collect()
    });
    let worlds: Vec<glam::Mat4> = crowd
        .as_ref()
        .map_or_else(Vec::new, |c| c.iter().map(|x| x.0).collect());
    let bounds = match &crowd {
        Some(c) => {
            let (mut lo, mut hi) = bounds;
            for (m, _) in c {
                let t = m.w_axis.truncate();
                lo = lo.min(bounds.0 + t);
                hi = hi.max(bounds.1 + t);
            }
            (lo, hi)
        }
        None => bounds,
    };
    let camera = Camera::framing(
        bounds.0,
        bounds.1,
        w as f32 / h as f32,
        sinew_render::facing(&model),
    );
    // A crowd's box is wide and flat: its bounding sphere frames it from too far.
    let camera = if crowd.is_some() {
        camera.orbit(0.0, 0.2, 0.8)
    } else {
        camera
    };
    // A motion without a mesh (BVH) is drawn as its bones.
    let opts = RenderOptions {
        width: w,
        height: h,
        skeleton: a.skeleton || model.vertex_count() == 0,
        ..Default::default()
    };
    if gif {
        let bar = indicatif::ProgressBar::new(n as u64)
            .with_message(format!("rendering {}", a.out.display()));
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} {bar:40} {pos}/{len} frames, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let mut file =
            AtomicFile::create(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
        let mut enc = GifEncoder::new_with_speed(&mut file, 10);
        enc.set_repeat(Repeat::Infinite)?;
        for i in 0..n {
            let t = (start as f64 + (end as f64 - start as f64) * i as f64 / n as f64) as f32;
            let img = if let Some(c) = &crowd {
                for (f, (_, k)) in crowd_frames.iter_mut().zip(c) {
                    let tk =
                        start + ((t - start) / (end - start).max(1e-6) + k).fract() * (end - start);
                    f.pose(&model, &frame_rig, clip, tk)?;
                }
                renderer.update_instances(&mut gpu, &model, &crowd_frames, &worlds)?;
                renderer.render_instances(&gpu, &camera, bounds, &opts)?
            } else {
                frame.pose(&model, &frame_rig, clip, t)?;
                renderer.render(&gpu, &model, &frame, &camera, bounds, &opts)?
            };
            enc.encode_frame(GifFrame::from_parts(
                img,
                0,
                0,
                Delay::from_numer_denom_ms(1000, a.fps.clamp(1.0, 1000.0) as u32),
            ))?;
            bar.inc(1);
        }
        bar.finish_and_clear();
        // Dropping the encoder writes the GIF trailer; only then is the file complete.
        drop(enc);
        file.commit()
            .with_context(|| format!("writing {}", a.out.display()))?;
        eprintln!(
            "wrote {} ({n} frames, {w}x{h}, {})",
            a.out.display(),
            renderer.gpu.describe()
        );
    } else {
        let t = a.time.unwrap_or(start + (end - start) / 3.0);
        let img = if let Some(c) = &crowd {
            for (f, (_, k)) in crowd_frames.iter_mut().zip(c) {
                f.pose(&model, &frame_rig, clip, start + k * (end - start))?;
            }
            renderer.update_instances(&mut gpu, &model, &crowd_frames, &worlds)?;
            renderer.render_instances(&gpu, &camera, bounds, &opts)?
        } else {
            match &mut spec {
                Some(spec) => spec.evaluate(&model, &frame_rig, &mut frame)?,
                None => frame.pose(&model, &frame_rig, clip, t)?,
            }
            renderer.render(&gpu, &model, &frame, &camera, bounds, &opts)?
        };
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .context("encoding the PNG")?;
        sinew_formats::file::write_atomic(&a.out, &png)
            .with_context(|| format!("writing {}", a.out.display()))?;
        let what = match (&a.pose, a.crowd) {
            (Some(p), _) => format!("pose {}", p.display()),
            (None, Some(n)) => format!("{n} instances, each at its own time"),
            (None, None) => format!("t = {t}"),
        };
        eprintln!(
            "wrote {} ({what}, {w}x{h}, {})",
            a.out.display(),
            renderer.gpu.describe()
        );
    }
    Ok(())
}
