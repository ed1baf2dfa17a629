//! Writing BVH files (see the module note of [`super`]).

use std::fmt::Write as _;
use std::path::Path;

use glam::{EulerRot, Mat4, Quat, Vec3};
use sinew::interpolate::sample_track;
use sinew::{Clip, Model, Skeleton};

use super::{BvhError, BvhErrorKind};

fn unsupported(m: String) -> BvhError {
    BvhError {
        file: "<bvh writer>".into(),
        line: 0,
        column: 0,
        kind: BvhErrorKind::Unsupported(m),
    }
}

/// Most frames written.
pub const MAX_FRAMES: usize = 1_000_000;

/// Most channel values written (frames x channels): about 1.5 GB of text at most.
pub const MAX_VALUES: usize = 100_000_000;

/// Deepest indentation written, in levels: deeper joints are written at this level (readers
/// go by the braces), so the text stays linear in the skeleton's size.
const MAX_INDENT: usize = 32;

/// The frame time to write `clip` at: the shortest key interval of its channels (at most
/// 1/1000 s apart), else 1/30 s.
fn frame_time(model: &Model, clip: usize) -> f32 {
    let mut best = f32::MAX;
    for t in &model.clips[clip].tracks {
        for times in [&t.translation.times, &t.rotation.times, &t.scale.times] {
            for w in times.windows(2) {
                best = best.min(w[1] - w[0]);
            }
        }
    }
    if (1e-3..f32::MAX).contains(&best) {
        best.min(1.0)
    } else {
        1.0 / 30.0
    }
}

/// `model`'s skeleton and clip `clip` as BVH text, sampled about every `dt` seconds
/// (default: the clip's shortest key interval, at most 1 s; shortened where it does not tile
/// the clip, so that frames fall on its first and last key) over the clip's span (at most [`super::MAX_FRAMES`]
/// frames); what BVH cannot hold (scale) is said in `notes`.
///
/// As motion-capture tools write it, the file's rest pose (every channel 0) is the model's
/// rest pose: each OFFSET is the joint's rest position from its parent's in model axes, and
/// a joint's rotation channels turn it from that rest, `Lᵦ = Qₚ⁻¹·Qᵦ` with
/// `Qᵦ = Wᵦ(t)·Wᵦ(rest)⁻¹` (W: model-space rotations). So joint positions are the model's at
/// every frame, and a reader's rest pose matches the model's (retargeting the file back onto
/// the model is the identity). Each root and each bone whose translation is animated gets
/// `Xposition Yposition Zposition` (its position from the parent's, in the parent's turned
/// axes, minus its OFFSET); every joint gets `Zrotation Xrotation Yrotation` (`Rz · Rx · Ry`).
/// Leaves named `… End` with no keys become End Sites. Numbers are written in full f32
/// precision.
pub fn write_bvh(
    model: &Model,
    clip: usize,
    dt: Option<f32>,
    notes: &mut crate::Notes,
) -> Result<String, BvhError> {
    let sk = &model.skeleton;
    let c = model
        .clips
        .get(clip)
        .ok_or_else(|| unsupported(format!("no clip {clip} to write")))?;
    if sk.is_empty() {
        return Err(unsupported("a skeleton without bones".into()));
    }
    let (frames, dt) = frames(model, clip, dt)?;
    let w = Writer::new(sk, c);
    let channels = 3 * sk.len() + 3 * w.with_pos.iter().filter(|p| **p).count();
    if frames.saturating_mul(channels) > MAX_VALUES {
        return Err(unsupported(format!(
            "{frames} frames of {channels} channels: more than the {MAX_VALUES} values a BVH file is written with"
        )));
    }

    let unit = |s: &Vec3| (*s - Vec3::ONE).abs().max_element() <= 1e-5;
    if c.tracks.iter().any(|t| !t.scale.values.iter().all(unit)) {
        notes.push("scale keys other than 1 not written (BVH has no scale channels)".into());
    }
    if !sk.rest.iter().all(|r| unit(&r.scale)) {
        notes.push("rest scales other than 1 not written (BVH has no scale)".into());
    }
    let mut out = String::from("HIERARCHY\n");
    let order = w.hierarchy(&mut out);
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: {dt}");
    w.motion(&mut out, &order, frames, dt);
    Ok(out)
}

/// How many frames to write `model`'s clip `clip` with and how far apart (`dt`, or the
/// clip's shortest key interval), shortened so that frames fall on its first and last key.
fn frames(model: &Model, clip: usize, dt: Option<f32>) -> Result<(usize, f32), BvhError> {
    let dt = dt.unwrap_or_else(|| frame_time(model, clip));
    if !(dt.is_finite() && dt > 0.0) {
        return Err(unsupported(format!(
            "frame time {dt}: expected a positive number"
        )));
    }
    let (t0, t1) = model.clips[clip].time_range();
    // Frames land on the clip's first and last key: where the interval does not tile the
    // clip, it is shortened so that a whole number of frames does.
    let ratio = (t1 - t0) as f64 / dt as f64;
    let span = if (ratio - ratio.round()).abs() <= 1e-3 {
        ratio.round()
    } else {
        ratio.ceil()
    }
    .max(0.0);
    if span >= MAX_FRAMES as f64 {
        return Err(unsupported(format!(
            "{span} frames of {dt} s: more than the {MAX_FRAMES} a BVH file is written with"
        )));
    }
    let frames = span as usize + 1;
    let dt = if span >= 1.0 {
        ((t1 - t0) as f64 / span) as f32
    } else {
        dt
    };
    Ok((frames, dt))
}

/// What the hierarchy and the frames are written from: the skeleton, the clip and the rest
/// pose in model space.
struct Writer<'a> {
    sk: &'a Skeleton,
    clip: &'a Clip,
    /// Each bone's children, in bone order.
    children: Vec<Vec<usize>>,
    /// Whether a bone gets position channels: roots and bones with translation keys.
    with_pos: Vec<bool>,
    /// The rest pose in model space (its positions are used).
    rest_m: Vec<Mat4>,
    /// The rest pose's model-space rotations, composed without scale.
    rest_w: Vec<Quat>,
}

impl<'a> Writer<'a> {
    fn new(sk: &'a Skeleton, clip: &'a Clip) -> Self {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); sk.len()];
        for (b, p) in sk.parents.iter().enumerate() {
            if let Some(p) = p {
                children[*p].push(b);
            }
        }
        let with_pos: Vec<bool> = (0..sk.len())
            .map(|b| sk.parents[b].is_none() || !clip.tracks[b].translation.is_empty())
            .collect();
        let mut rest_m = vec![Mat4::IDENTITY; sk.len()];
        let _ = sinew::pose::local_to_model(&sk.parents, &sk.rest, Mat4::IDENTITY, &mut rest_m);
        let mut rest_w = vec![Quat::IDENTITY; sk.len()];
        for b in 0..sk.len() {
            let p = sk.parents[b].map_or(Quat::IDENTITY, |p| rest_w[p]);
            rest_w[b] = (p * sk.rest[b].rotation).normalize();
        }
        Self {
            sk,
            clip,
            children,
            with_pos,
            rest_m,
            rest_w,
        }
    }

    /// Whether bone `b` is written as an End Site: a leaf named `… End` with no keys.
    fn end_site(&self, b: usize) -> bool {
        let sk = self.sk;
        self.children[b].is_empty()
            && sk.names[b].ends_with(" End")
            && self.clip.tracks[b].is_empty()
            && sk.parents[b].is_some()
    }

    /// Bone `b`'s OFFSET: its rest position from its parent's, in model axes.
    fn offset(&self, b: usize) -> Vec3 {
        match self.sk.parents[b] {
            Some(p) => position(&self.rest_m, b) - position(&self.rest_m, p),
            None => position(&self.rest_m, b),
        }
    }

    /// The joints after `HIERARCHY`; returns the joints with channels in file order.
    fn hierarchy(&self, out: &mut String) -> Vec<usize> {
        let sk = self.sk;
        // Depth-first, children in bone order: the file order the reader gives back.
        let mut order: Vec<usize> = Vec::with_capacity(sk.len());
        // (bone, its depth, closing brace) to visit.
        let mut stack: Vec<(usize, usize, bool)> = sk
            .parents
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_none())
            .map(|(b, _)| (b, 0, false))
            .rev()
            .collect();
        while let Some((b, d, closing)) = stack.pop() {
            let pad = "  ".repeat(d.min(MAX_INDENT));
            if closing {
                let _ = writeln!(out, "{pad}}}");
                continue;
            }
            let o = self.offset(b);
            if self.end_site(b) {
                let _ = writeln!(
                    out,
                    "{pad}End Site\n{pad}{{\n{pad}  OFFSET {} {} {}\n{pad}}}",
                    o.x, o.y, o.z
                );
                continue;
            }
            self.joint(out, b, &pad, o);
            order.push(b);
            stack.push((b, d, true));
            for ch in self.children[b].iter().rev() {
                stack.push((*ch, d + 1, false));
            }
        }
        order
    }

    /// A `ROOT` or `JOINT` line with its `{`, OFFSET `o` and CHANNELS, indented by `pad`.
    fn joint(&self, out: &mut String, b: usize, pad: &str, o: Vec3) {
        let sk = self.sk;
        let kw = if sk.parents[b].is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        let name = if sk.names[b].trim().is_empty() {
            format!("bone{b}")
        } else {
            sk.names[b].split_whitespace().collect::<Vec<_>>().join("_")
        };
        let _ = writeln!(
            out,
            "{pad}{kw} {name}\n{pad}{{\n{pad}  OFFSET {} {} {}",
            o.x, o.y, o.z
        );
        if self.with_pos[b] {
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
        } else {
            let _ = writeln!(out, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
        }
    }

    /// The `frames` lines of channel values, `dt` apart from the clip's start, each of the
    /// joints in `order`.
    fn motion(&self, out: &mut String, order: &[usize], frames: usize, dt: f32) {
        let (sk, c) = (self.sk, self.clip);
        let (t0, t1) = c.time_range();
        let mut locals = sk.rest.clone();
        let mut mats = vec![Mat4::IDENTITY; sk.len()];
        let mut turn = vec![Quat::IDENTITY; sk.len()];
        let mut model_rot = vec![Quat::IDENTITY; sk.len()];
        for i in 0..frames {
            let t = (t0 as f64 + i as f64 * dt as f64).min(t1 as f64) as f32;
            for (b, l) in locals.iter_mut().enumerate() {
                *l = sample_track(&c.tracks[b], t, &sk.rest[b]);
            }
            let _ = sinew::pose::local_to_model(&sk.parents, &locals, Mat4::IDENTITY, &mut mats);
            // Q: each bone's model-space turn from its rest (parents first).
            for b in 0..sk.len() {
                let p = sk.parents[b].map_or(Quat::IDENTITY, |p| model_rot[p]);
                model_rot[b] = (p * locals[b].rotation).normalize();
                turn[b] = (model_rot[b] * self.rest_w[b].inverse()).normalize();
            }
            let mut line = String::new();
            for &b in order {
                self.joint_values(&mut line, b, &mats, &turn);
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }

    /// Bone `b`'s channel values of a frame (model-space matrices `mats`, turns from the
    /// rest `turn`): its position from its parent's, less its OFFSET, where it has position
    /// channels, then its rotation as Z X Y degrees.
    fn joint_values(&self, line: &mut String, b: usize, mats: &[Mat4], turn: &[Quat]) {
        let sk = self.sk;
        let parent_turn = sk.parents[b].map_or(Quat::IDENTITY, |p| turn[p]);
        if self.with_pos[b] {
            let from = sk.parents[b].map_or(Vec3::ZERO, |p| position(mats, p));
            let d = parent_turn.inverse() * (position(mats, b) - from) - self.offset(b);
            let _ = write!(line, "{} {} {} ", d.x, d.y, d.z);
        }
        let q: Quat = (parent_turn.inverse() * turn[b]).normalize();
        let (z, x, y) = q.to_euler(EulerRot::ZXY);
        let _ = write!(
            line,
            "{} {} {} ",
            z.to_degrees(),
            x.to_degrees(),
            y.to_degrees()
        );
    }
}

/// The translation of matrix `b` of `m`.
fn position(m: &[Mat4], b: usize) -> Vec3 {
    m[b].w_axis.truncate()
}

/// Writes clip `clip` of `model` as a BVH file (atomically); returns the notes.
pub fn write_bvh_file(
    model: &Model,
    clip: usize,
    dt: Option<f32>,
    path: &Path,
) -> Result<crate::Notes, BvhError> {
    let mut notes = Vec::new();
    let text = write_bvh(model, clip, dt, &mut notes)?;
    crate::file::write_atomic(path, text.as_bytes()).map_err(|e| BvhError {
        file: path.display().to_string(),
        line: 0,
        column: 0,
        kind: BvhErrorKind::Io(e.into()),
    })?;
    Ok(notes)
}
