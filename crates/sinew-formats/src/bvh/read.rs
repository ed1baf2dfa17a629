//! Reading BVH files (see the module note of [`super`]).

use std::path::Path;

use glam::{Quat, Vec3};
use sinew::skeleton::SkeletonBuilder;
use sinew::{Channel, Clip, Handedness, Model, Track, Transform};

use super::{BvhError, BvhErrorKind, MAX_JOINTS, unit_note};

/// One whitespace-separated token and where it starts (1-based).
#[derive(Clone, Copy)]
struct Tok<'a> {
    text: &'a str,
    line: usize,
    column: usize,
}

/// A channel of a joint, as named in `CHANNELS`.
#[derive(Clone, Copy, PartialEq)]
enum Chan {
    Pos(usize),
    Rot(Vec3),
}

struct Joint {
    name: String,
    parent: Option<usize>,
    offset: Vec3,
    channels: Vec<Chan>,
}

/// The MOTION section's frames: per joint, its rotation and position at each frame (empty
/// where the joint has no such channels).
struct Motion {
    frames: usize,
    /// `Frame Time:`, seconds.
    frame_time: f32,
    times: Vec<f32>,
    rot: Vec<Vec<Quat>>,
    pos: Vec<Vec<Vec3>>,
}

struct Parser<'a> {
    file: &'a str,
    toks: Vec<Tok<'a>>,
    at: usize,
    /// Where the text ends (line, column), for errors at the end of the file.
    end: (usize, usize),
}

impl<'a> Parser<'a> {
    fn err_at(&self, t: Option<Tok<'_>>, kind: BvhErrorKind) -> BvhError {
        let (line, column) = t.map_or((0, 0), |t| (t.line, t.column));
        BvhError {
            file: self.file.to_string(),
            line,
            column,
            kind,
        }
    }

    fn syntax(&self, t: Option<Tok<'_>>, m: String) -> BvhError {
        self.err_at(t, BvhErrorKind::Syntax(m))
    }

    fn peek(&self) -> Option<Tok<'a>> {
        self.toks.get(self.at).copied()
    }

    fn next(&mut self, what: &str) -> Result<Tok<'a>, BvhError> {
        match self.peek() {
            Some(t) => {
                self.at += 1;
                Ok(t)
            }
            None => {
                let end = Tok {
                    text: "",
                    line: self.end.0,
                    column: self.end.1,
                };
                Err(self.syntax(
                    Some(end),
                    format!("expected {what}, found the end of the file"),
                ))
            }
        }
    }

    fn expect(&mut self, word: &str) -> Result<Tok<'a>, BvhError> {
        let t = self.next(&format!("'{word}'"))?;
        if t.text == word {
            Ok(t)
        } else {
            Err(self.syntax(Some(t), format!("expected '{word}', found '{}'", t.text)))
        }
    }

    fn number(&mut self, what: &str) -> Result<f32, BvhError> {
        let t = self.next(what)?;
        match t.text.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.syntax(
                Some(t),
                format!("expected {what} (a finite number), found '{}'", t.text),
            )),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<Vec3, BvhError> {
        Ok(Vec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }

    /// The rest of the line after `kw` (a joint's name may hold spaces).
    fn name(&mut self, kw: Tok<'a>) -> Result<String, BvhError> {
        let mut parts = Vec::new();
        while let Some(t) = self.peek() {
            if t.line != kw.line || t.text == "{" {
                break;
            }
            parts.push(t.text);
            self.at += 1;
        }
        if parts.is_empty() {
            return Err(self.syntax(Some(kw), format!("expected a name after '{}'", kw.text)));
        }
        Ok(parts.join(" "))
    }

    /// `HIERARCHY`'s joints and End Sites, parents first, through `MOTION`.
    fn hierarchy(&mut self) -> Result<Vec<Joint>, BvhError> {
        let mut joints: Vec<Joint> = Vec::new();
        let mut open: Vec<usize> = Vec::new();
        loop {
            let t = self.next("'ROOT', 'JOINT', 'End Site', '}' or 'MOTION'")?;
            match t.text {
                "MOTION" if open.is_empty() && !joints.is_empty() => break,
                "ROOT" | "JOINT" if (t.text == "ROOT") == open.is_empty() => {
                    let joint = self.joint(t, open.last().copied())?;
                    joints.push(joint);
                    open.push(joints.len() - 1);
                }
                "End" if !open.is_empty() => {
                    let offset = self.end_site()?;
                    let parent = *open.last().expect("checked above");
                    joints.push(Joint {
                        name: format!("{} End", joints[parent].name),
                        parent: Some(parent),
                        offset,
                        channels: Vec::new(),
                    });
                }
                "}" if !open.is_empty() => {
                    open.pop();
                }
                other => {
                    let expected = if open.is_empty() {
                        "'ROOT' or 'MOTION'"
                    } else {
                        "'JOINT', 'End Site' or '}'"
                    };
                    return Err(
                        self.syntax(Some(t), format!("expected {expected}, found '{other}'"))
                    );
                }
            }
            if joints.len() > MAX_JOINTS {
                return Err(self.err_at(
                    Some(t),
                    BvhErrorKind::Limit(format!("more than {MAX_JOINTS} joints")),
                ));
            }
        }
        Ok(joints)
    }

    /// A `ROOT` or `JOINT` (the keyword `kw` read) up to its children: name, `{`, `OFFSET`
    /// and its channels.
    fn joint(&mut self, kw: Tok<'a>, parent: Option<usize>) -> Result<Joint, BvhError> {
        let name = self.name(kw)?;
        self.expect("{")?;
        self.expect("OFFSET")?;
        let offset = self.vec3("an OFFSET component")?;
        let channels = self.channels()?;
        Ok(Joint {
            name,
            parent,
            offset,
            channels,
        })
    }

    /// A joint's `CHANNELS n …` where present (none where not).
    fn channels(&mut self) -> Result<Vec<Chan>, BvhError> {
        let mut channels = Vec::new();
        if self.peek().is_none_or(|t| t.text != "CHANNELS") {
            return Ok(channels);
        }
        self.at += 1;
        let nt = self.next("a channel count")?;
        let n: usize = nt
            .text
            .parse()
            .ok()
            .filter(|n| (1..=6).contains(n))
            .ok_or_else(|| {
                self.syntax(
                    Some(nt),
                    format!("expected a channel count of 1 to 6, found '{}'", nt.text),
                )
            })?;
        for _ in 0..n {
            channels.push(self.channel()?);
        }
        Ok(channels)
    }

    /// One channel name of `CHANNELS`.
    fn channel(&mut self) -> Result<Chan, BvhError> {
        let c = self.next("a channel name")?;
        Ok(match c.text {
            "Xposition" => Chan::Pos(0),
            "Yposition" => Chan::Pos(1),
            "Zposition" => Chan::Pos(2),
            "Xrotation" => Chan::Rot(Vec3::X),
            "Yrotation" => Chan::Rot(Vec3::Y),
            "Zrotation" => Chan::Rot(Vec3::Z),
            other => {
                return Err(self.syntax(
                    Some(c),
                    format!("expected a channel (Xposition … Zrotation), found '{other}'"),
                ));
            }
        })
    }

    /// `Site { OFFSET x y z }` after `End`: the End Site's offset.
    fn end_site(&mut self) -> Result<Vec3, BvhError> {
        self.expect("Site")?;
        self.expect("{")?;
        self.expect("OFFSET")?;
        let offset = self.vec3("an OFFSET component")?;
        self.expect("}")?;
        Ok(offset)
    }

    /// The MOTION section after its keyword: the header, every frame, then the end of the
    /// file.
    fn motion(&mut self, joints: &[Joint]) -> Result<Motion, BvhError> {
        let (frames, dt) = self.motion_header(joints)?;
        // Work and memory are bounded by channels x frames, which the header check bounds by
        // the file's length: joints without channels are never visited per frame.
        let moving: Vec<usize> = (0..joints.len())
            .filter(|&j| !joints[j].channels.is_empty())
            .collect();
        let keyed_frames = if moving.is_empty() { 0 } else { frames };
        let times: Vec<f32> = (0..keyed_frames)
            .map(|i| (i as f64 * dt as f64) as f32)
            .collect();
        let mut rot: Vec<Vec<Quat>> = vec![Vec::new(); joints.len()];
        let mut pos: Vec<Vec<Vec3>> = vec![Vec::new(); joints.len()];
        for &j in &moving {
            rot[j].reserve_exact(frames);
        }
        for _ in 0..keyed_frames {
            for &j in &moving {
                let joint = &joints[j];
                let (q, t) = self.joint_frame(joint)?;

                rot[j].push(q);
                if joint.channels.iter().any(|c| matches!(c, Chan::Pos(_))) {
                    pos[j].push(t);
                }
            }
        }
        if let Some(t) = self.peek() {
            return Err(self.syntax(
                Some(t),
                format!(
                    "expected the end of the file after {frames} frames, found '{}'",
                    t.text
                ),
            ));
        }
        Ok(Motion {
            frames,
            frame_time: dt,
            times,
            rot,
            pos,
        })
    }

    /// `Frames: N` and `Frame Time: t`, checked against what the file holds: (N, t).
    fn motion_header(&mut self, joints: &[Joint]) -> Result<(usize, f32), BvhError> {
        self.expect("Frames:")?;
        let ft = self.next("a frame count")?;
        let frames: usize = ft.text.parse().map_err(|_| {
            self.syntax(
                Some(ft),
                format!("expected a frame count, found '{}'", ft.text),
            )
        })?;
        self.expect("Frame")?;
        self.expect("Time:")?;
        let tt = self.peek();
        let dt = self.number("the frame time")?;
        if dt <= 0.0 {
            return Err(self.syntax(tt, format!("expected a frame time above 0, found {dt}")));
        }
        let per_frame: usize = joints.iter().map(|j| j.channels.len()).sum();
        let left = self.toks.len() - self.at;
        // Counts never allocate more than the file holds: every value is a token.
        if frames.saturating_mul(per_frame) > left {
            return Err(self.err_at(
                Some(ft),
                BvhErrorKind::Limit(format!(
                    "{frames} frames of {per_frame} channels need {} values, the file has {left}",
                    frames.saturating_mul(per_frame)
                )),
            ));
        }
        if (frames as f64) * (dt as f64) > sinew::clip::MAX_KEY_TIME as f64 {
            return Err(self.err_at(
                Some(ft),
                BvhErrorKind::Limit(format!(
                    "{frames} frames of {dt} s last past {} s",
                    sinew::clip::MAX_KEY_TIME
                )),
            ));
        }
        Ok((frames, dt))
    }

    /// One joint's channel values of a frame: its rotation and its translation (OFFSET plus
    /// the position channels).
    fn joint_frame(&mut self, joint: &Joint) -> Result<(Quat, Vec3), BvhError> {
        let mut q = Quat::IDENTITY;
        let mut t = joint.offset;
        for c in &joint.channels {
            let v = self.number("a channel value")?;
            match c {
                Chan::Pos(k) => t[*k] += v,
                Chan::Rot(axis) => q *= Quat::from_axis_angle(*axis, v.to_radians()),
            }
        }
        Ok((q, t))
    }
}

/// The text's tokens, and where it ends (line, column; both from 1).
fn tokens(text: &str) -> (Vec<Tok<'_>>, (usize, usize)) {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    let mut end = (1, 1);
    for (l, line) in text.split('\n').enumerate() {
        end = (l + 1, line.trim_end_matches('\r').chars().count() + 1);
        let mut col = 0;
        for part in line.split(|c: char| c.is_ascii_whitespace()) {
            if !part.is_empty() {
                out.push(Tok {
                    text: part,
                    line: l + 1,
                    column: col + 1,
                });
            }
            col += part.len() + 1;
        }
    }
    (out, end)
}

/// Reads a BVH file from its text; `file` names it in errors.
pub fn read_bvh(file: &str, text: &str) -> Result<Model, BvhError> {
    let (toks, end) = tokens(text);
    let mut p = Parser {
        file,
        toks,
        at: 0,
        end,
    };
    p.expect("HIERARCHY")?;
    let joints = p.hierarchy()?;
    let motion = p.motion(&joints)?;

    let mut b = SkeletonBuilder::new();
    for j in &joints {
        b.add(
            &j.name,
            j.parent,
            Transform {
                translation: j.offset,
                ..Transform::IDENTITY
            },
        );
    }
    let (skeleton, _) = b
        .build()
        .map_err(|e| p.err_at(None, BvhErrorKind::Syntax(e.to_string())))?;
    let frames = motion.frames;
    let frame_rate = 1.0 / motion.frame_time;
    let tracks = tracks(&joints, motion);
    let stem = Path::new(file)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("motion")
        .to_string();
    let mut model = Model {
        handedness: Handedness::Right,
        skeleton,
        clips: if frames > 0 {
            vec![Clip {
                frame_rate: frame_rate.is_finite().then_some(frame_rate),
                name: stem,
                tracks,
                morph: Vec::new(),
            }]
        } else {
            Vec::new()
        },
        ..Model::default()
    };
    let height = rest_height(&model);
    model.warnings.push(unit_note(height));
    model.unit_meters = super::unit_guess(height).map(|(m, _)| m);
    model
        .validate()
        .map_err(|e| p.err_at(None, BvhErrorKind::Syntax(e.to_string())))?;
    Ok(model)
}

/// The clip's tracks: a joint's keys where it has channels of the kind and there are frames.
fn tracks(joints: &[Joint], motion: Motion) -> Vec<Track> {
    let Motion {
        frames,
        times,
        mut rot,
        mut pos,
        ..
    } = motion;
    let has_rotation = |j: &Joint| j.channels.iter().any(|c| matches!(c, Chan::Rot(_)));
    joints
        .iter()
        .enumerate()
        .map(|(i, j)| Track {
            translation: if pos[i].is_empty() || frames == 0 {
                Channel::default()
            } else {
                Channel::linear(times.clone(), std::mem::take(&mut pos[i]))
            },
            rotation: if has_rotation(j) && frames > 0 {
                Channel::linear(times.clone(), std::mem::take(&mut rot[i]))
            } else {
                Channel::default()
            },
            scale: Channel::default(),
        })
        .collect()
}

/// Height of the rest pose's joints: their largest extent along an axis (BVH files come
/// +Y or +Z up).
fn rest_height(model: &Model) -> f32 {
    let mut to_root = vec![glam::Mat4::IDENTITY; model.skeleton.len()];
    let _ = sinew::pose::local_to_model(
        &model.skeleton.parents,
        &model.skeleton.rest,
        glam::Mat4::IDENTITY,
        &mut to_root,
    );
    let (lo, hi) = to_root.iter().map(|m| m.w_axis.truncate()).fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(a, b), p| (a.min(p), b.max(p)),
    );
    (hi - lo).max(Vec3::ZERO).max_element()
}

/// Reads a BVH file by path (a regular file of at most [`crate::file::MAX_MODEL_BYTES`]).
pub fn read_bvh_file(path: &Path) -> Result<Model, BvhError> {
    let file = path.display().to_string();
    let bytes =
        crate::file::read_regular(path, crate::file::MAX_MODEL_BYTES).map_err(|e| BvhError {
            file: file.clone(),
            line: 0,
            column: 0,
            kind: BvhErrorKind::Io(e.into()),
        })?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let good = &bytes[..e.valid_up_to()];
        let line_start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        BvhError {
            file: file.clone(),
            line: good.iter().filter(|&&b| b == b'\n').count() + 1,
            column: e.valid_up_to() - line_start + 1,
            kind: BvhErrorKind::Syntax(format!("byte {}: expected UTF-8 text", e.valid_up_to())),
        }
    })?;
    read_bvh(&file, text)
}
