//! Files beside an M3D file, for what the text format cannot hold: the texture images its
//! materials name (M3D names texture files only, so embedded images are written out as
//! files, and PNG and JPEG files named are read back into the model's images), and
//! `<stem>.asset.json` with the asset's copyright and extras (the attribution a CC-BY
//! licence requires) and the names M3D cannot hold (bones, meshes, materials with spaces;
//! see `names.rs`), which [`super::read_m3d_file`] reads back.

use std::path::{Path, PathBuf};

use sinew::{Asset, Image, Model};

use super::{M3dError, M3dErrorKind};

/// The asset file beside `m3d`: `<folder>/<stem>.asset.json`.
pub fn asset_path(m3d: &Path) -> PathBuf {
    let stem = m3d.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    m3d.with_file_name(format!("{stem}.asset.json"))
}

/// Largest asset file read, bytes.
const MAX_ASSET_BYTES: u64 = 16 << 20;

/// Reads `<stem>.asset.json` beside `m3d` into `model.asset` where it exists; a file that
/// cannot be read or parsed is a warning, not an error (the model itself is whole).
pub(super) fn read_asset(m3d: &Path, model: &mut Model) {
    let p = asset_path(m3d);
    if !p.is_file() {
        return;
    }
    let parsed = crate::file::read_regular(&p, MAX_ASSET_BYTES)
        .map_err(|e| e.to_string())
        .and_then(|b| {
            serde_json::from_slice::<serde_json::Value>(&b)
                .map_err(|e| format!("line {}: {e}", e.line()))
        });
    match parsed {
        Ok(v) => {
            model.asset.copyright = v["copyright"].as_str().map(str::to_string);
            model.asset.extras = v.get("extras").map(|e| e.to_string());
            if let Some(names) = v.get("names") {
                for e in super::names::apply_names(names, model) {
                    model.warnings.push(format!(
                        "{}: {e}; those names are left as the M3D text has them",
                        p.display()
                    ));
                }
            }
        }
        Err(e) => model.warnings.push(format!(
            "{}: not read ({e}); the copyright, extras and names it would hold are left out",
            p.display()
        )),
    }
}

/// Reads the PNG and JPEG files `model`'s materials name, from inside the M3D file's folder,
/// into `model.images` (so that a conversion to glTF embeds them); files that are missing
/// or cannot be read are left to the renderer, which says so. DDS files stay files.
pub(super) fn read_textures(m3d: &Path, model: &mut Model) {
    let folder = m3d.parent().unwrap_or(Path::new("."));
    let mut names: Vec<String> = Vec::new();
    for mat in &model.materials {
        for n in [
            &mat.diffuse_map,
            &mat.normal_map,
            &mat.metallic_roughness_map,
        ]
        .into_iter()
        .flatten()
        {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
    }
    for name in names {
        let lower = name.to_ascii_lowercase();
        let mime = if lower.ends_with(".png") {
            "image/png"
        } else if lower.ends_with(".jpg") || lower.ends_with(".jpeg") {
            "image/jpeg"
        } else {
            continue;
        };
        let Ok(p) = crate::file::resolve_inside(folder, &name) else {
            continue;
        };
        if let Ok(bytes) = crate::file::read_regular(&p, crate::file::MAX_IMAGE_FILE_BYTES) {
            model.images.push(sinew::Image {
                name,
                mime: mime.into(),
                bytes,
            });
        }
    }
}

/// A file name for an image called `name` (a glTF URI or label): its last path component,
/// with anything but letters, digits, `.`, `-` and `_` made `_`, and the extension its MIME
/// type says where it has none.
fn image_file_name(name: &str, mime: &str) -> String {
    let last = name.rsplit(['/', '\\']).next().unwrap_or(name);
    let mut s: String = last
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect();
    s = s.trim_start_matches('.').to_string();
    if s.is_empty() {
        s = "texture".into();
    }
    if !s.contains('.') {
        s.push_str(if mime == "image/png" { ".png" } else { ".jpg" });
    }
    shortened(s)
}

/// Longest image file name written, in bytes (file systems allow 255; the M3D's stem comes
/// before it).
const MAX_IMAGE_NAME: usize = 96;

/// `s` (ASCII) cut to [`MAX_IMAGE_NAME`] bytes, its extension kept.
fn shortened(s: String) -> String {
    if s.len() <= MAX_IMAGE_NAME {
        return s;
    }
    let ext = s.rsplit_once('.').map_or("", |(_, e)| e);
    let ext = if ext.len() <= 8 { ext } else { "" };
    let keep = MAX_IMAGE_NAME - ext.len() - 1;
    format!("{}.{ext}", &s[..keep])
        .trim_end_matches('.')
        .to_string()
}

/// Writes `model` as M3D at `path` with its files beside it: each embedded image a
/// material names, as a file named `<stem>_<name>` (kept where the name already starts so),
/// or where that holds other bytes numbered `<stem>_2_<name>`…: no other file is replaced,
/// and one holding the same bytes is used as it is; with the
/// materials naming those files; and the asset file where the model has a copyright,
/// extras or names the M3D text loses (an asset file of an earlier write is removed where
/// there is none to write, so that it never describes another model). Returns the files
/// written beside the M3D.
pub fn write_m3d_with_files(model: &Model, path: &Path) -> Result<Vec<PathBuf>, M3dError> {
    let mut m = model.clone();
    let mut written = Vec::new();
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    let mut chosen: Vec<(String, String)> = Vec::new(); // image name -> file name
    for image in &model.images {
        let token = image.name.replace(char::is_whitespace, "_");
        let used = m.materials.iter().any(|mat| {
            [
                &mat.diffuse_map,
                &mat.normal_map,
                &mat.metallic_roughness_map,
            ]
            .into_iter()
            .flatten()
            .any(|n| *n == image.name || *n == token)
        });
        if !used || image.bytes.is_empty() {
            continue;
        }
        let file = place_image(image, path, stem, &mut written)?;
        chosen.push((image.name.clone(), file.clone()));
        chosen.push((token, file));
    }
    for mat in &mut m.materials {
        for map in [
            &mut mat.diffuse_map,
            &mut mat.normal_map,
            &mut mat.metallic_roughness_map,
        ] {
            if let Some(n) = map
                && let Some((_, f)) = chosen.iter().find(|(i, _)| i == n)
            {
                *n = f.clone();
            }
        }
    }
    super::write_m3d_file(&m, path)?;
    let names = super::names::names_json(&m);
    if m.asset != Asset::default() || names.is_some() {
        let p = asset_path(path);
        crate::file::write_atomic(&p, asset_json(&m.asset, names).as_bytes())
            .map_err(|e| io_error(&p, e))?;
        written.push(p);
    } else {
        let p = asset_path(path);
        if p.is_file() {
            std::fs::remove_file(&p).map_err(|e| io_error(&p, e))?;
        }
    }
    Ok(written)
}

/// An I/O error on the file `p`.
fn io_error(p: &Path, e: std::io::Error) -> M3dError {
    M3dError::whole(p.display().to_string(), M3dErrorKind::Io(e.into()))
}

/// The name of the file beside the M3D file `path` (of stem `stem`) that holds `image`,
/// written where no such file is there yet (and added to `written`).
fn place_image(
    image: &Image,
    path: &Path,
    stem: &str,
    written: &mut Vec<PathBuf>,
) -> Result<String, M3dError> {
    // Its own name where a file of that name beside the output already holds these
    // bytes (textures read from beside an M3D, written back into the same folder);
    // else prefixed with the M3D's stem (glTF labels such as `image0.png` say nothing of
    // the model) unless it already is; then numbered.
    let own = image_file_name(&image.name, &image.mime);
    let first = if own.starts_with(&format!("{stem}_")) {
        own.clone()
    } else {
        format!("{stem}_{own}")
    };
    // Only a regular file (no pipe or device) of the image's own size can hold its bytes.
    let same = |p: &Path| {
        crate::file::read_regular(p, image.bytes.len() as u64).is_ok_and(|b| b == image.bytes)
    };
    let mut placed = same(&path.with_file_name(&own)).then(|| own.clone());
    let candidates = std::iter::once(first).chain((2..100).map(|k| format!("{stem}_{k}_{own}")));
    for c in candidates {
        if placed.is_some() {
            break;
        }
        let p = path.with_file_name(&c);
        if same(&p) {
            placed = Some(c);
        } else if !p.exists() {
            crate::file::write_atomic(&p, &image.bytes).map_err(|e| io_error(&p, e))?;
            written.push(p);
            placed = Some(c);
        }
    }
    let Some(file) = placed else {
        return Err(M3dError::whole(
            path.display().to_string(),
            M3dErrorKind::Io(crate::file::IoFailure::other(format!(
                "no free file name beside it for image '{}'",
                image.name
            ))),
        ));
    };
    Ok(file)
}

/// The asset file's text: the copyright and the extras (as JSON where they parse).
fn asset_json(asset: &Asset, names: Option<serde_json::Value>) -> String {
    let mut v = serde_json::Map::new();
    if let Some(names) = names {
        v.insert("names".into(), names);
    }

    if let Some(c) = &asset.copyright {
        v.insert("copyright".into(), c.clone().into());
    }
    if let Some(e) = &asset.extras {
        let e = serde_json::from_str(e).unwrap_or_else(|_| e.clone().into());
        v.insert("extras".into(), e);
    }
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

#[cfg(test)]
mod tests {
    use super::image_file_name;

    #[test]
    fn image_names_become_plain_file_names() {
        assert_eq!(
            image_file_name("Fox texture.png", "image/png"),
            "Fox_texture.png"
        );
        assert_eq!(
            image_file_name("../../etc/passwd", "image/png"),
            "passwd.png"
        );
        assert_eq!(image_file_name("a\\b\\..", "image/jpeg"), "texture.jpg");
        assert_eq!(image_file_name("img0", "image/jpeg"), "img0.jpg");
        let long = image_file_name(&format!("{}.png", "a".repeat(5000)), "image/png");
        assert_eq!(long, format!("{}.png", "a".repeat(92)));
    }
}
