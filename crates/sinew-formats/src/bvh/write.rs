//! Writing BVH files (see the module note of [`super`]).

use std::fmt::Write as _;
use std::path::Path;

use glam::{EulerRot, Quat, Vec3};
use sinew::Model;
use sinew::interpolate::sample_track;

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
    notes: &mut Vec<String>,
) -> Result<String, BvhError> {
    let sk = &model.skeleton;
    let c = model
        .clips
        .get(clip)
        .ok_or_else(|| unsupported(format!("no clip {clip} to write")))?;
    if sk.is_empty() {
        return Err(unsupported("a skeleton without bones".into()));
    }
    let dt = dt.unwrap_or_else(|| frame_time(model, clip));
    if !(dt.is_finite() && dt > 0.0) {
        return Err(unsupported(format!(
            "frame time {dt}: expected a positive number"
        )));
    }
    let (t0, t1) = c.time_range();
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
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); sk.len()];
    for (b, p) in sk.parents.iter().enumerate() {
        if let Some(p) = p {
            children[*p].push(b);
        }
    }
    let end_site = |b: usize| {
        children[b].is_empty()
            && sk.names[b].ends_with(" End")
            && c.tracks[b].is_empty()
            && sk.parents[b].is_some()
    };
    let with_pos: Vec<bool> = (0..sk.len())
        .map(|b| sk.parents[b].is_none() || !c.tracks[b].translation.is_empty())
        .collect();
    let unit = |s: &Vec3| (*s - Vec3::ONE).abs().max_element() <= 1e-5;
    if c.tracks.iter().any(|t| !t.scale.values.iter().all(unit)) {
        notes.push("scale keys other than 1 not written (BVH has no scale channels)".into());
    }
    if !sk.rest.iter().all(|r| unit(&r.scale)) {
        notes.push("rest scales other than 1 not written (BVH has no scale)".into());
    }
    // The rest pose in model space: positions, and rotations composed without scale.
    let mut rest_m = vec![glam::Mat4::IDENTITY; sk.len()];
    let _ = sinew::pose::local_to_model(&sk.parents, &sk.rest, glam::Mat4::IDENTITY, &mut rest_m);
    let mut rest_w = vec![Quat::IDENTITY; sk.len()];
    for b in 0..sk.len() {
        let p = sk.parents[b].map_or(Quat::IDENTITY, |p| rest_w[p]);
        rest_w[b] = (p * sk.rest[b].rotation).normalize();
    }
    let pos = |m: &[glam::Mat4], b: usize| m[b].w_axis.truncate();
    let offset = |b: usize| match sk.parents[b] {
        Some(p) => pos(&rest_m, b) - pos(&rest_m, p),
        None => pos(&rest_m, b),
    };
    let mut out = String::from("HIERARCHY\n");
    // Depth-first, children in bone order: the file order the reader gives back.
    let mut order: Vec<usize> = Vec::with_capacity(sk.len());
    let mut stack: Vec<(usize, bool)> = sk
        .parents
        .iter()
        .enumerate()
        .filter(|(_, p)| p.is_none())
        .map(|(b, _)| (b, false))
        .rev()
        .collect();
    while let Some((b, closing)) = stack.pop() {
        let depth = {
            let mut d = 0;
            let mut p = sk.parents[b];
            while let Some(q) = p {
                d += 1;
                p = sk.parents[q];
            }
            d
        };
        let pad = "  ".repeat(depth);
        if closing {
            let _ = writeln!(out, "{pad}}}");
            continue;
        }
        let o = offset(b);
        if end_site(b) {
            let _ = writeln!(
                out,
                "{pad}End Site\n{pad}{{\n{pad}  OFFSET {} {} {}\n{pad}}}",
                o.x, o.y, o.z
            );
            continue;
        }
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
        if with_pos[b] {
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
        } else {
            let _ = writeln!(out, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
        }
        order.push(b);
        stack.push((b, true));
        for ch in children[b].iter().rev() {
            stack.push((*ch, false));
        }
    }
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: {dt}");
    let mut locals = sk.rest.clone();
    let mut mats = vec![glam::Mat4::IDENTITY; sk.len()];
    let mut turn = vec![Quat::IDENTITY; sk.len()];
    let mut model_rot = vec![Quat::IDENTITY; sk.len()];
    for i in 0..frames {
        let t = (t0 as f64 + i as f64 * dt as f64).min(t1 as f64) as f32;
        for (b, l) in locals.iter_mut().enumerate() {
            *l = sample_track(&c.tracks[b], t, &sk.rest[b]);
        }
        let _ = sinew::pose::local_to_model(&sk.parents, &locals, glam::Mat4::IDENTITY, &mut mats);
        // Q: each bone's model-space turn from its rest (parents first).
        for b in 0..sk.len() {
            let p = sk.parents[b].map_or(Quat::IDENTITY, |p| model_rot[p]);
            model_rot[b] = (p * locals[b].rotation).normalize();
            turn[b] = (model_rot[b] * rest_w[b].inverse()).normalize();
        }
        let mut line = String::new();
        for &b in &order {
            let parent_turn = sk.parents[b].map_or(Quat::IDENTITY, |p| turn[p]);
            if with_pos[b] {
                let from = sk.parents[b].map_or(Vec3::ZERO, |p| pos(&mats, p));
                let d = parent_turn.inverse() * (pos(&mats, b) - from) - offset(b);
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
        out.push_str(line.trim_end());
        out.push('\n');
    }
    Ok(out)
}

/// Writes clip `clip` of `model` as a BVH file (atomically); returns the notes.
pub fn write_bvh_file(
    model: &Model,
    clip: usize,
    dt: Option<f32>,
    path: &Path,
) -> Result<Vec<String>, BvhError> {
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
