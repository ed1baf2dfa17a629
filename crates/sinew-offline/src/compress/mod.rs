//! Offline builder: an editable [`Clip`] to a [`CompressedClip`] within a measured error.
//!
//! The error of a bone is the distance its virtual vertices (points at the shell distance
//! along its ± axes, in model space) move when the compressed clip replaces the raw one,
//! through the whole chain above it: a change at the hip moves the foot (ACL's and ozz's
//! measure). It is checked at every original key time and at the midpoint between keys.
//!
//! 1. Every channel's reference values are sampled at those times.
//! 2. A channel whose values all stay within budget of the rest pose is dropped; within
//!    budget of one value, it becomes that constant.
//! 3. Otherwise, per segment of up to 32 frames, the channel's range is narrowed to 8 bits
//!    of its clip range, and for every bit count the keys that linear interpolation can
//!    replace are removed (greedily, farthest reach first); the cheapest result wins (ACL's
//!    variable bit rates, with ozz's key removal inside each segment).
//! 4. The budget of a channel starts at the tolerance measured at its own lever (the
//!    farthest descendant plus the shell). The whole clip is then sampled from the block,
//!    with the runtime sampler, and every bone's error (and, with a mesh, every skinned
//!    vertex's) checked at every time: where one is over, the budgets of the channels of
//!    that bone and its ancestors in that segment are halved, and those re-encoded, until
//!    nothing is over.

mod block;
mod encode;
mod measure;
mod units;

use std::sync::Arc;

use glam::{Affine3A, Vec3, Vec3A};
use thiserror::Error;

use sinew::clip::{Clip, ClipError, Interpolation};
use sinew::compressed::{BlockError, CompressedClip};
use sinew::interpolate::sample_channel;
use sinew::model::Model;
use sinew::sample::Animation;
use sinew::transform::Transform;

use block::assemble;
use encode::{Chan, Enc, segment_count, segment_frames, segment_of};
pub use measure::ErrorStats;
pub use units::{height, in_metres};

/// Tolerance and shell distance, in the model's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Largest virtual-vertex (and skinned-vertex) error allowed, model units.
    pub tolerance: f32,
    /// Distance of the virtual vertices from each joint, model units.
    pub shell: f32,
    /// Largest error of the model's skinned vertices at every key time, model units (they
    /// are checked and tightened for too); `None`: not checked. Vertices farther from their
    /// joints than the shell distance move more than the virtual ones, so the default is
    /// twice the tolerance.
    pub mesh_tolerance: Option<f32>,
}

impl Default for Settings {
    /// 0.01 cm and 3 cm in metres (glTF's unit): ACL's defaults.
    fn default() -> Self {
        Self {
            tolerance: 1e-4,
            shell: 0.03,
            mesh_tolerance: Some(2e-4),
        }
    }
}

impl Settings {
    /// The defaults scaled to a character `height` units tall, as if it were 1.8 m (for
    /// formats without units, such as M3D).
    pub fn for_height(height: f32) -> Self {
        let k = height / 1.8;
        Self {
            tolerance: 1e-4 * k,
            shell: 0.03 * k,
            mesh_tolerance: Some(2e-4 * k),
        }
    }
}

/// Why a clip could not be compressed.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CompressError {
    /// The clip does not fit the model.
    #[error(transparent)]
    Clip(#[from] ClipError),
    /// No clip at that index.
    #[error("no clip {index} (the model has {count})")]
    NoClip {
        /// The index asked for.
        index: usize,
        /// Clips in the model.
        count: usize,
    },
    /// A setting is not a positive finite number.
    #[error("{what} must be a positive finite number, got {value}")]
    Setting {
        /// Which setting.
        what: &'static str,
        /// Its value.
        value: f32,
    },
    /// The clip is too large to measure in memory.
    #[error(
        "clip '{clip}': {frames} frames x {bones} bones is more than the {limit} samples the compressor measures"
    )]
    TooLarge {
        /// Clip name.
        clip: String,
        /// Frames.
        frames: usize,
        /// Bones.
        bones: usize,
        /// Samples allowed.
        limit: usize,
    },
    /// A chain of bones is deeper than the compressor measures: each bone's error is
    /// measured along its whole chain, so the work grows with bones x depth.
    #[error(
        "bone {bone} is {depth} bones deep: the compressor measures chains up to {limit} bones deep"
    )]
    TooDeep {
        /// The first bone past the limit.
        bone: usize,
        /// Its depth (ancestors).
        depth: usize,
        /// Deepest chain allowed.
        limit: usize,
    },
    /// The builder produced a block its own validation refused (a bug: please report it).
    #[error("internal: the compressed block is invalid (a bug: please report it)")]
    Block(#[from] BlockError),
}

/// Frames x bones the compressor measures at most (about 0.5 GB of working memory).
pub const MAX_SAMPLES: usize = 4_000_000;

/// Deepest bone chain compressed (ancestors of a bone): past any character's (a humanoid's
/// fingertips are about 10 deep, long tails and hair chains up to about 100). The work of
/// measuring errors grows with bones x depth x evaluation times.
pub const MAX_DEPTH: usize = 128;

/// The first bone deeper than [`MAX_DEPTH`] (parents come before their children).
fn check_depth(parents: &[Option<usize>]) -> Result<(), CompressError> {
    let mut depth = vec![0usize; parents.len()];
    for (bone, p) in parents.iter().enumerate() {
        if let Some(p) = *p {
            depth[bone] = depth.get(p).map_or(0, |d| d + 1);
            if depth[bone] > MAX_DEPTH {
                return Err(CompressError::TooDeep {
                    bone,
                    depth: depth[bone],
                    limit: MAX_DEPTH,
                });
            }
        }
    }
    Ok(())
}

/// What compression did to one clip, with sizes in bytes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// The clip's name.
    pub clip: String,
    /// Bones x key times x 40 bytes (f32 translation, rotation and scale at every key time).
    pub raw_bytes: usize,
    /// Size of the compressed block.
    pub compressed_bytes: usize,
    /// Bytes after removing rest and constant channels, every other key kept as f32.
    pub after_constants_bytes: usize,
    /// Bytes after key removal too, the kept keys as f32.
    pub after_removal_bytes: usize,
    /// Key times (frames) of the clip.
    pub frames: usize,
    /// Channels (bone x T/R/S) that hold the rest pose, are constant, are animated.
    pub rest_channels: usize,
    /// Constant channels.
    pub constant_channels: usize,
    /// Animated channels.
    pub animated_channels: usize,
    /// Keys kept over all animated channels and segments, out of `keys_before`.
    pub keys_kept: usize,
    /// Keys of the animated channels before removal (per segment, boundaries counted twice).
    pub keys_before: usize,
    /// Virtual-vertex error at every key time and midpoint (model units).
    pub virtual_error: ErrorStats,
    /// Skinned-vertex error at every key time (model units); `None` without skinned meshes.
    pub mesh_error: Option<ErrorStats>,
    /// Measure-and-tighten rounds.
    pub rounds: usize,
    /// The largest `| |q| - 1 |` of the clip's rotation keys: rotations are stored unit
    /// length, so keys that are not (the raw sampler uses them as stored, scaling the bone by
    /// `|q|²`) differ by that much whatever the tolerance.
    pub unit_deviation: f32,
}

impl Report {
    /// `raw_bytes / compressed_bytes`.
    pub fn ratio(&self) -> f64 {
        self.raw_bytes as f64 / self.compressed_bytes.max(1) as f64
    }
}

/// The clip's frame times: every key time of every channel, and for cubic-spline channels
/// enough more between keys that the block's linear interpolation follows the spline (each
/// interval cut in `n` pieces, at most [`MAX_CUTS`], where the spline's distance from its
/// chord divided by `n²` is a sixteenth of the tolerance at the model's size). Also the
/// number of original key times.
fn frame_times(clip: &Clip, model: &Model, settings: &Settings) -> (Vec<f32>, usize) {
    // The model's size: the rest joints' bounding box diagonal, plus the shell.
    let mut to_root = vec![glam::Mat4::IDENTITY; model.skeleton.len()];
    let _ = sinew::pose::local_to_model(
        &model.skeleton.parents,
        &model.skeleton.rest,
        glam::Mat4::IDENTITY,
        &mut to_root,
    );
    let (lo, hi) = to_root
        .iter()
        .fold((Vec3A::MAX, Vec3A::MIN), |(lo, hi), m| {
            let p = Vec3A::from(m.w_axis.truncate());
            (lo.min(p), hi.max(p))
        });
    let size = if lo.x <= hi.x {
        (hi - lo).length()
    } else {
        0.0
    } + settings.shell;
    let share = settings.tolerance / 16.0;
    let mut keys: Vec<f32> = Vec::new();
    let mut extra: Vec<f32> = Vec::new();
    let mut cut = |times: &[f32], deviation: &dyn Fn(usize) -> f32, allowed: f32| {
        for (i, w) in times.windows(2).enumerate() {
            let d = deviation(i);
            let n = if d > 0.0 && allowed > 0.0 {
                ((d / allowed).sqrt().ceil() as usize).clamp(1, MAX_CUTS)
            } else {
                1
            };
            extra.extend((1..n).map(|k| w[0] + (w[1] - w[0]) * k as f32 / n as f32));
        }
    };
    for t in &clip.tracks {
        keys.extend_from_slice(&t.translation.times);
        keys.extend_from_slice(&t.rotation.times);
        keys.extend_from_slice(&t.scale.times);
        // The spline's largest distance from its chord, at a quarter, half and three quarters.
        const AT: [f32; 3] = [0.25, 0.5, 0.75];
        let when = |times: &[f32], i: usize, s: f32| times[i] + (times[i + 1] - times[i]) * s;
        for (c, lever) in [(&t.translation, 1.0f32), (&t.scale, size)] {
            if c.interpolation == Interpolation::CubicSpline {
                let dev = |i: usize| {
                    AT.iter()
                        .map(|&s| {
                            let v = sample_channel(c, when(&c.times, i, s), Vec3::ZERO);
                            (v - c.value(i).lerp(c.value(i + 1), s)).length()
                        })
                        .fold(0.0, f32::max)
                };
                cut(&c.times, &dev, share / lever);
            }
        }
        let r = &t.rotation;
        if r.interpolation == Interpolation::CubicSpline {
            let dev = |i: usize| {
                AT.iter()
                    .map(|&s| {
                        let q = sample_channel(r, when(&r.times, i, s), glam::Quat::IDENTITY);
                        let chord = sinew::interpolate::slerp(r.value(i), r.value(i + 1), s);
                        (q - chord * q.dot(chord).signum()).length()
                    })
                    .fold(0.0, f32::max)
            };
            cut(&r.times, &dev, share / (2.0 * size));
        }
    }
    let sort = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v.dedup();
    };
    sort(&mut keys);
    let original = keys.len().max(1);
    keys.extend(extra);
    sort(&mut keys);
    if keys.is_empty() {
        keys.push(0.0);
    }
    (keys, original)
}

/// Budget share a channel starts with (of the tolerance, at its own lever).
const FIRST_SHARE: f32 = 1.0;
/// The tolerance aimed at: a margin for times between the measured ones.
const AIM: f32 = 0.9;
/// Pieces a cubic-spline interval is cut into at most.
const MAX_CUTS: usize = 256;
/// Budget share below which a channel is not tightened further (it is then at full
/// precision: 2^-20 of the tolerance is below f32 resolution for any sane model).
const MIN_SHARE: f32 = 1e-6;
/// What a budget share is multiplied by when its channel is blamed.
const TIGHTEN: f32 = 0.7;
/// Rounds of measuring and tightening at most.
const MAX_ROUNDS: usize = 60;

/// Compresses clip `index` of `model` (see the module note).
pub fn compress(
    model: &Model,
    index: usize,
    settings: &Settings,
) -> Result<(CompressedClip, Report), CompressError> {
    check_settings(settings)?;
    let clip = model.clips.get(index).ok_or(CompressError::NoClip {
        index,
        count: model.clips.len(),
    })?;
    let skeleton = &model.skeleton;
    let bones = skeleton.len();
    clip.validate(bones)?;
    check_depth(&skeleton.parents)?;

    let (frames, original) = frame_times(clip, model, settings);
    let (frames, grid) = block::grid(frames, has_steps(clip));
    let f = frames.len();
    if f.saturating_mul(2).saturating_mul(bones.max(1)) > MAX_SAMPLES {
        return Err(CompressError::TooLarge {
            clip: clip.name.clone(),
            frames: f,
            bones,
            limit: MAX_SAMPLES,
        });
    }
    let times = eval_times(&frames);
    let rest = &skeleton.rest;
    let raw = sample_raw(clip, rest, &times, bones)?;
    let raw_model = measure::to_model(&skeleton.parents, &raw, bones);
    let chans = channels(model, clip, &raw, &raw_model, bones, settings.shell, f);
    let parents = &skeleton.parents;
    let mut fit = Fit::new(&chans, parents, &raw_model, &times, bones, f, settings);
    let mut checker = measure::Checker::new(model, &raw_model, &times, bones, settings);
    let mut rounds = 0;
    let clip_out = loop {
        rounds += 1;
        fit.encode_dirty();
        let block = assemble(&frames, &grid, &chans, &fit.encs, bones);
        let len = block.len();
        let out = CompressedClip::from_block(clip.name.clone(), Arc::new(block), 0, len)?;
        let mesh_target = settings.mesh_tolerance.map(|m| m * AIM);
        let over = checker.over(&out, rest, fit.target, mesh_target);
        if over.is_empty() || rounds >= MAX_ROUNDS {
            break out;
        }
        let hit = fit.blame(over, checker.locals());
        if !fit.tighten(hit) {
            break out;
        }
    };
    let (virtual_error, mesh_error) = checker.stats(&clip_out, rest);
    let mut report = Report {
        clip: clip.name.clone(),
        raw_bytes: bones * original * 40,
        compressed_bytes: clip_out.byte_len(),
        frames: f,
        virtual_error,
        mesh_error,
        rounds,
        unit_deviation: clip
            .tracks
            .iter()
            .flat_map(|t| t.rotation.values.iter())
            .map(|q| (q.length() - 1.0).abs())
            .fold(0.0, f32::max),
        ..Default::default()
    };
    count_channels(&mut report, &chans, &fit.encs, bones, f);
    // Morph weights are few a key: kept exactly, beside the block.
    let mut clip_out = clip_out;
    clip_out.morph = clip.morph.clone();
    clip_out.frame_rate = clip.frame_rate;
    Ok((clip_out, report))
}

/// Every setting a positive finite number.
fn check_settings(settings: &Settings) -> Result<(), CompressError> {
    for (what, value) in [
        ("tolerance", settings.tolerance),
        ("shell distance", settings.shell),
        ("mesh tolerance", settings.mesh_tolerance.unwrap_or(1.0)),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CompressError::Setting { what, value });
        }
    }
    Ok(())
}

/// Whether a channel of `clip` steps: a step changes value exactly at its key, so those
/// times are kept as they are.
fn has_steps(clip: &Clip) -> bool {
    clip.tracks.iter().any(|t| {
        [
            t.translation.interpolation,
            t.rotation.interpolation,
            t.scale.interpolation,
        ]
        .contains(&Interpolation::Step)
    })
}

/// Evaluation times: the frames (even indices) and the midpoints between them (odd).
fn eval_times(frames: &[f32]) -> Vec<f32> {
    (0..2 * frames.len() - 1)
        .map(|e| {
            if e % 2 == 0 {
                frames[e / 2]
            } else {
                0.5 * (frames[e / 2] + frames[e / 2 + 1])
            }
        })
        .collect()
}

/// The raw clip's local pose at every evaluation time, `bones` transforms a time.
fn sample_raw(
    clip: &Clip,
    rest: &[Transform],
    times: &[f32],
    bones: usize,
) -> Result<Vec<Transform>, CompressError> {
    let raw_anim = Animation::new(clip);
    let mut cursor = raw_anim.cursor();
    let mut raw = vec![Transform::IDENTITY; times.len() * bones];
    for (e, &t) in times.iter().enumerate() {
        raw_anim
            .sample(&mut cursor, rest, t, &mut raw[e * bones..(e + 1) * bones])
            .map_err(|_| {
                CompressError::Clip(ClipError::TrackCount {
                    clip: clip.name.clone(),
                    tracks: clip.tracks.len(),
                    bones,
                })
            })?;
    }
    Ok(raw)
}

/// The measure-and-tighten state: each channel's budget shares per segment, its current
/// encoding and whether a share changed since.
struct Fit<'a> {
    chans: &'a [Chan],
    parents: &'a [Option<usize>],
    /// The raw clip's model-space transforms, `bones` per evaluation time.
    raw_model: &'a [Affine3A],
    times: &'a [f32],
    bones: usize,
    frames: usize,
    shell: f32,
    /// The error aimed at (the tolerance with a margin).
    target: f32,
    shares: Vec<Vec<f32>>,
    encs: Vec<Enc>,
    dirty: Vec<bool>,
    /// The channels of each bone.
    by_bone: Vec<Vec<usize>>,
}

impl<'a> Fit<'a> {
    /// Every channel at its first share, to be encoded; `frames` frames, `times` their
    /// evaluation times.
    fn new(
        chans: &'a [Chan],
        parents: &'a [Option<usize>],
        raw_model: &'a [Affine3A],
        times: &'a [f32],
        bones: usize,
        frames: usize,
        settings: &Settings,
    ) -> Self {
        let mut by_bone: Vec<Vec<usize>> = vec![Vec::new(); bones];
        for (i, c) in chans.iter().enumerate() {
            by_bone[c.bone].push(i);
        }
        Self {
            chans,
            parents,
            raw_model,
            times,
            bones,
            frames,
            shell: settings.shell,
            target: settings.tolerance * AIM,
            shares: vec![vec![FIRST_SHARE; segment_count(frames).max(1)]; chans.len()],
            encs: vec![Enc::Rest; chans.len()],
            dirty: vec![true; chans.len()],
            by_bone,
        }
    }

    /// Re-encodes the channels whose budgets changed.
    fn encode_dirty(&mut self) {
        for (i, c) in self.chans.iter().enumerate() {
            if self.dirty[i] {
                let budgets: Vec<f32> = self.shares[i].iter().map(|s| s * self.target).collect();
                self.encs[i] = c.encode(self.times, self.frames, &budgets);
                self.dirty[i] = false;
            }
        }
    }

    /// The (channel, segment) pairs to tighten for the (bone, evaluation time) pairs `over`,
    /// given the `compressed` locals at every time.
    fn blame(&self, over: Vec<(usize, usize)>, compressed: &[Transform]) -> Vec<(usize, usize)> {
        let (bones, raw_model) = (self.bones, self.raw_model);
        // Blame: in the chain above each bone that is over, the channels whose own error,
        // at that bone's distance, is at least half the largest; their budgets halve.
        let segments = segment_count(self.frames).max(1);
        let mut seen = vec![false; self.chans.len() * segments];
        let mut hit = Vec::new();
        let mut blame: Vec<(usize, f32)> = Vec::new();
        for (bone, e) in over {
            let k = segment_of(e, self.frames);
            let at = raw_model[e * bones + bone].translation;
            blame.clear();

            let mut b = Some(bone);
            while let Some(a) = b {
                let lever = (at - raw_model[e * bones + a].translation).length() + self.shell;
                for &i in self.by_bone[a]
                    .iter()
                    .filter(|&&i| self.shares[i][k] > MIN_SHARE)
                {
                    let c = &self.chans[i];
                    let l = &compressed[e * bones + a];
                    let v = match c.kind {
                        0 => l.translation.extend(0.0).to_array(),
                        1 => l.rotation.to_array(),
                        _ => l.scale.extend(0.0).to_array(),
                    };
                    let unit = c.error(v, e) / c.weight.max(1e-30);
                    let scale = if c.kind == 0 { c.weight } else { lever };
                    blame.push((i, unit * scale));
                }
                b = self.parents[a];
            }
            let worst = blame.iter().map(|x| x.1).fold(0.0, f32::max);
            for &(i, _) in blame.iter().filter(|x| x.1 >= 0.5 * worst) {
                if !std::mem::replace(&mut seen[i * segments + k], true) {
                    hit.push((i, k));
                }
            }
        }
        hit
    }

    /// Tightens the budgets of the pairs `hit` not yet at the smallest share; false when
    /// none could be.
    fn tighten(&mut self, hit: Vec<(usize, usize)>) -> bool {
        let mut changed = false;
        for (i, k) in hit {
            if self.shares[i][k] > MIN_SHARE {
                self.shares[i][k] *= TIGHTEN;
                self.dirty[i] = true;
                changed = true;
            }
        }
        changed
    }
}

/// Counts `report`'s channels by encoding, their keys and the sizes after each stage.
fn count_channels(report: &mut Report, chans: &[Chan], encs: &[Enc], bones: usize, f: usize) {
    for (c, e) in chans.iter().zip(encs) {
        let size = if c.kind == 1 { 16 } else { 12 };
        match e {
            Enc::Rest => report.rest_channels += 1,
            Enc::Constant(_) => {
                report.constant_channels += 1;
                report.after_constants_bytes += size;
                report.after_removal_bytes += size;
            }
            Enc::Animated(segs) => {
                report.animated_channels += 1;
                report.after_constants_bytes += size * f;
                for (k, s) in segs.iter().enumerate() {
                    let kept = s.mask.count_ones() as usize - usize::from(k > 0);
                    report.keys_kept += s.mask.count_ones() as usize;
                    report.keys_before += segment_frames(k, f).1;
                    report.after_removal_bytes += size * kept;
                }
            }
        }
    }
    report.rest_channels += 3 * bones - chans.len();
}

/// The animated channels of `clip` with their reference values and error weights.
fn channels(
    model: &Model,
    clip: &Clip,
    raw: &[Transform],
    raw_model: &[Affine3A],
    bones: usize,
    shell: f32,
    frames: usize,
) -> Vec<Chan> {
    let evals = raw.len() / bones.max(1);
    let (lever, parent_scale) = levers(&model.skeleton.parents, raw_model, bones, evals);
    let mut out = Vec::new();
    for (bone, track) in clip.tracks.iter().enumerate() {
        let rest = model.skeleton.rest[bone];
        for kind in 0..3u32 {
            let (empty, interp) = match kind {
                0 => (
                    track.translation.is_empty(),
                    track.translation.interpolation,
                ),
                1 => (track.rotation.is_empty(), track.rotation.interpolation),
                _ => (track.scale.is_empty(), track.scale.interpolation),
            };
            if empty {
                continue;
            }
            let (values, rest_v) = reference_values(raw, &rest, evals, bones, bone, kind);
            let weight = match kind {
                0 => parent_scale[bone],
                _ => lever[bone] + shell,
            };
            let mut c = Chan {
                bone,
                kind,
                step: interp == Interpolation::Step,
                weight,
                values,
                rest: rest_v,
                drops: Vec::new(),
                range: [0.0; 8],
                range_bytes: [0; 8],
            };
            c.prepare(frames);
            out.push(c);
        }
    }
    out
}

/// Per bone over the whole clip: its lever (the farthest descendant, or itself; the shell
/// is added by the caller) and its parent's largest axis scale (1 for a root).
fn levers(
    parents: &[Option<usize>],
    raw_model: &[Affine3A],
    bones: usize,
    evals: usize,
) -> (Vec<f32>, Vec<f32>) {
    let mut lever = vec![0.0f32; bones];
    let mut parent_scale = vec![1.0f32; bones];
    for e in 0..evals {
        let m = &raw_model[e * bones..(e + 1) * bones];
        for d in 0..bones {
            let p: Vec3A = m[d].translation;
            let mut a = Some(d);
            while let Some(x) = a {
                lever[x] = lever[x].max((p - m[x].translation).length());
                a = parents[x];
            }
            if let Some(pa) = parents[d] {
                let s = m[pa].matrix3;
                let k = s
                    .x_axis
                    .length()
                    .max(s.y_axis.length())
                    .max(s.z_axis.length());
                parent_scale[d] = if e == 0 { k } else { parent_scale[d].max(k) };
            }
        }
    }
    (lever, parent_scale)
}

/// Channel `kind` (0 T, 1 R, 2 S) of `bone` at every evaluation time, and its rest value;
/// rotations normalised, sign-continuous and the rest on the first key's side.
fn reference_values(
    raw: &[Transform],
    rest: &Transform,
    evals: usize,
    bones: usize,
    bone: usize,
    kind: u32,
) -> (Vec<[f32; 4]>, [f32; 4]) {
    let mut values: Vec<[f32; 4]> = (0..evals)
        .map(|e| {
            let l = &raw[e * bones + bone];
            match kind {
                0 => l.translation.extend(0.0).to_array(),
                1 => l.rotation.normalize().to_array(),
                _ => l.scale.extend(0.0).to_array(),
            }
        })
        .collect();
    let mut rest_v = match kind {
        0 => rest.translation.extend(0.0).to_array(),
        1 => rest.rotation.normalize().to_array(),
        _ => rest.scale.extend(0.0).to_array(),
    };
    if kind == 1 {
        for e in 1..evals {
            let (p, q) = (values[e - 1], values[e]);
            if p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] < 0.0 {
                values[e] = q.map(|x| -x);
            }
        }
        let q = values[0];
        if q.iter().zip(&rest_v).map(|(a, b)| a * b).sum::<f32>() < 0.0 {
            rest_v = rest_v.map(|x| -x);
        }
    }
    (values, rest_v)
}
