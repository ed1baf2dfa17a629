//! What `sinew render` will draw, checked before the GPU or any output file is touched: the
//! output kind, the clip, the image size, the frames per direction and their times.

use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};
use sinew::Model;

use super::output::{self, Kind};
use super::{Args, MAX_CROWD};
use crate::load::model_name;

/// Widest and tallest sprite sheet, in pixels (its cells are kept until it is written).
pub const MAX_SHEET_SIDE: u64 = 16_384;

/// Most frames one GIF may hold (at the default 25 fps, 400 s of animation).
pub const MAX_FRAMES: usize = 10_000;

/// The checked arguments, and (after [`Plan::for_model`]) what they mean for the model.
pub struct Plan {
    /// The output file.
    pub out: PathBuf,
    /// What kind of file it is.
    pub kind: Kind,
    /// The clip drawn (none: the rest pose or a `--pose` spec).
    pub clip: Option<usize>,
    /// Image width and height in pixels.
    pub size: (u32, u32),
    /// The clip's time range (0, 0 without a clip).
    pub start: f32,
    /// See `start`.
    pub end: f32,
    /// Frames drawn per camera direction.
    pub per_direction: usize,
    /// Frames drawn in all.
    pub total: usize,
    /// `--time`, for a still.
    time: Option<f32>,
}

impl Plan {
    /// Refuses flags that do not go together and an output that may not be replaced.
    pub fn check(a: &Args) -> Result<Self> {
        // `--out` is named by the user (replaced if it exists), or the default `sinew.png` (not).
        let out_named = a.out.is_some();
        let out = a.out.clone().unwrap_or_else(|| PathBuf::from("sinew.png"));
        let kind = Kind::of(&out, a.sequence, a.sheet)?;
        check_flags(a, kind)?;
        crate::load::check_output(&out, out_named, a.force)?;
        Ok(Plan {
            out,
            kind,
            clip: None,
            size: (0, 0),
            start: 0.0,
            end: 0.0,
            per_direction: 1,
            total: 1,
            time: a.time,
        })
    }

    /// The clip, size and frames for `model` (or for `graph_duration` seconds of a graph);
    /// refuses files beside the output that exist.
    pub fn for_model(
        mut self,
        a: &Args,
        model: &Model,
        graph_duration: Option<f32>,
    ) -> Result<Self> {
        self.clip = match graph_duration {
            Some(_) => None,
            None => find_clip(a, model)?,
        };
        self.size = match &a.size {
            Some(s) => parse_size(s)?,
            None => match self.kind {
                Kind::Still => (800, 800),
                Kind::Sheet { .. } => (128, 128),
                _ => (400, 400),
            },
        };
        if let Kind::Sheet { cols, rows } = self.kind {
            let (w, h) = (
                cols as u64 * self.size.0 as u64,
                rows as u64 * self.size.1 as u64,
            );
            if w > MAX_SHEET_SIDE || h > MAX_SHEET_SIDE {
                bail!(
                    "--sheet {cols}x{rows} of {}x{} cells is a {w}x{h} image: at most {MAX_SHEET_SIDE} pixels a side (fewer cells or a smaller --size)",
                    self.size.0,
                    self.size.1
                );
            }
        }
        (self.start, self.end) = match graph_duration {
            Some(d) => (0.0, d),
            None => (self.clip).map_or((0.0, 0.0), |c| model.clips[c].time_range()),
        };

        self.per_direction = self.frames_per_direction(a)?;
        self.total = self.per_direction * a.directions as usize;
        self.check_beside(a.force)?;
        if let Some(t) = a.time
            && self.clip.is_some()
            && (t < self.start || t > self.end)
        {
            eprintln!(
                "note: --time {t} is outside the clip ({} to {} s): the pose is held at its {}",
                self.start,
                self.end,
                if t < self.start {
                    "first key"
                } else {
                    "last key"
                }
            );
        }
        Ok(self)
    }

    /// The clip time of frame `i` of a direction.
    pub fn time_of(&self, i: usize) -> f32 {
        let (start, end) = (self.start, self.end);
        if self.kind == Kind::Still {
            self.time.unwrap_or(start + (end - start) / 3.0)
        } else {
            (start as f64 + (end as f64 - start as f64) * i as f64 / self.per_direction as f64)
                as f32
        }
    }

    /// A sheet's cells split over its directions; an animation's `--frames` or the clip at
    /// `--fps`; one for a still.
    fn frames_per_direction(&self, a: &Args) -> Result<usize> {
        Ok(match self.kind {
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
            _ => frame_count(a.frames, self.start, self.end, a.fps)?,
        })
    }

    /// Files written beside the output are refused where they exist (they were not named),
    /// unless `--force`.
    fn check_beside(&self, force: bool) -> Result<()> {
        let beside: Vec<PathBuf> = match self.kind {
            Kind::Sheet { .. } => vec![output::atlas_path(&self.out)],
            Kind::Sequence => (0..self.total)
                .map(|k| output::sequence_path(&self.out, k))
                .collect(),
            _ => Vec::new(),
        };
        if !force && let Some(p) = beside.iter().find(|p| p.exists()) {
            bail!(
                "{} exists and would be written beside --out {}: not replacing it (pass --force)",
                p.display(),
                self.out.display()
            );
        }
        Ok(())
    }
}

/// Flags that do not go together, and values out of range.
fn check_flags(a: &Args, kind: Kind) -> Result<()> {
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
    Ok(())
}

/// `--clip` by name or index; else the first clip, or none when the model has no clip.
fn find_clip(a: &Args, model: &Model) -> Result<Option<usize>> {
    Ok(match &a.clip {
        Some(c) => Some(model.find_clip(c).ok_or_else(|| {
            let names: Vec<String> = (model.clips.iter().enumerate())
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
    })
}

/// `--size WIDTHxHEIGHT`, each side 16 to 8192.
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
