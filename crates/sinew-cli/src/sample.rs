//! `sinew sample`: matrices and skinned vertices at given times, as stable JSON; or the
//! bones as CSV rows or (on a terminal, by default) a table.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;
use sinew::mixer::Mixer;
use sinew::root_motion::RootMotion;
use sinew::{Character, LoopMode, Transform};

use crate::load::model_name;

#[derive(Serialize)]
struct Output<'a> {
    model: String,
    clip: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pose: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    graph: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    root_bone: Option<&'a str>,
    frames: Vec<FrameOut<'a>>,
}

#[derive(Serialize)]
struct MotionOut {
    translation: [f32; 3],
    rotation: [f32; 4],
}

#[derive(Serialize)]
struct LocalOut {
    translation: [f32; 3],
    rotation: [f32; 4],
    scale: [f32; 3],
}

impl From<&Transform> for LocalOut {
    fn from(t: &Transform) -> Self {
        Self {
            translation: t.translation.to_array(),
            rotation: t.rotation.to_array(),
            scale: t.scale.to_array(),
        }
    }
}

#[derive(Serialize)]
struct FrameOut<'a> {
    time: f32,
    /// With --root-motion: the clip time the pose was sampled at (time played, looped).
    #[serde(skip_serializing_if = "Option::is_none")]
    clip_time: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    root_motion: Option<MotionOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ik_reached: Option<Vec<bool>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    graph: Option<crate::graph::GraphFrame>,
    bones: Vec<BoneOut<'a>>,
    skins: Vec<SkinOut<'a>>,
    meshes: Vec<MeshOut<'a>>,
}

#[derive(Serialize)]
struct BoneOut<'a> {
    /// The bone's index (JSON keeps it implicit in order when every bone is listed).
    #[serde(skip)]
    index: usize,
    name: &'a str,
    parent: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    node: Option<usize>,
    local: LocalOut,
    model: [f32; 16],
}

#[derive(Serialize)]
struct SkinOut<'a> {
    name: &'a str,
    matrices: Vec<[f32; 16]>,
}

#[derive(Serialize)]
struct MeshOut<'a> {
    name: &'a str,
    skin: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    node: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mesh: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    primitive: Option<usize>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    morph_weights: Vec<f32>,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    tangents: Vec<[f32; 4]>,
}

/// How `sinew sample` prints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Everything (bones, skins' palettes, skinned meshes) as one JSON object.
    Json,
    /// One row per time and bone: local and model-space transforms.
    Csv,
    /// A table of the bones per time (the default on a terminal).
    Text,
}

/// What `sinew sample` was asked for.
pub struct Args<'a> {
    /// Output format (default: text on a terminal, JSON otherwise).
    pub format: Option<Format>,
    /// Only these bones (and, in JSON, no skins or meshes).
    pub bones: &'a [String],
    /// Model path (the demo when absent).
    pub model: Option<&'a Path>,
    /// Clip name or index.
    pub clip: Option<&'a str>,
    /// Times to sample.
    pub times: &'a [f32],
    /// Frames of the clip to sample (at `N / frame rate`), after the times.
    pub frames: &'a [u32],
    /// A layer-stack spec evaluated instead of one clip.
    pub pose: Option<&'a Path>,
    /// Play from 0 to each time with looping, extracting root motion.
    pub root_motion: bool,
    /// The bone carrying the root motion.
    pub root_bone: Option<&'a str>,
    /// Linear or dual-quaternion skinning.
    pub skinning: sinew::Skinning,
    /// An animation graph played from 0 to each time instead of a clip.
    pub graph: Option<&'a Path>,
    /// Its drive (parameter changes over time).
    pub drive: Option<&'a Path>,
    /// Graph updates per second.
    pub fps: f32,
}

/// `sinew sample [MODEL] [--clip C | --pose SPEC.json] [--root-motion] --time T...`.
pub fn run(a: &Args) -> Result<()> {
    let path = a.model;
    let (model, mut rig) = crate::load::load_rig(path)?;
    if let Some(g) = a.graph {
        return run_graph(a, g, model, rig);
    }
    let clip_index = find_clip(&model, a.clip, path)?;
    if a.pose.is_some() && (a.clip.is_some() || a.root_motion) {
        bail!("--pose evaluates its own layers: it takes neither --clip nor --root-motion");
    }
    let mut spec = match a.pose {
        Some(p) => Some(sinew_formats::pose_spec::load(p, &model, &mut rig)?),
        None => None,
    };
    let root = root_bone(a, &model, clip_index)?;
    let times = times_of(a, &model, clip_index)?;
    let format = a.format.unwrap_or_else(|| {
        use std::io::IsTerminal;
        if std::io::stdout().is_terminal() {
            Format::Text
        } else {
            Format::Json
        }
    });
    let picked = picked_bones(a, &model)?;
    let only = !picked.is_empty();
    let bones: Vec<usize> = if only {
        picked
    } else {
        (0..model.skeleton.len()).collect()
    };
    if let Some(c) = clip_index
        && !a.root_motion
    {
        note_times_outside(&model.clips[c], &times);
    }
    let mut frame = Character::new(&rig);
    frame.skinning = a.skinning;
    let mut frames = Vec::with_capacity(times.len());
    for &t in &times {
        let (clip_time, root_motion) = match (&mut spec, root, clip_index) {
            (Some(spec), _, _) => {
                spec.evaluate(&rig, &mut frame)?;
                frame.skin(&rig, true)?;
                (None, None)
            }
            (None, Some(bone), Some(c)) => play_with_root_motion(&rig, &mut frame, bone, c, t)?,
            _ => {
                (frame.evaluate(&rig, clip_index, t, true)).context("evaluating the pose")?;
                (None, None)
            }
        };
        let ik_reached = (spec.as_ref())
            .filter(|s| !s.ik_reached.is_empty())
            .map(|s| s.ik_reached.clone());
        frames.push(FrameOut {
            time: t,
            clip_time,
            root_motion,
            ik_reached,
            ..frame_out(&model, &frame, &bones, only)
        });
    }
    let out = Output {
        model: model_name(path),
        clip: clip_index.map(|c| model.clips[c].name.as_str()),
        pose: a.pose.map(|p| p.display().to_string()),
        graph: None,
        root_bone: root.map(|b| model.skeleton.names[b].as_str()),
        frames,
    };
    write_output(format, &out)
}

/// `sample --graph`: the graph (with its drive) played from 0 by `--fps` steps to each time
/// in increasing order; each frame also reports the graph's states, transition, events since
/// the frame before and, with `--root-motion`, the placement root motion reached.
fn run_graph(a: &Args, graph: &Path, model: sinew::Model, mut rig: sinew::Rig) -> Result<()> {
    if !a.frames.is_empty() {
        bail!("--frame counts frames of a clip: with --graph, use --time");
    }
    let g = crate::graph::load_graph(graph, &model, &mut rig)?;
    let drive = crate::graph::load_drive(a.drive, &g)?;
    let mut play = crate::graph::Playback::new(g, drive, &rig, a.fps);
    let root = if a.root_motion {
        let bone = match a.root_bone {
            Some(name) => model.skeleton.find(name).ok_or_else(|| {
                anyhow!(
                    "--root-bone: no bone named '{name}' in {}",
                    model_name(a.model)
                )
            })?,
            None => sinew::root_motion::default_bone(&model, 0),
        };
        play.instance.root_motion = Some(RootMotion::new(bone));
        Some(bone)
    } else {
        if a.root_bone.is_some() {
            bail!("--root-bone goes with --root-motion");
        }
        None
    };
    let mut times = a.times.to_vec();
    times.sort_by(f32::total_cmp);
    if let Some(t) = times.first().filter(|t| **t < 0.0) {
        bail!("--time {t}: a graph plays from 0, so times are >= 0");
    }
    let picked = picked_bones(a, &model)?;
    let only = !picked.is_empty();
    let bones: Vec<usize> = if only {
        picked
    } else {
        (0..model.skeleton.len()).collect()
    };
    let mut frame = Character::new(&rig);
    frame.skinning = a.skinning;
    let mut frames = Vec::with_capacity(times.len());
    for &t in &times {
        play.play_to(&rig, t as f64, &mut frame.locals)?;
        frame.pose_from_locals(&rig)?;
        frame.skin(&rig, true)?;
        let events = play.take_events();
        let root_motion = root.map(|_| MotionOut {
            translation: play.instance.world.translation.to_array(),
            rotation: play.instance.world.rotation.to_array(),
        });
        frames.push(FrameOut {
            time: t,
            root_motion,
            graph: Some(crate::graph::frame(&play, &model, &rig, &events)),
            ..frame_out(&model, &frame, &bones, only)
        });
    }
    let out = Output {
        model: model_name(a.model),
        clip: None,
        pose: None,
        graph: Some(graph.display().to_string()),
        root_bone: root.map(|b| model.skeleton.names[b].as_str()),
        frames,
    };
    let format = a.format.unwrap_or_else(|| {
        use std::io::IsTerminal;
        if std::io::stdout().is_terminal() {
            Format::Text
        } else {
            Format::Json
        }
    });
    write_output(format, &out)
}

/// The `--time` values, then each `--frame` N at `N / frame rate` of the clip.
fn times_of(a: &Args, model: &sinew::Model, clip: Option<usize>) -> Result<Vec<f32>> {
    let mut times = a.times.to_vec();
    if a.frames.is_empty() {
        return Ok(times);
    }
    let Some(c) = clip else {
        bail!("--frame counts frames of a clip: it needs --clip");
    };
    let clip = &model.clips[c];
    let Some(rate) = clip.frame_rate.filter(|r| r.is_finite() && *r > 0.0) else {
        bail!(
            "--frame: clip '{}' has no frame rate (its file keeps key times only): use --time",
            clip.name
        );
    };
    times.extend(a.frames.iter().map(|&n| (n as f64 / rate as f64) as f32));
    Ok(times)
}

/// `--clip` by name or index.
fn find_clip(
    model: &sinew::Model,
    clip: Option<&str>,
    path: Option<&Path>,
) -> Result<Option<usize>> {
    let Some(c) = clip else { return Ok(None) };
    let found = model.find_clip(c).ok_or_else(|| {
        let names: Vec<_> = model.clips.iter().map(|c| c.name.as_str()).collect();
        anyhow!(
            "no clip '{c}' in {} (clips: {})",
            model_name(path),
            names.join(", ")
        )
    })?;
    Ok(Some(found))
}

/// The bone that carries root motion with `--root-motion` (`--root-bone`, or the clip's
/// default); none without it.
fn root_bone(a: &Args, model: &sinew::Model, clip: Option<usize>) -> Result<Option<usize>> {
    if !a.root_motion {
        if a.root_bone.is_some() {
            bail!("--root-bone goes with --root-motion");
        }
        return Ok(None);
    }
    let Some(c) = clip else {
        bail!("--root-motion needs --clip");
    };
    Ok(Some(match a.root_bone {
        Some(name) => model.skeleton.find(name).ok_or_else(|| {
            anyhow!(
                "--root-bone: no bone named '{name}' in {}",
                model_name(a.model)
            )
        })?,
        None => sinew::root_motion::default_bone(model, c),
    }))
}

/// The `--bone` names as indices (empty: every bone).
fn picked_bones(a: &Args, model: &sinew::Model) -> Result<Vec<usize>> {
    let skeleton = &model.skeleton;
    (a.bones.iter())
        .map(|name| {
            skeleton.find(name).ok_or_else(|| {
                let some: Vec<&str> = skeleton.names.iter().take(12).map(String::as_str).collect();
                anyhow!(
                    "--bone: no bone named '{name}' in {} (bones: {}{})",
                    model_name(a.model),
                    some.join(", "),
                    if skeleton.len() > 12 { ", ..." } else { "" }
                )
            })
        })
        .collect()
}

/// A note for each time outside the clip (the pose is held at its end).
fn note_times_outside(clip: &sinew::Clip, times: &[f32]) {
    let (t0, t1) = clip.time_range();
    for &t in times {
        if t < t0 || t > t1 {
            eprintln!(
                "note: --time {t} is outside clip '{}' ({t0} to {t1} s): clamped, the pose is held at its {}",
                clip.name,
                if t < t0 { "first key" } else { "last key" }
            );
        }
    }
}

/// Plays clip `clip` from its start for `t` seconds, looping, in one step, with root
/// motion on `bone`; returns the clip time reached and the motion.
fn play_with_root_motion(
    rig: &sinew::Rig,
    frame: &mut Character,
    bone: usize,
    clip: usize,
    t: f32,
) -> Result<(Option<f32>, Option<MotionOut>)> {
    let mut mixer = Mixer::new(rig);
    mixer.root_motion = Some(RootMotion::new(bone));
    mixer.play(rig, clip, LoopMode::Loop)?;
    mixer.update(rig, t, &mut frame.locals)?;
    frame.pose_from_locals(rig)?;
    let clip_time = mixer.layers().first().map(|l| l.player.time());
    frame.sample_morph_weights(rig, rig.morph_channels(clip), clip_time.unwrap_or(t))?;
    frame.skin(rig, true)?;
    let motion = MotionOut {
        translation: mixer.world.translation.to_array(),
        rotation: mixer.world.rotation.to_array(),
    };
    Ok((clip_time, Some(motion)))
}

/// The bones (those in `bones`), skins and meshes of a posed and skinned `frame` (no skins
/// or meshes when `only` some bones were asked for).
fn frame_out<'a>(
    model: &'a sinew::Model,
    frame: &Character,
    bones: &[usize],
    only: bool,
) -> FrameOut<'a> {
    let s = &model.skeleton;
    let bones = (bones.iter())
        .map(|&b| BoneOut {
            index: b,
            name: &s.names[b],
            parent: s.parents[b],
            node: model.bone_nodes.get(b).copied(),
            local: LocalOut::from(&frame.locals[b]),
            model: frame.to_root[b].to_cols_array(),
        })
        .collect();
    let skins = (model.skins.iter().filter(|_| !only))
        .zip(&frame.palettes)
        .map(|(sk, p)| SkinOut {
            name: &sk.name,
            matrices: p.iter().map(|m| m.to_cols_array()).collect(),
        })
        .collect();
    let meshes = (model.meshes.iter().filter(|_| !only))
        .zip(&frame.skinned)
        .zip(&frame.morph_weights)
        .map(|((m, v), w)| MeshOut {
            morph_weights: w.clone(),
            name: &m.name,
            skin: m.skin,
            node: m.source.map(|s| s[0]),
            mesh: m.source.map(|s| s[1]),
            primitive: m.source.map(|s| s[2]),
            positions: v.positions.iter().map(|p| p.to_array()).collect(),
            normals: v.normals.iter().map(|p| p.to_array()).collect(),
            tangents: v.tangents.iter().map(|p| p.to_array()).collect(),
        })
        .collect();
    FrameOut {
        time: 0.0,
        clip_time: None,
        root_motion: None,
        ik_reached: None,
        graph: None,
        bones,
        skins,
        meshes,
    }
}

/// Prints `out` to stdout in `format`.
fn write_output(format: Format, out: &Output) -> Result<()> {
    let stdout = std::io::stdout();
    let mut lock = std::io::BufWriter::new(stdout.lock());
    match format {
        Format::Json => {
            serde_json::to_writer(&mut lock, out)?;
            writeln!(lock)?;
        }
        Format::Csv => write_csv(&mut lock, out)?,
        Format::Text => write_text(&mut lock, out)?,
    }
    lock.flush()?;
    Ok(())
}

/// The graph lines of a text frame: each layer's state, blend and transition, the events.
fn write_graph_text(w: &mut impl Write, g: &crate::graph::GraphFrame) -> Result<()> {
    for l in &g.layers {
        let active: Vec<String> = (l.active.iter())
            .map(|s| {
                let blend: Vec<String> =
                    s.blend.iter().map(|(c, w)| format!("{c} {w:.2}")).collect();
                let blend = if blend.is_empty() {
                    String::new()
                } else {
                    format!(" [{}]", blend.join(", "))
                };
                format!(
                    "{} (weight {:.2}, phase {:.2}){blend}",
                    s.state, s.weight, s.phase
                )
            })
            .collect();
        writeln!(w, "  layer '{}': {}", l.name, active.join(" + "))?;
        if let Some(t) = &l.transition {
            writeln!(
                w,
                "    transition {} -> {}: {:.0} %",
                t.from,
                t.to,
                100.0 * t.progress
            )?;
        }
    }
    for e in &g.events {
        writeln!(w, "  event: {} {} (layer {})", e.event, e.name, e.layer)?;
    }
    Ok(())
}

/// A bone's model-space (to-root) position and rotation, from its column-major matrix.
fn model_parts(m: &[f32; 16]) -> (glam::Vec3, glam::Quat) {
    let (_, r, t) = glam::Mat4::from_cols_array(m).to_scale_rotation_translation();
    (t, r)
}

/// One row per time and bone: the local transform and the model-space position and
/// rotation (column vectors; quaternions x y z w).
fn write_csv(w: &mut impl Write, out: &Output) -> Result<()> {
    writeln!(
        w,
        "time,bone,name,parent,tx,ty,tz,rx,ry,rz,rw,sx,sy,sz,model_x,model_y,model_z,model_rx,model_ry,model_rz,model_rw"
    )?;
    for f in &out.frames {
        for b in &f.bones {
            let (p, r) = model_parts(&b.model);
            let l = &b.local;
            // Names are quoted (CSV's rule: a quote doubled), as glTF names may hold commas.
            let name = format!("\"{}\"", b.name.replace('"', "\"\""));
            let parent = b.parent.map_or(String::new(), |p| p.to_string());
            let index = b.index;
            writeln!(
                w,
                "{},{index},{name},{parent},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                f.time,
                l.translation[0],
                l.translation[1],
                l.translation[2],
                l.rotation[0],
                l.rotation[1],
                l.rotation[2],
                l.rotation[3],
                l.scale[0],
                l.scale[1],
                l.scale[2],
                p.x,
                p.y,
                p.z,
                r.x,
                r.y,
                r.z,
                r.w
            )?;
        }
    }
    Ok(())
}

/// Per time, a table of the bones: index, name, parent, model-space position and rotation.
fn write_text(w: &mut impl Write, out: &Output) -> Result<()> {
    let name_width = out
        .frames
        .iter()
        .flat_map(|f| f.bones.iter().map(|b| b.name.chars().count()))
        .max()
        .unwrap_or(4)
        .clamp(4, 40);
    for f in &out.frames {
        let what = match (out.clip, &out.pose, &out.graph) {
            (Some(c), _, _) => format!("clip '{c}'"),
            (None, Some(p), _) => format!("pose {p}"),
            (None, None, Some(g)) => format!("graph {g}"),
            (None, None, None) => "rest pose".into(),
        };
        writeln!(w, "{} at t = {} s ({what})", out.model, f.time)?;
        if let Some(g) = &f.graph {
            write_graph_text(w, g)?;
        }
        if let Some(m) = &f.root_motion {
            writeln!(
                w,
                "  root motion: moved {:?}, turned {:?}",
                m.translation, m.rotation
            )?;
        }
        writeln!(
            w,
            "  {:>4}  {:<name_width$}  {:>6}  {:>32}  {:>40}",
            "#", "bone", "parent", "position (model space)", "rotation (model space, x y z w)"
        )?;
        for b in &f.bones {
            let (p, r) = model_parts(&b.model);
            let name: String = b.name.chars().take(name_width).collect();
            writeln!(
                w,
                "  {:>4}  {:<name_width$}  {:>6}  {:>10.4} {:>10.4} {:>10.4}  {:>9.5} {:>9.5} {:>9.5} {:>9.5}",
                b.index,
                name,
                b.parent.map_or("-".to_string(), |p| p.to_string()),
                p.x,
                p.y,
                p.z,
                r.x,
                r.y,
                r.z,
                r.w
            )?;
        }
    }
    Ok(())
}
