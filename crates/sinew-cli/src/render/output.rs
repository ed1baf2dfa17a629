//! Where `sinew render`'s pictures go: a PNG still, an animated GIF or APNG, a numbered PNG
//! sequence, or a sprite sheet with its JSON atlas. Every file goes through a temporary
//! file and a rename.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use image::RgbaImage;
use sinew_formats::file::{AtomicFile, StagedFile, write_atomic};

/// What kind of file `--out` (with `--sequence` / `--sheet`) asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// One PNG.
    Still,
    /// An animated GIF (256 colours, 1-bit transparency).
    Gif,
    /// An animated PNG (full colour and alpha).
    Apng,
    /// One PNG per frame: `<stem>_0000.png`, `<stem>_0001.png`, …
    Sequence,
    /// Frames in a grid of `cols` × `rows` cells in one PNG, and `<stem>.json` describing them.
    Sheet { cols: u32, rows: u32 },
}

impl Kind {
    /// The kind for `out` and the flags; refused before anything is drawn.
    pub fn of(out: &Path, sequence: bool, sheet: Option<(u32, u32)>) -> Result<Self> {
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        Ok(match (ext.as_str(), sequence, sheet) {
            ("png", false, None) => Kind::Still,
            ("png", true, None) => Kind::Sequence,
            ("png", false, Some((cols, rows))) => Kind::Sheet { cols, rows },
            ("png", true, Some(_)) => {
                bail!("--sequence and --sheet are two ways to write frames: pick one")
            }
            ("gif", false, None) => Kind::Gif,
            ("apng", false, None) => Kind::Apng,
            ("gif" | "apng", _, _) => bail!(
                "--out {}: --sequence and --sheet write PNG files (name a .png)",
                out.display()
            ),
            (other, _, _) => bail!(
                "--out {}: cannot write '.{other}' images (expected .png for a frame, a --sequence or a --sheet, .gif or .apng for the clip)",
                out.display()
            ),
        })
    }

    /// True for the kinds that hold several frames.
    pub fn animated(self) -> bool {
        self != Kind::Still
    }
}

/// One drawn frame: its picture, clip time and direction (for sheets).
pub struct Shot {
    pub image: RgbaImage,
    pub time: f32,
    pub direction: u32,
    pub yaw_degrees: f32,
    pub camera: sinew_render::Camera,
}

/// `<stem>_<k>.png` beside `out`, numbered with four digits (or more past 9999).
pub fn sequence_path(out: &Path, k: usize) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("frame");
    out.with_file_name(format!("{stem}_{k:04}.png"))
}

/// The atlas written beside a sheet: `<stem>.json`.
pub fn atlas_path(out: &Path) -> PathBuf {
    out.with_extension("json")
}

fn png_bytes(img: &RgbaImage) -> Result<Vec<u8>> {
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .context("encoding the PNG")?;
    Ok(png)
}

/// Writes one PNG.
pub fn write_still(out: &Path, img: &RgbaImage) -> Result<()> {
    write_atomic(out, &png_bytes(img)?).with_context(|| format!("writing {}", out.display()))
}

/// The temporary file an encoder writes into, kept reachable so that it can be renamed
/// into place once the encoder (which owns its writer to the end) is done.
#[derive(Clone)]
pub struct Sink(std::rc::Rc<std::cell::RefCell<Option<AtomicFile>>>);

impl std::io::Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("the file was already committed")),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

/// A PNG of `img` written beside `out`, to be put in place with the other frames of its
/// sequence once all are written.
fn stage_still(out: &Path, img: &RgbaImage) -> Result<StagedFile> {
    let bytes = png_bytes(img)?;
    let mut f = AtomicFile::create(out).with_context(|| format!("creating {}", out.display()))?;
    f.write_all(&bytes)
        .and_then(|()| f.stage())
        .with_context(|| format!("writing {}", out.display()))
}

/// An animation file being written frame by frame (GIF or APNG).
pub struct Animation {
    sink: Sink,
    enc: Encoder,
    /// The file's path, for errors.
    out: PathBuf,
}

enum Encoder {
    Gif(image::codecs::gif::GifEncoder<Sink>, u32),
    Apng(png::Writer<Sink>),
}

impl Animation {
    /// Starts `out` for `frames` frames of `w` × `h` at `fps`.
    pub fn create(kind: Kind, out: &Path, frames: usize, w: u32, h: u32, fps: f32) -> Result<Self> {
        let atomic =
            AtomicFile::create(out).with_context(|| format!("creating {}", out.display()))?;
        let sink = Sink(std::rc::Rc::new(std::cell::RefCell::new(Some(atomic))));
        let file = sink.clone();
        let delay_ms = (1000.0 / fps.clamp(0.1, 1000.0)).round() as u32;
        let enc = match kind {
            Kind::Gif => {
                let mut enc = image::codecs::gif::GifEncoder::new_with_speed(file, 10);
                enc.set_repeat(image::codecs::gif::Repeat::Infinite)?;
                Encoder::Gif(enc, delay_ms)
            }
            Kind::Apng => {
                let mut enc = png::Encoder::new(file, w, h);
                enc.set_color(png::ColorType::Rgba);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_animated(frames as u32, 0)?;
                // Frame delays in 1/1000 s up to 65 s; slower rates in whole tenths.
                let (num, den) = if delay_ms <= u16::MAX as u32 {
                    (delay_ms as u16, 1000)
                } else {
                    ((delay_ms / 100).min(u16::MAX as u32) as u16, 10)
                };
                enc.set_frame_delay(num, den)?;
                Encoder::Apng(enc.write_header()?)
            }
            _ => bail!("not an animation"),
        };
        Ok(Self {
            sink,
            enc,
            out: out.to_path_buf(),
        })
    }

    /// Adds one frame.
    pub fn push(&mut self, img: RgbaImage) -> Result<()> {
        let written = match &mut self.enc {
            Encoder::Gif(enc, ms) => enc
                .encode_frame(image::Frame::from_parts(
                    img,
                    0,
                    0,
                    image::Delay::from_numer_denom_ms(*ms, 1),
                ))
                .map_err(anyhow::Error::from),
            Encoder::Apng(w) => w
                .write_image_data(img.as_raw())
                .map_err(anyhow::Error::from),
        };
        written.with_context(|| format!("writing {}", self.out.display()))
    }

    /// Finishes the file and renames it into place.
    pub fn finish(self, out: &Path) -> Result<()> {
        match self.enc {
            // The GIF encoder writes the trailer when it is dropped; APNG's `finish` the end.
            Encoder::Gif(enc, _) => drop(enc),
            Encoder::Apng(w) => w
                .finish()
                .with_context(|| format!("writing {}", out.display()))?,
        }
        let file = self.sink.0.borrow_mut().take();
        match file {
            Some(f) => f
                .commit()
                .with_context(|| format!("writing {}", out.display())),
            None => bail!("{}: written twice", out.display()),
        }
    }
}

/// Lays `shots` out in a `cols` × `rows` sheet (row by row) and writes it with its atlas:
/// the picture's size, the cell size and per frame its rectangle (x, y, w, h in pixels from
/// the top left), clip time, direction and camera (eye and target in world space, +Y up).
pub fn write_sheet(
    out: &Path,
    cols: u32,
    rows: u32,
    shots: &[Shot],
    clip: Option<&str>,
    fps: f32,
) -> Result<()> {
    let (w, h) = shots
        .first()
        .map_or((1, 1), |s| (s.image.width(), s.image.height()));
    let mut sheet = RgbaImage::new(w * cols, h * rows);
    let mut frames = Vec::new();
    for (i, s) in shots.iter().enumerate() {
        let (x, y) = ((i as u32 % cols) * w, (i as u32 / cols) * h);
        image::imageops::replace(&mut sheet, &s.image, x as i64, y as i64);
        frames.push(serde_json::json!({
            "x": x, "y": y, "w": w, "h": h,
            "time": s.time,
            "direction": s.direction,
            "yaw_degrees": s.yaw_degrees,
            "camera": {
                "eye": s.camera.eye.to_array(),
                "target": s.camera.target.to_array(),
                "distance": (s.camera.eye - s.camera.target).length(),
                "fov_y_degrees": s.camera.fov_y.to_degrees(),
            },
        }));
    }
    let image_name = out
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("sheet.png");
    let atlas = serde_json::json!({
        "image": image_name,
        "size": [w * cols, h * rows],
        "cell": [w, h],
        "columns": cols,
        "rows": rows,
        "clip": clip,
        "fps": fps,
        "directions": shots.iter().map(|s| s.direction).max().map_or(1, |d| d + 1),
        "frames": frames,
    });
    write_still(out, &sheet)?;
    let ap = atlas_path(out);
    let text = serde_json::to_string_pretty(&atlas)? + "\n";
    write_atomic(&ap, text.as_bytes()).with_context(|| format!("writing {}", ap.display()))
}

/// Where every drawn frame goes, per the output kind: written at once (a still, a
/// sequence's files), encoded (GIF, APNG) or kept for the sheet.
pub struct Outputs {
    animation: Option<Animation>,
    shots: Vec<Shot>,
    /// A sequence's frames, written and put in place together at the end (a failure while
    /// writing them leaves the files that were there before).
    staged: Vec<StagedFile>,
    /// Frames handed over so far.
    count: usize,
}

impl Outputs {
    /// Starts the animation file for an animated kind.
    pub fn create(plan: &super::plan::Plan, a: &super::Args) -> Result<Self> {
        let (w, h) = plan.size;
        let animation = match plan.kind {
            Kind::Gif | Kind::Apng => Some(Animation::create(
                plan.kind, &plan.out, plan.total, w, h, a.fps,
            )?),
            _ => None,
        };
        Ok(Outputs {
            animation,
            shots: Vec::new(),
            staged: Vec::new(),
            count: 0,
        })
    }

    /// Hands over one frame: clip time `time`, direction `direction` at `yaw_degrees`.
    pub fn add(
        &mut self,
        plan: &super::plan::Plan,
        image: RgbaImage,
        time: f32,
        direction: u32,
        yaw_degrees: f32,
        camera: sinew_render::Camera,
    ) -> Result<()> {
        let mut shot = Shot {
            image,
            time,
            direction,
            yaw_degrees,
            camera,
        };
        match plan.kind {
            Kind::Still => write_still(&plan.out, &shot.image)?,
            Kind::Gif | Kind::Apng => match &mut self.animation {
                Some(anim) => anim.push(shot.image)?,
                None => bail!("{}: the animation was not started", plan.out.display()),
            },
            Kind::Sequence => {
                let path = sequence_path(&plan.out, self.count);
                self.staged.push(stage_still(&path, &shot.image)?);
                // The atlas of a sequence keeps no pictures.
                shot.image = RgbaImage::new(1, 1);
                self.shots.push(shot);
            }
            Kind::Sheet { .. } => self.shots.push(shot),
        }
        self.count += 1;
        Ok(())
    }

    /// Finishes the animation or writes the sheet, and says what was written.
    pub fn finish(
        self,
        plan: &super::plan::Plan,
        a: &super::Args,
        model: &sinew::Model,
        adapter: &str,
    ) -> Result<()> {
        let out = &plan.out;
        if let Some(anim) = self.animation {
            anim.finish(out)?;
        }
        for (k, frame) in self.staged.into_iter().enumerate() {
            frame
                .commit()
                .with_context(|| format!("writing {}", sequence_path(out, k).display()))?;
        }

        let (w, h) = plan.size;
        let total = plan.total;
        match plan.kind {
            Kind::Still => {
                let what = match (&a.pose, a.crowd) {
                    (Some(p), _) => format!("pose {}", p.display()),
                    (None, Some(n)) => format!("{n} instances, each at its own time"),
                    (None, None) => format!("t = {}", plan.time_of(0)),
                };
                eprintln!("wrote {} ({what}, {w}x{h}, {adapter})", out.display());
            }
            Kind::Gif | Kind::Apng => eprintln!(
                "wrote {} ({total} frames, {w}x{h}, {adapter})",
                out.display()
            ),
            Kind::Sequence => eprintln!(
                "wrote {} to {} ({total} frames, {w}x{h}, {adapter})",
                sequence_path(out, 0).display(),
                sequence_path(out, total - 1).display()
            ),
            Kind::Sheet { cols, rows } => {
                let clip_name = plan.clip.map(|c| model.clips[c].name.as_str());
                write_sheet(out, cols, rows, &self.shots, clip_name, a.fps)?;
                eprintln!(
                    "wrote {} ({cols}x{rows} cells of {w}x{h}, {} directions × {} frames, {adapter}) and its atlas {}",
                    out.display(),
                    a.directions,
                    plan.per_direction,
                    atlas_path(out).display()
                );
            }
        }
        Ok(())
    }
}
