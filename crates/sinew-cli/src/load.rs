//! Loading and saving models by file extension.

use std::path::Path;

use anyhow::{Context, Result, bail};
use sinew::Model;
use sinew_offline::demo;

/// Largest small text file read (a bone map, a viewer script).
pub const MAX_TEXT_BYTES: u64 = 4 << 20;

/// Reads a small UTF-8 text file the user named: a regular file (no pipe or device) of at
/// most [`MAX_TEXT_BYTES`].
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = sinew_formats::file::read_regular(path, MAX_TEXT_BYTES)
        .with_context(|| format!("reading {}", path.display()))?;
    String::from_utf8(bytes).with_context(|| format!("{}: not UTF-8 text", path.display()))
}

/// What a MODEL argument names: a path, or the demo when absent (or literally "demo").
pub fn model_name(path: Option<&Path>) -> String {
    match path {
        None => "demo".into(),
        Some(p) => p.display().to_string(),
    }
}

pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Refuses to replace an existing `path` that the user did not name as the output
/// (`named`), unless `force`; what is written goes through a temporary file either way.
pub fn check_output(path: &Path, named: bool, force: bool) -> Result<()> {
    if path.exists() && !named && !force {
        bail!(
            "{} exists and was not named as the output: not replacing it (name it explicitly, or pass --force)",
            path.display()
        );
    }
    if path.is_dir() {
        bail!("{} is a folder, not a file to write", path.display());
    }
    Ok(())
}

/// A loaded model, with its compressed clips when it came from a `.snw` file (the model's
/// `clips` are then decoded from them).
pub struct Loaded {
    pub model: Model,
    pub compressed: Option<Vec<sinew::compressed::CompressedClip>>,
}

/// Loads a model by extension with its runtime form ([`sinew_formats::load_rig`]: a `.snw`
/// file's clips sampled in place); `None` or `demo` gives the built-in character. Prints what
/// the loader noted, as [`load`] does.
pub fn load_rig(path: Option<&Path>) -> Result<(Model, sinew::Rig)> {
    if let Some(p) = path
        && extension(p) == "snw"
    {
        return Ok(sinew_formats::load_rig(p)?);
    }
    let model = load(path)?;
    let rig = sinew::Rig::build(&model)?;
    Ok((model, rig))
}

/// Loads a model by extension, keeping a `.snw` file's compressed clips.
pub fn load_runtime(path: Option<&Path>) -> Result<Loaded> {
    if let Some(p) = path
        && extension(p) == "snw"
    {
        let snw = sinew_formats::read_snw_file(p)?;
        return Ok(Loaded {
            model: snw.model_with_clips(),
            compressed: Some(snw.clips),
        });
    }
    Ok(Loaded {
        model: load(path)?,
        compressed: None,
    })
}

/// Loads a model by extension ([`sinew_formats::load`]) and prints what the loader noted;
/// `None` or `demo` gives the built-in character.
pub fn load(path: Option<&Path>) -> Result<Model> {
    let Some(path) = path.filter(|p| p.as_os_str() != "demo") else {
        return Ok(demo::build());
    };
    let m = sinew_formats::load(path)?;
    let kind = match sinew_formats::Format::of(path)? {
        sinew_formats::Format::Bvh | sinew_formats::Format::Fbx => "note",
        _ => "warning",
    };
    let mut seen = std::collections::HashSet::new();
    for w in &m.warnings {
        if seen.insert(w) {
            eprintln!("{kind}: {}: {w}", path.display());
        }
    }
    Ok(m)
}

/// What a saved file holds: vertices, bones, clips.
pub struct Written {
    pub vertices: usize,
    pub bones: usize,
    pub clips: usize,
}

/// Saves a model by extension ([`sinew_formats::save`], converting conventions where the
/// format needs it); prints what the conversion changed, computed or dropped and the files
/// written beside it, and returns what the file holds.
pub fn save(model: &Model, path: &Path) -> Result<Written> {
    let saved = sinew_formats::save(model, path)?;
    for n in &saved.notes {
        eprintln!("note: {n}");
    }
    for f in &saved.files {
        eprintln!("wrote {}", f.display());
    }
    Ok(Written {
        vertices: saved.vertices,
        bones: saved.bones,
        clips: saved.clips,
    })
}

/// `sinew convert [INPUT] OUTPUT`: with one path (the demo character is written) an
/// existing file is replaced only with `force`; with two, OUTPUT is the user's choice.
pub fn convert(input: Option<&Path>, output: &Path, force: bool) -> Result<()> {
    check_output(output, input.is_some(), force)?;
    if let Some(i) = input
        && i.canonicalize()
            .ok()
            .is_some_and(|c| output.canonicalize().ok() == Some(c))
        && !force
    {
        bail!(
            "{} is both the input and the output: pass --force to rewrite it in place",
            i.display()
        );
    }
    let model = load(input)?;
    let w = save(&model, output)?;
    eprintln!(
        "wrote {} ({} vertices, {} bones, {} clips)",
        output.display(),
        w.vertices,
        w.bones,
        w.clips
    );
    Ok(())
}

/// The model's textures (its images, files beside `path`, files in `extra`), each problem
/// printed once as a warning.
pub fn load_textures(model: &Model, path: Option<&Path>, extra: Option<&Path>) -> sinew::Textures {
    let mut notes = sinew_formats::Notes::new();
    let textures = sinew_formats::load_textures(model, path, extra, &mut notes);
    for n in notes {
        eprintln!("warning: {n}");
    }
    textures
}
