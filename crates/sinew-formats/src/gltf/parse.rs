//! glTF / GLB bytes to a validated `gltf::Gltf`: the checks the gltf crate skips or panics
//! on are made first (GLB header lengths, the asset version, attribute, channel and image
//! references), every error with its JSON path or GLB place; and the references to files and
//! data URIs a document makes, resolved inside the model's folder only.

use std::path::Path;

use base64::Engine as _;

use super::{GltfError, GltfErrorKind};

/// `accessors[3].bufferView` → `/accessors/3/bufferView`.
fn pointer(path: &str) -> String {
    let mut out = String::from("/");
    for c in path.chars() {
        match c {
            '.' | '[' => out.push('/'),
            ']' => {}
            c => out.push(c),
        }
    }
    out.replace("//", "/")
}

fn parse_error(file: &str, e: gltf::Error) -> GltfError {
    match e {
        gltf::Error::Validation(list) => {
            let (path, err) = &list[0];
            let more = if list.len() > 1 {
                format!(" (and {} more problems)", list.len() - 1)
            } else {
                String::new()
            };
            GltfError::new(file, pointer(&path.to_string()), format!("{err}{more}"))
        }
        gltf::Error::Deserialize(j) => GltfError::of(
            file,
            format!("JSON line {}, column {}", j.line(), j.column()),
            GltfErrorKind::Syntax(format!("invalid JSON: {j}")),
        ),
        gltf::Error::Binary(b) => {
            use gltf::binary::Error as B;
            let (at, what) = match b {
                B::Io(e) => (
                    "GLB header".to_string(),
                    format!("the file ends inside the 12-byte header or a chunk header ({e})"),
                ),
                B::Version(v) => (
                    "GLB header, byte 4".into(),
                    format!("version {v}, expected 2"),
                ),
                B::Magic(m) => (
                    "GLB header, byte 0".into(),
                    format!("magic {m:02x?}, expected 'glTF'"),
                ),
                B::Length {
                    length,
                    length_read,
                } => (
                    "GLB header, byte 8".into(),
                    format!("the header declares {length} bytes, the file has {length_read}"),
                ),
                B::ChunkLength {
                    ty,
                    length,
                    length_read,
                } => (
                    format!("GLB {ty:?} chunk"),
                    format!("declares {length} bytes, {length_read} are present"),
                ),
                B::ChunkType(ty) => (
                    format!("GLB {ty:?} chunk"),
                    "chunk in the wrong place".into(),
                ),
                B::UnknownChunkType(t) => {
                    ("GLB chunk".into(), format!("unknown chunk type {t:02x?}"))
                }
            };
            GltfError::of(
                file,
                at,
                GltfErrorKind::Syntax(format!("invalid GLB: {what}")),
            )
        }
        other => GltfError::new(file, "", other.to_string()),
    }
}

pub(super) fn decode_data_uri(uri: &str) -> Option<Vec<u8>> {
    let rest = uri.strip_prefix("data:")?;
    let (_, data) = rest.split_once(";base64,")?;
    base64::engine::general_purpose::STANDARD.decode(data).ok()
}

/// A relative URI (percent-decoded) resolved inside the model's folder, read from a regular
/// file, at most `limit` bytes (`exact`: refuse a longer file; else read its first `limit`).
pub(super) fn read_uri(
    base: Option<&Path>,
    uri: &str,
    limit: u64,
    exact: bool,
) -> Result<Vec<u8>, GltfErrorKind> {
    let mut decoded = Vec::with_capacity(uri.len());
    let b = uri.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && let Some(v) = std::str::from_utf8(&b[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            decoded.push(v);
            i += 3;
            continue;
        }
        decoded.push(b[i]);
        i += 1;
    }
    let rel = String::from_utf8_lossy(&decoded).into_owned();
    if uri.contains("://") {
        return Err(GltfErrorKind::Outside(format!(
            "'{uri}' is not a relative file reference (only files inside the model's folder are read)"
        )));
    }
    let Some(base) = base else {
        return Err(GltfErrorKind::Unsupported(
            "the model was read from memory, with no folder to resolve it against".into(),
        ));
    };
    let path = crate::file::resolve_inside(base, &rel)
        .map_err(|e| GltfErrorKind::Outside(e.to_string()))?;
    let read = if exact {
        crate::file::read_regular(&path, limit)
    } else {
        crate::file::read_regular_prefix(&path, limit)
    };
    read.map_err(|e| GltfErrorKind::Io(e.into()))
}

/// Bytes that start neither as JSON nor as a GLB file are refused at byte 0.
fn check_magic(name: &str, bytes: &[u8]) -> Result<(), GltfError> {
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    if !bytes.starts_with(b"glTF") && first != Some(&b'{') {
        let found = if bytes.is_empty() {
            "an empty file".to_string()
        } else {
            format!("{:02x?}", &bytes[..bytes.len().min(4)])
        };
        return Err(GltfError::of(
            name,
            "byte 0",
            GltfErrorKind::Syntax(format!(
                "expected glTF JSON ('{{') or a GLB file (magic 'glTF'), found {found}"
            )),
        ));
    }
    Ok(())
}

/// A GLB header's declared length: at least its headers, and the file's length.
fn check_glb_length(name: &str, bytes: &[u8]) -> Result<(), GltfError> {
    // The gltf crate subtracts the 12-byte header from the declared length unchecked.
    if bytes.starts_with(b"glTF") && bytes.len() >= 12 {
        let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if length < 20 {
            return Err(GltfError::of(
                name,
                "GLB header, byte 8",
                GltfErrorKind::Syntax(format!(
                    "invalid GLB: declares {length} bytes, less than its 12-byte header and the 8-byte header of the JSON chunk"
                )),
            ));
        }
        if length as usize != bytes.len() {
            return Err(GltfError::of(
                name,
                "GLB header, byte 8",
                GltfErrorKind::Syntax(format!(
                    "invalid GLB: the header declares {length} bytes, the file has {}",
                    bytes.len()
                )),
            ));
        }
    }
    Ok(())
}

/// The asset's version is 2.x.
fn check_version(name: &str, root: &gltf::json::Root) -> Result<(), GltfError> {
    if !root.asset.version.starts_with("2.") {
        return Err(GltfError::of(
            name,
            "/asset/version",
            GltfErrorKind::Unsupported(format!(
                "expected glTF version 2.x, found '{}'",
                root.asset.version
            )),
        ));
    }
    Ok(())
}

/// Every primitive attribute names an accessor that exists.
fn check_attributes(name: &str, root: &gltf::json::Root) -> Result<(), GltfError> {
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            for (sem, a) in &p.attributes {
                if a.value() >= root.accessors.len() {
                    let sem = match sem {
                        gltf::json::validation::Checked::Valid(s) => s.to_string(),
                        gltf::json::validation::Checked::Invalid => "?".into(),
                    };
                    return Err(GltfError::new(
                        name,
                        format!("/meshes/{mi}/primitives/{pi}/attributes/{sem}"),
                        format!(
                            "accessor {} does not exist ({} accessors)",
                            a.value(),
                            root.accessors.len()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Every animation channel targets a node that exists with a known path, and every
/// sampler's interpolation is known.
fn check_animations(name: &str, root: &gltf::json::Root) -> Result<(), GltfError> {
    // gltf-json's validation does not look inside animation channels; the crate unwraps them.
    use gltf::json::validation::Checked;
    for (ai, a) in root.animations.iter().enumerate() {
        for (ci, c) in a.channels.iter().enumerate() {
            if c.target.node.value() >= root.nodes.len() {
                return Err(GltfError::new(
                    name,
                    format!("/animations/{ai}/channels/{ci}/target/node"),
                    format!(
                        "node {} does not exist ({} nodes)",
                        c.target.node.value(),
                        root.nodes.len()
                    ),
                ));
            }
            if matches!(c.target.path, Checked::Invalid) {
                return Err(GltfError::new(
                    name,
                    format!("/animations/{ai}/channels/{ci}/target/path"),
                    "expected translation, rotation, scale or weights",
                ));
            }
        }
        for (si, s) in a.samplers.iter().enumerate() {
            if matches!(s.interpolation, Checked::Invalid) {
                return Err(GltfError::new(
                    name,
                    format!("/animations/{ai}/samplers/{si}/interpolation"),
                    "expected LINEAR, STEP or CUBICSPLINE",
                ));
            }
        }
    }
    Ok(())
}

/// Every image has a uri or a bufferView, and a mimeType with the bufferView.
fn check_images(name: &str, root: &gltf::json::Root) -> Result<(), GltfError> {
    // The gltf crate unwraps an image's uri, or its mimeType next to a bufferView.
    for (i, img) in root.images.iter().enumerate() {
        match (&img.buffer_view, &img.uri, &img.mime_type) {
            (Some(_), _, None) => {
                return Err(GltfError::new(
                    name,
                    format!("/images/{i}/mimeType"),
                    "required when the image is in a bufferView",
                ));
            }
            (None, None, _) => {
                return Err(GltfError::new(
                    name,
                    format!("/images/{i}"),
                    "expected a uri or a bufferView",
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// Parses and validates glTF JSON or GLB bytes (`name` is used in errors).
pub(super) fn parse(name: &str, bytes: &[u8]) -> Result<gltf::Gltf, GltfError> {
    // A UTF-8 byte-order mark before the JSON (Windows editors write one) is not JSON.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    check_magic(name, bytes)?;
    check_glb_length(name, bytes)?;
    let unchecked =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| parse_error(name, e))?;
    // gltf-json's validation indexes `accessors[POSITION]` unchecked: check it first.
    let root = unchecked.document.into_json();
    check_version(name, &root)?;
    check_attributes(name, &root)?;
    check_animations(name, &root)?;
    check_images(name, &root)?;
    let document = gltf::Document::from_json(root).map_err(|e| parse_error(name, e))?;
    Ok(gltf::Gltf {
        document,
        blob: unchecked.blob,
    })
}
