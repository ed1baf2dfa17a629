//! `sinew render`: a PNG of one frame, an animation (GIF, APNG, a PNG sequence) or a sprite
//! sheet of a clip, on the GPU, with the camera, background and ground chosen.

mod output;

use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};
use sinew::Character;
use sinew_render::{Camera, RenderOptions, Renderer, bounds_of_frame, bounds_over_clip};

use crate::load::model_name;
use crate::textures::load_textures;
use output::{Animation, Kind, Shot};

/// How the camera frames the character.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Fit {
    /// The whole clip's motion (the picture does not move with the character).
    Clip,
    /// Each drawn pose on its own.
    Frame,
}

/// Arguments of `sinew render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file; the built-in demo character when absent.
    pub model: Option<PathBuf>,
    /// Clip name or index (default: the first clip; the rest pose if there is none).
    #[arg(long)]
    pub clip: Option<String>,
    /// Clip time of a single frame (PNG); default a third into the clip.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::finite_f32)]
    pub time: Option<f32>,
    /// Number of frames of an animation (GIF, at most 10000); default the whole clip at
    /// --fps.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Frames per second of an animation (0.1 to 1000).
    #[arg(long, default_value_t = 25.0, value_parser = crate::fps)]
    pub fps: f32,
    /// Image size, WIDTHxHEIGHT (default 800x800 for PNG, 400x400 for GIF).
    #[arg(long)]
    pub size: Option<String>,
    /// Output file: .png (one frame; several with --sequence or --sheet), .gif or .apng
    /// (the clip); default sinew.png, which is not
    /// replaced if it exists unless named here or with --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output file that was not named with --out.
    #[arg(long)]
    pub force: bool,
    /// Draw the bones over the mesh.
    #[arg(long)]
    pub skeleton: bool,
    /// Another folder to look for texture files in (names match without regard to case).
    #[arg(long)]
    pub textures: Option<PathBuf>,
    /// A still of a layer stack from a JSON spec (as `sample --pose`); PNG only.
    #[arg(long)]
    pub pose: Option<PathBuf>,
    /// Skinning: 'lbs' (linear blend, the book's) or 'dq' (dual quaternion).
    #[arg(long, default_value = "lbs")]
    pub skinning: sinew::Skinning,
    /// Draw N instances on a grid, each at its own clip time (meshes uploaded once,
    /// one instanced draw).
    #[arg(long)]
    pub crowd: Option<u32>,
    /// Camera yaw in degrees around the character from its front, toward its left.
    #[arg(long, default_value_t = DEFAULT_YAW_DEGREES, allow_hyphen_values = true, value_parser = crate::finite_f32)]
    pub yaw: f32,
    /// Camera pitch in degrees above the horizon (-89 to 89).
    #[arg(long, default_value_t = DEFAULT_PITCH_DEGREES, allow_hyphen_values = true, value_parser = crate::finite_f32)]
    pub pitch: f32,
    /// Camera distance from the framed box's centre, in model units (default: fitted).
    #[arg(long, value_parser = crate::finite_f32)]
    pub distance: Option<f32>,
    /// Vertical field of view in degrees.
    #[arg(long, default_value_t = 35.0, value_parser = crate::finite_f32)]
    pub fov: f32,
    /// What the camera frames: the whole clip's motion, or each drawn pose (default: the
    /// pose for a still, the clip for an animation or sheet).
    #[arg(long, value_enum)]
    pub fit: Option<Fit>,
    /// Background: 'transparent' (PNG and APNG with alpha), #rrggbb[aa], or black,
    /// white, grey, default.
    #[arg(long, default_value = "default", value_parser = parse_background)]
    pub background: [f32; 4],
    /// Leave out the ground and the shadow (for compositing, thumbnails and sprites).
    #[arg(long)]
    pub no_ground: bool,
    /// With a .png --out: write each frame as its own PNG, OUT_0000.png, OUT_0001.png, ...
    #[arg(long)]
    pub sequence: bool,
    /// With a .png --out: a sprite sheet of COLSxROWS cells (frames in rows, direction
    /// after direction) and its JSON atlas beside it (OUT.json).
    #[arg(long, value_parser = parse_sheet)]
    pub sheet: Option<(u32, u32)>,
    /// With --sheet: this many directions, the camera turned 360/N degrees each time
    /// (8 for the 2D games' eight-way sprites).
    #[arg(long, default_value_t = 1)]
    pub directions: u32,
}

/// `--background`: `transparent`, `#rrggbb`, `#rrggbbaa` (or without the `#`), or a name
/// (`black`, `white`, `grey`/`gray`, `default`).
pub fn parse_background(s: &str) -> Result<[f32; 4], String> {
    let t = s.trim().to_ascii_lowercase();
    let named = match t.as_str() {
        "transparent" | "none" => Some([0.0, 0.0, 0.0, 0.0]),
        "default" => Some(sinew_render::renderer::BACKGROUND),
        "black" => Some([0.0, 0.0, 0.0, 1.0]),
        "white" => Some([1.0, 1.0, 1.0, 1.0]),
        "grey" | "gray" => Some([0.5, 0.5, 0.5, 1.0]),
        _ => None,
    };
    if let Some(c) = named {
        return Ok(c);
    }
    let hex = t.strip_prefix('#').unwrap_or(&t);
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
    let parsed = match hex.len() {
        6 | 8 if hex.is_ascii() => {
            let b: Option<Vec<u8>> = (0..hex.len() / 2).map(|k| byte(2 * k)).collect();
            b.map(|b| {
                let c = |k: usize| b.get(k).map_or(1.0, |v| *v as f32 / 255.0);
                [c(0), c(1), c(2), c(3)]
            })
        }
        _ => None,
    };
    parsed.ok_or_else(|| {
        format!("expected 'transparent', a colour name (black, white, grey, default) or #rrggbb[aa], found '{s}'")
    })
}

/// `--sheet COLSxROWS`.
pub fn parse_sheet(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("expected COLSxROWS (such as 8x4), found '{s}'");
    let (c, r) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (c, r): (u32, u32) = (
        c.trim().parse().map_err(|_| bad())?,
        r.trim().parse().map_err(|_| bad())?,
    );
    if c == 0 || r == 0 || c * r > MAX_FRAMES as u32 {
        return Err(format!("{c}x{r}: expected 1 to {MAX_FRAMES} cells"));
    }
    Ok((c, r))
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
    // `--out` is named by the user (replaced if it exists), or the default `sinew.png` (not).
    let out_named = a.out.is_some();
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("sinew.png"));
    let ground = !a.no_ground;
    // Everything that can be refused is refused before the GPU or the output file is touched.
    let kind = Kind::of(&out, a.sequence, a.sheet)?;
    if a.pose.is_some() && (kind.animated() || a.clip.is_some() || a.time.is_some()) {
        bail!(
            "--pose renders one still of its own layers: it takes a .png --out and neither --clip nor --time"
        );
    }
    if a.crowd.is_some() && (a.pose.is_some() || matches!(kind, Kind::Sheet { .. })) {
        bail!("--crowd plays the clip on every instance: it takes neither --pose nor --sheet");
    }
    if let Some(c) = a.crowd
        && !(1..=MAX_CROWD).contains(&c)
    {
        bail!("--crowd {c}: expected 1..={MAX_CROWD} instances");
    }
    if !(1..=360).contains(&a.directions) {
        bail!("--directions {}: expected 1 to 360", a.directions);
    }
    if a.directions > 1 && !matches!(kind, Kind::Sheet { .. }) {
        bail!("--directions turns the camera for a sprite sheet: it needs --sheet COLSxROWS");
    }
    if !(1.0..=170.0).contains(&a.fov) {
        bail!("--fov {}: expected 1 to 170 degrees", a.fov);
    }
    if let Some(d) = a.distance
        && !(d.is_finite() && d > 0.0)
    {
        bail!("--distance {d}: expected a distance above 0");
    }
    if a.background[3] < 1.0 && kind == Kind::Gif {
        eprintln!("note: a GIF's transparency is all or nothing: use .apng or .png for soft edges");
    }
    crate::load::check_output(&out, out_named, a.force)?;
    let (model, mut frame_rig) = crate::load::load_rig(a.model.as_deref())?;
    let mut spec = match &a.pose {
        Some(p) => Some(crate::pose_spec::load(p, &model, &mut frame_rig)?),
        None => None,
    };
    let clip = match &a.clip {
        Some(c) => Some(model.find_clip(c).ok_or_else(|| {
            let names: Vec<String> = model
                .clips
                .iter()
                .enumerate()
                .map(|(i, c)| format!("[{i}] {}", c.name))
                .collect();
            anyhow!(
                "no clip '{c}' in {} (clips: {})",
                model_name(a.model.as_deref()),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            )
        })?),
        None if model.clips.is_empty() => None,
        None => Some(0),
    };
    let (w, h) = match &a.size {
        Some(s) => parse_size(s)?,
        None => match kind {
            Kind::Still => (800, 800),
            Kind::Sheet { .. } => (128, 128),
            _ => (400, 400),
        },
    };
    let (start, end) = clip.map_or((0.0, 0.0), |c| model.clips[c].time_range());
    // The frames to draw: (time, direction).
    let per_direction = match kind {
        Kind::Still => 1,
        Kind::Sheet { cols, rows } => {
            let cells = (cols * rows) as usize;
            if !cells.is_multiple_of(a.directions as usize) {
                bail!(
                    "--sheet {cols}x{rows}: {cells} cells do not split into {} directions",
                    a.directions
                );
            }
            let n = cells / a.directions as usize;
            if let Some(f) = a.frames
                && f != n
            {
                bail!(
                    "--frames {f}: a {cols}x{rows} sheet of {} directions holds {n} frames each",
                    a.directions
                );
            }
            n
        }
        _ => frame_count(a.frames, start, end, a.fps)?,
    };
    // Files written beside the output are refused where they exist (they were not named),
    // unless --force.
    let beside: Vec<std::path::PathBuf> = match kind {
        Kind::Sheet { .. } => vec![output::atlas_path(&out)],
        Kind::Sequence => (0..per_direction * a.directions as usize)
            .map(|k| output::sequence_path(&out, k))
            .collect(),
        _ => Vec::new(),
    };
    if !a.force
        && let Some(p) = beside.iter().find(|p| p.exists())
    {
        bail!(
            "{} exists and would be written beside --out {}: not replacing it (pass --force)",
            p.display(),
            out.display()
        );
    }
    let time_of = |i: usize| {
        if kind == Kind::Still {
            a.time.unwrap_or(start + (end - start) / 3.0)
        } else {
            (start as f64 + (end as f64 - start as f64) * i as f64 / per_direction as f64) as f32
        }
    };
    if let Some(t) = a.time
        && clip.is_some()
        && (t < start || t > end)
    {
        eprintln!(
            "note: --time {t} is outside the clip ({start} to {end} s): the pose is held at its {}",
            if t < start { "first key" } else { "last key" }
        );
    }
    let textures = load_textures(&model, a.model.as_deref(), a.textures.as_deref());
    let mut renderer = Renderer::headless()?;
    let mut gpu = renderer.upload(&model, &textures)?;
    let mut seen = std::collections::HashSet::new();
    for w in &gpu.warnings {
        if seen.insert(w.clone()) {
            eprintln!("warning: {w}");
        }
    }
    let mut frame = Character::new(&frame_rig);
    frame.skinning = a.skinning;
    // A still of a layer stack is framed on that pose; a clip on its whole motion.
    let clip_bounds = match &mut spec {
        Some(spec) => {
            spec.evaluate(&frame_rig, &mut frame)?;
            frame.skin(&frame_rig, false)?;
            bounds_of_frame(&model, &frame)
        }
        None => bounds_over_clip(&model, clip),
    };
    let crowd = a
        .crowd
        .map(|n| crowd_layout(n, clip_bounds.0, clip_bounds.1));
    let mut crowd_frames: Vec<Character> = crowd.as_ref().map_or_else(Vec::new, |c| {
        c.iter()
            .map(|_| {
                let mut f = Character::posing_only(&frame_rig);
                f.skinning = a.skinning;
                f
            })
            .collect()
    });
    let worlds: Vec<glam::Mat4> = crowd
        .as_ref()
        .map_or_else(Vec::new, |c| c.iter().map(|x| x.0).collect());
    let clip_bounds = match &crowd {
        Some(c) => {
            let (mut lo, mut hi) = clip_bounds;
            for (m, _) in c {
                let t = m.w_axis.truncate();
                lo = lo.min(clip_bounds.0 + t);
                hi = hi.max(clip_bounds.1 + t);
            }
            (lo, hi)
        }
        None => clip_bounds,
    };
    let aspect = w as f32 / h as f32;
    let front = sinew_render::facing(&model);
    let yaw_of = |d: u32| a.yaw + 360.0 * d as f32 / a.directions as f32;
    let camera_for = |bounds: (glam::Vec3, glam::Vec3), d: u32, distance: Option<f32>| {
        let pitch = if crowd.is_some() && a.pitch == DEFAULT_PITCH_DEGREES {
            // A crowd's box is wide and flat: seen from higher up.
            a.pitch + 11.5
        } else {
            a.pitch
        };
        let dir = sinew_render::view_direction(
            front,
            yaw_of(d).to_radians(),
            pitch.clamp(-89.0, 89.0).to_radians(),
        );
        Camera::fit(
            bounds.0,
            bounds.1,
            aspect,
            dir,
            a.fov.to_radians(),
            distance,
        )
    };
    // All directions of a sheet share one distance (the farthest fit), so that every cell
    // has the same scale.
    let distance = a.distance.or_else(|| {
        (a.directions > 1).then(|| {
            (0..a.directions)
                .map(|d| {
                    let c = camera_for(clip_bounds, d, None);
                    (c.eye - c.target).length()
                })
                .fold(0.0, f32::max)
        })
    });
    // A motion without a mesh (BVH) is drawn as its bones.
    let opts = RenderOptions {
        width: w,
        height: h,
        skeleton: a.skeleton || model.vertex_count() == 0,
        ground,
        background: a.background,
        ..Default::default()
    };
    let total = per_direction * a.directions as usize;
    let bar = indicatif::ProgressBar::new(total as u64)
        .with_message(format!("rendering {}", out.display()));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if !kind.animated() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut animation = match kind {
        Kind::Gif | Kind::Apng => Some(Animation::create(kind, &out, total, w, h, a.fps)?),
        _ => None,
    };
    let mut shots = Vec::new();
    let mut camera;
    for d in 0..a.directions {
        for i in 0..per_direction {
            let t = time_of(i);
            let img = if let Some(c) = &crowd {
                for (f, (_, k)) in crowd_frames.iter_mut().zip(c) {
                    let tk = if kind.animated() {
                        start + ((t - start) / (end - start).max(1e-6) + k).fract() * (end - start)
                    } else {
                        start + k * (end - start)
                    };
                    f.pose(&frame_rig, clip, tk)?;
                }
                renderer.update_instances(&mut gpu, &model, &crowd_frames, &worlds)?;
                camera = camera_for(clip_bounds, d, distance);
                renderer.render_instances(&gpu, &camera, clip_bounds, &opts)?
            } else {
                match &mut spec {
                    Some(spec) => spec.evaluate(&frame_rig, &mut frame)?,
                    None => frame.pose(&frame_rig, clip, t)?,
                }
                let fit = a.fit.unwrap_or(if kind.animated() {
                    Fit::Clip
                } else {
                    Fit::Frame
                });
                let bounds = match fit {
                    Fit::Frame => {
                        frame.skin(&frame_rig, false)?;
                        bounds_of_frame(&model, &frame)
                    }
                    Fit::Clip => clip_bounds,
                };
                camera = camera_for(bounds, d, distance);
                renderer.render(&gpu, &model, &frame, &camera, clip_bounds, &opts)?
            };
            match kind {
                Kind::Still => output::write_still(&out, &img)?,
                Kind::Gif | Kind::Apng => animation
                    .as_mut()
                    .expect("made above for animations")
                    .push(img)?,
                Kind::Sequence => {
                    output::write_still(&output::sequence_path(&out, shots.len()), &img)?;
                    shots.push(Shot {
                        image: image::RgbaImage::new(1, 1),
                        time: t,
                        direction: d,
                        yaw_degrees: yaw_of(d),
                        camera,
                    });
                }
                Kind::Sheet { .. } => shots.push(Shot {
                    image: img,
                    time: t,
                    direction: d,
                    yaw_degrees: yaw_of(d),
                    camera,
                }),
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if let Some(anim) = animation {
        anim.finish(&out)?;
    }
    let clip_name = clip.map(|c| model.clips[c].name.as_str());
    let adapter = renderer.gpu.describe();
    match kind {
        Kind::Still => {
            let what = match (&a.pose, a.crowd) {
                (Some(p), _) => format!("pose {}", p.display()),
                (None, Some(n)) => format!("{n} instances, each at its own time"),
                (None, None) => format!("t = {}", time_of(0)),
            };
            eprintln!("wrote {} ({what}, {w}x{h}, {adapter})", out.display());
        }
        Kind::Gif | Kind::Apng => eprintln!(
            "wrote {} ({total} frames, {w}x{h}, {adapter})",
            out.display()
        ),
        Kind::Sequence => eprintln!(
            "wrote {} to {} ({total} frames, {w}x{h}, {adapter})",
            output::sequence_path(&out, 0).display(),
            output::sequence_path(&out, total - 1).display()
        ),
        Kind::Sheet { cols, rows } => {
            output::write_sheet(&out, cols, rows, &shots, clip_name, a.fps)?;
            eprintln!(
                "wrote {} ({cols}x{rows} cells of {w}x{h}, {} directions × {per_direction} frames, {adapter}) and its atlas {}",
                out.display(),
                a.directions,
                output::atlas_path(&out).display()
            );
        }
    }
    Ok(())
}

/// The default `--pitch` in degrees.
pub const DEFAULT_PITCH_DEGREES: f32 = 12.0;
/// The default `--yaw` in degrees.
pub const DEFAULT_YAW_DEGREES: f32 = 20.0;
