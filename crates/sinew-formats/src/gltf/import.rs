//! glTF / GLB import into a [`Model`].

use std::path::Path;

use base64::Engine as _;
use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::animation::{Interpolation as GInterp, Property};
use sinew::skeleton::SkeletonBuilder;
use sinew::{
    Channel, Clip, Handedness, Image, Interpolation, Material, Mesh, Model, Skin, Subset, Track,
    Transform,
};

use super::GltfError;
use super::accessor::Buffers;

/// Most vertices one imported model may hold, over all the nodes its meshes are placed at.
pub const MAX_MODEL_VERTICES: usize = 1 << 24;

/// One JOINTS_n/WEIGHTS_n pair: four joint indices and four weights per vertex.
type InfluenceSet = (Vec<[u16; 4]>, Vec<[f32; 4]>);

/// Reads a `.gltf` or `.glb` file; external buffers and images resolve beside it.
pub fn read_gltf_file(path: &Path) -> Result<Model, GltfError> {
    let name = path.display().to_string();
    let bytes = crate::file::read_regular(path, crate::file::MAX_MODEL_BYTES)
        .map_err(|e| GltfError::new(&name, "", e.to_string()))?;
    read_gltf(&name, &bytes, path.parent())
}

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
        gltf::Error::Deserialize(j) => GltfError::new(
            file,
            format!("JSON line {}, column {}", j.line(), j.column()),
            format!("invalid JSON: {j}"),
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
            GltfError::new(file, at, format!("invalid GLB: {what}"))
        }
        other => GltfError::new(file, "", other.to_string()),
    }
}

fn decode_data_uri(uri: &str) -> Option<Vec<u8>> {
    let rest = uri.strip_prefix("data:")?;
    let (_, data) = rest.split_once(";base64,")?;
    base64::engine::general_purpose::STANDARD.decode(data).ok()
}

/// A relative URI (percent-decoded) resolved inside the model's folder, read from a regular
/// file, at most `limit` bytes (`exact`: refuse a longer file; else read its first `limit`).
fn read_uri(base: Option<&Path>, uri: &str, limit: u64, exact: bool) -> Result<Vec<u8>, String> {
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
        return Err(format!(
            "'{uri}' is not a relative file reference (only files inside the model's folder are read)"
        ));
    }
    let Some(base) = base else {
        return Err("the model was read from memory, with no folder to resolve it against".into());
    };
    let path = crate::file::resolve_inside(base, &rel).map_err(|e| e.to_string())?;
    let read = if exact {
        crate::file::read_regular(&path, limit)
    } else {
        crate::file::read_regular_prefix(&path, limit)
    };
    read.map_err(|e| e.to_string())
}

fn convert_interp(i: GInterp) -> Interpolation {
    match i {
        GInterp::Linear => Interpolation::Linear,
        GInterp::Step => Interpolation::Step,
        GInterp::CubicSpline => Interpolation::CubicSpline,
    }
}

/// Reads glTF JSON or GLB bytes (`name` is used in errors; `base` resolves external files).
pub fn read_gltf(name: &str, bytes: &[u8], base: Option<&Path>) -> Result<Model, GltfError> {
    // A UTF-8 byte-order mark before the JSON (Windows editors write one) is not JSON.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    if !bytes.starts_with(b"glTF") && first != Some(&b'{') {
        let found = if bytes.is_empty() {
            "an empty file".to_string()
        } else {
            format!("{:02x?}", &bytes[..bytes.len().min(4)])
        };
        return Err(GltfError::new(
            name,
            "byte 0",
            format!("expected glTF JSON ('{{') or a GLB file (magic 'glTF'), found {found}"),
        ));
    }
    // The gltf crate subtracts the 12-byte header from the declared length unchecked.
    if bytes.starts_with(b"glTF") && bytes.len() >= 12 {
        let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if length < 20 {
            return Err(GltfError::new(
                name,
                "GLB header, byte 8",
                format!(
                    "invalid GLB: declares {length} bytes, less than its 12-byte header and the 8-byte header of the JSON chunk"
                ),
            ));
        }
        if length as usize != bytes.len() {
            return Err(GltfError::new(
                name,
                "GLB header, byte 8",
                format!(
                    "invalid GLB: the header declares {length} bytes, the file has {}",
                    bytes.len()
                ),
            ));
        }
    }
    let unchecked =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| parse_error(name, e))?;
    // gltf-json's validation indexes `accessors[POSITION]` unchecked: check it first.
    let root = unchecked.document.into_json();
    if !root.asset.version.starts_with("2.") {
        return Err(GltfError::new(
            name,
            "/asset/version",
            format!("expected glTF version 2.x, found '{}'", root.asset.version),
        ));
    }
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
    let document = gltf::Document::from_json(root).map_err(|e| parse_error(name, e))?;
    let gltf = gltf::Gltf {
        document,
        blob: unchecked.blob,
    };
    let doc = &gltf.document;
    let mut warnings = Vec::new();

    // Buffers: GLB chunk, data URIs or files beside the model.
    let mut blob = gltf.blob.clone();
    let mut buffers = Vec::new();
    for b in doc.buffers() {
        let path = format!("/buffers/{}", b.index());
        let mut data = match b.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                GltfError::new(
                    name,
                    &path,
                    "refers to the GLB binary chunk, which is missing",
                )
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => decode_data_uri(uri)
                .ok_or_else(|| {
                    GltfError::new(name, format!("{path}/uri"), "expected a base64 data URI")
                })?,
            gltf::buffer::Source::Uri(uri) => read_uri(base, uri, b.length() as u64, false)
                .map_err(|e| {
                    GltfError::new(
                        name,
                        format!("{path}/uri"),
                        format!("cannot read buffer file '{uri}': {e}"),
                    )
                })?,
        };
        if data.len() < b.length() {
            return Err(GltfError::new(
                name,
                format!("{path}/byteLength"),
                format!("expected {} bytes, the data has {}", b.length(), data.len()),
            ));
        }
        while !data.len().is_multiple_of(4) {
            data.push(0);
        }
        buffers.push(gltf::buffer::Data(data));
    }
    let buf = Buffers {
        file: name,
        data: &buffers,
    };

    // Nodes → skeleton (every node; parents first).
    let n_nodes = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; n_nodes];
    for n in doc.nodes() {
        for c in n.children() {
            if c.index() == n.index() {
                return Err(GltfError::new(
                    name,
                    format!("/nodes/{}/children", n.index()),
                    "a node cannot be its own child (cyclic node graph)",
                ));
            }
            if let Some(p) = parent[c.index()] {
                return Err(GltfError::new(
                    name,
                    format!("/nodes/{}/children", n.index()),
                    format!(
                        "node {} already has parent {p}: the node graph must be a forest",
                        c.index()
                    ),
                ));
            }
            parent[c.index()] = Some(n.index());
        }
    }
    let mut builder = SkeletonBuilder::new();
    for n in doc.nodes() {
        let (t, r, s) = n.transform().decomposed();
        let rest = Transform {
            translation: Vec3::from(t),
            rotation: Quat::from_array(r),
            scale: Vec3::from(s),
        };
        if !rest.is_finite() {
            return Err(GltfError::new(
                name,
                format!("/nodes/{}", n.index()),
                "transform is not finite",
            ));
        }
        builder.add(
            n.name()
                .map_or_else(|| format!("node{}", n.index()), str::to_string),
            parent[n.index()],
            rest,
        );
    }
    let (skeleton, remap) = builder.build().map_err(|e| {
        let at = match &e {
            sinew::SkeletonError::Cycle { bone, .. } => format!("/nodes/{bone}"),
            _ => "/nodes".into(),
        };
        GltfError::new(name, at, format!("cyclic node graph: {e}"))
    })?;
    let mut bone_nodes = vec![0; n_nodes];
    for (old, new) in remap.iter().enumerate() {
        bone_nodes[*new] = old;
    }

    // Skins.
    let mut skins = Vec::new();
    for s in doc.skins() {
        let joints: Vec<usize> = s.joints().map(|j| remap[j.index()]).collect();
        let inverse_binds = match s.inverse_bind_matrices() {
            Some(a) => {
                let m = buf.mat4s(&a)?;
                if m.len() < joints.len() {
                    return Err(GltfError::new(
                        name,
                        format!("/skins/{}/inverseBindMatrices", s.index()),
                        format!("{} matrices for {} joints", m.len(), joints.len()),
                    ));
                }
                m[..joints.len()].to_vec()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if joints.len() > u16::MAX as usize {
            return Err(GltfError::new(
                name,
                format!("/skins/{}/joints", s.index()),
                "more than 65535 joints",
            ));
        }
        skins.push(Skin {
            name: s
                .name()
                .map_or_else(|| format!("skin{}", s.index()), str::to_string),
            joints,
            inverse_binds,
        });
    }

    // Images (encoded bytes) and materials.
    let mut images = Vec::new();
    let mut image_names = Vec::new();
    for img in doc.images() {
        let path = format!("/images/{}", img.index());
        let (label, mime, bytes) = match img.source() {
            gltf::image::Source::View { view, mime_type } => {
                let b = buffers
                    .get(view.buffer().index())
                    .map(|d| &d.0[..])
                    .unwrap_or(&[]);
                let end = view
                    .offset()
                    .checked_add(view.length())
                    .filter(|e| *e <= b.len());
                let Some(end) = end else {
                    return Err(GltfError::new(
                        name,
                        format!("/bufferViews/{}", view.index()),
                        "image bytes lie outside the buffer",
                    ));
                };
                (
                    None,
                    mime_type.to_string(),
                    Some(b[view.offset()..end].to_vec()),
                )
            }
            gltf::image::Source::Uri { uri, mime_type } => {
                let bytes = if uri.starts_with("data:") {
                    Some(decode_data_uri(uri).ok_or_else(|| {
                        GltfError::new(name, format!("{path}/uri"), "expected a base64 data URI")
                    })?)
                } else {
                    match read_uri(base, uri, crate::file::MAX_IMAGE_FILE_BYTES, true) {
                        Ok(b) => Some(b),
                        Err(e) => {
                            warnings.push(format!("{path}: image file '{uri}' cannot be read ({e}); materials fall back to their colours"));
                            None
                        }
                    }
                };
                let mime = mime_type.map(str::to_string).unwrap_or_else(|| {
                    if uri.to_ascii_lowercase().ends_with(".png") {
                        "image/png".into()
                    } else {
                        "image/jpeg".into()
                    }
                });
                (
                    if uri.starts_with("data:") {
                        None
                    } else {
                        Some(uri.to_string())
                    },
                    mime,
                    bytes,
                )
            }
        };
        let ext = if mime == "image/png" { "png" } else { "jpg" };
        let label = label.unwrap_or_else(|| {
            format!(
                "{}.{ext}",
                img.name().map_or_else(
                    || format!("image{}", img.index()),
                    |n| n.replace(char::is_whitespace, "_")
                )
            )
        });
        image_names.push(label.clone());
        if let Some(bytes) = bytes {
            images.push(Image {
                name: label,
                mime,
                bytes,
            });
        }
    }
    let tex_name = |t: gltf::texture::Texture| image_names.get(t.source().index()).cloned();
    let mut materials: Vec<Material> = doc
        .materials()
        .map(|m| {
            let pbr = m.pbr_metallic_roughness();
            let (alpha_clip, alpha_blend) = match m.alpha_mode() {
                gltf::material::AlphaMode::Opaque => (false, false),
                gltf::material::AlphaMode::Mask => (true, false),
                gltf::material::AlphaMode::Blend => (false, true),
            };
            Material {
                name: m.name().map_or_else(
                    || format!("material{}", m.index().unwrap_or(0)),
                    str::to_string,
                ),
                diffuse: Vec4::from(pbr.base_color_factor()),
                fresnel_r0: Vec3::splat(0.04),
                roughness: pbr.roughness_factor(),
                metallic: pbr.metallic_factor(),
                alpha_clip,
                alpha_blend,
                alpha_cutoff: m.alpha_cutoff().unwrap_or(0.5),
                double_sided: m.double_sided(),
                kind: "gltf".into(),
                diffuse_map: pbr.base_color_texture().and_then(|t| tex_name(t.texture())),
                normal_map: m.normal_texture().and_then(|t| tex_name(t.texture())),
                metallic_roughness_map: pbr
                    .metallic_roughness_texture()
                    .and_then(|t| tex_name(t.texture())),
            }
        })
        .collect();
    let default_material = materials.len();
    let mut need_default = false;

    // Meshes: one per triangle primitive of each mesh node.
    let mut meshes = Vec::new();
    // Each node that uses a mesh gets its own copy of the vertices (meshes are not instanced
    // yet): the sum is bounded before anything is decoded, so a small file naming one mesh
    // from thousands of nodes cannot make the importer allocate without limit.
    let mut total_vertices = 0usize;
    for node in doc.nodes() {
        let Some(gmesh) = node.mesh() else { continue };
        for prim in gmesh.primitives() {
            let count = prim
                .get(&gltf::Semantic::Positions)
                .map_or(0, |a| a.count());
            total_vertices = total_vertices.saturating_add(count);
            if total_vertices > MAX_MODEL_VERTICES {
                return Err(GltfError::new(
                    name,
                    format!("/nodes/{}/mesh", node.index()),
                    format!(
                        "the meshes placed at the nodes up to this one hold {total_vertices} vertices, more than the {MAX_MODEL_VERTICES} one model may have (a mesh used by many nodes counts once per node)"
                    ),
                ));
            }
        }
    }
    for node in doc.nodes() {
        let Some(gmesh) = node.mesh() else { continue };
        let skin = node.skin().map(|s| s.index());
        for prim in gmesh.primitives() {
            let ppath = format!("/meshes/{}/primitives/{}", gmesh.index(), prim.index());
            if prim.mode() != gltf::mesh::Mode::Triangles {
                warnings.push(format!(
                    "{ppath}: mode {:?} skipped (only triangles are drawn)",
                    prim.mode()
                ));
                continue;
            }
            if prim.morph_targets().len() > 0 {
                warnings.push(format!(
                    "{ppath}: {} morph targets ignored (morph targets are not supported yet)",
                    prim.morph_targets().len()
                ));
            }
            let attr = |s: gltf::Semantic| prim.get(&s);
            let Some(pos) = attr(gltf::Semantic::Positions) else {
                return Err(GltfError::new(
                    name,
                    format!("{ppath}/attributes"),
                    "expected a POSITION attribute",
                ));
            };
            let positions: Vec<Vec3> = buf.floats::<3>(&pos)?.into_iter().map(Vec3::from).collect();
            let n = positions.len();
            let check = |what: &str, len: usize| {
                if len == n {
                    Ok(())
                } else {
                    Err(GltfError::new(
                        name,
                        format!("{ppath}/attributes/{what}"),
                        format!("{len} elements, POSITION has {n}"),
                    ))
                }
            };
            let normals: Vec<Vec3> = match attr(gltf::Semantic::Normals) {
                Some(a) => buf.floats::<3>(&a)?.into_iter().map(Vec3::from).collect(),
                None => Vec::new(),
            };
            if !normals.is_empty() {
                check("NORMAL", normals.len())?;
            }
            let tangents: Vec<Vec4> = match attr(gltf::Semantic::Tangents) {
                Some(a) => buf.floats::<4>(&a)?.into_iter().map(Vec4::from).collect(),
                None => Vec::new(),
            };
            if !tangents.is_empty() {
                check("TANGENT", tangents.len())?;
            }
            let uvs: Vec<Vec2> = match attr(gltf::Semantic::TexCoords(0)) {
                Some(a) => buf.floats::<2>(&a)?.into_iter().map(Vec2::from).collect(),
                None => Vec::new(),
            };
            if !uvs.is_empty() {
                check("TEXCOORD_0", uvs.len())?;
            }
            let mut sets: Vec<InfluenceSet> = Vec::new();
            for set in 0..2 {
                let (Some(j), Some(w)) = (
                    attr(gltf::Semantic::Joints(set)),
                    attr(gltf::Semantic::Weights(set)),
                ) else {
                    break;
                };
                let Some(skin_index) = skin else { break };
                let count = skins[skin_index].joints.len();
                let jpath = format!("{ppath}/attributes/JOINTS_{set}");
                let joints = buf.uints::<4>(&j)?;
                check(&format!("JOINTS_{set}"), joints.len())?;
                let weights = buf.floats::<4>(&w)?;
                check(&format!("WEIGHTS_{set}"), weights.len())?;
                for (v, wv) in weights.iter().enumerate() {
                    let sum: f32 = wv.iter().sum();
                    if wv.iter().any(|x| *x < 0.0) || !sum.is_finite() {
                        return Err(GltfError::new(
                            name,
                            format!("{ppath}/attributes/WEIGHTS_{set}"),
                            format!(
                                "vertex {v}: expected weights >= 0 with a finite sum, found {wv:?}"
                            ),
                        ));
                    }
                }
                let mut js = Vec::with_capacity(n);
                for (v, jv) in joints.iter().enumerate() {
                    if let Some(bad) = jv.iter().find(|x| **x as usize >= count) {
                        return Err(GltfError::new(
                            name,
                            &jpath,
                            format!(
                                "vertex {v}: joint index {bad} >= the skin's joint count {count}"
                            ),
                        ));
                    }
                    js.push(jv.map(|x| x as u16));
                }
                sets.push((js, weights));
            }
            if skin.is_none() && attr(gltf::Semantic::Joints(0)).is_some() {
                warnings.push(format!(
                    "{ppath}: has JOINTS_0 but node {} has no skin; drawn rigid",
                    node.index()
                ));
            }
            if attr(gltf::Semantic::Joints(2)).is_some() {
                warnings.push(format!(
                    "{ppath}: influences past JOINTS_1 (more than 8) ignored"
                ));
            }
            let indices: Vec<u32> = match prim.indices() {
                Some(a) => {
                    let v: Vec<u32> = buf.uints::<1>(&a)?.into_iter().map(|x| x[0]).collect();
                    if let Some(bad) = v.iter().find(|i| **i as usize >= n) {
                        return Err(GltfError::new(
                            name,
                            format!("/accessors/{}", a.index()),
                            format!("index {bad} >= vertex count {n} ({ppath})"),
                        ));
                    }
                    v
                }
                None => (0..n as u32).collect(),
            };
            if !indices.len().is_multiple_of(3) {
                return Err(GltfError::new(
                    name,
                    format!("{ppath}/indices"),
                    format!(
                        "{} indices is not a whole number of triangles",
                        indices.len()
                    ),
                ));
            }
            let material = match prim.material().index() {
                Some(m) => m,
                None => {
                    need_default = true;
                    default_material
                }
            };
            let mut sets = sets.into_iter();
            let (joints, weights) = sets.next().unwrap_or_default();
            let (extra_joints, extra_weights) = sets.next().unwrap_or_default();
            let skinned = !joints.is_empty();
            meshes.push(Mesh {
                name: format!(
                    "{}#{}",
                    gmesh
                        .name()
                        .map_or_else(|| format!("mesh{}", gmesh.index()), str::to_string),
                    prim.index()
                ),
                skin: if skinned { skin } else { None },
                subsets: vec![Subset {
                    id: 0,
                    vertex_start: 0,
                    vertex_count: n as u32,
                    face_start: 0,
                    face_count: (indices.len() / 3) as u32,
                    material,
                }],
                positions,
                normals,
                tangents,
                uvs,
                joints,
                weights,
                extra_joints,
                extra_weights,
                node: Some(remap[node.index()]),
                source: Some([node.index(), gmesh.index(), prim.index()]),
                indices,
            });
        }
    }
    if need_default {
        materials.push(Material {
            name: "default".into(),
            kind: "gltf".into(),
            fresnel_r0: Vec3::splat(0.04),
            ..Material::default()
        });
    }

    // Animations.
    let bones = skeleton.len();
    let mut clips = Vec::new();
    for anim in doc.animations() {
        let apath = format!("/animations/{}", anim.index());
        let mut tracks = vec![Track::default(); bones];
        let mut morph = 0;
        for ch in anim.channels() {
            let s = ch.sampler();
            let spath = format!("{apath}/samplers/{}", s.index());
            let bone = remap[ch.target().node().index()];
            let times: Vec<f32> = buf
                .floats::<1>(&s.input())?
                .into_iter()
                .map(|x| x[0])
                .collect();
            for i in 1..times.len() {
                if times[i] <= times[i - 1] {
                    return Err(GltfError::new(
                        name,
                        format!("{spath}/input"),
                        format!(
                            "key {i}: time {} is not after {} (key times must increase)",
                            times[i],
                            times[i - 1]
                        ),
                    ));
                }
            }
            let interpolation = convert_interp(s.interpolation());
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            let out = s.output();
            let expect = |len: usize| {
                if len == per_key * times.len() {
                    Ok(())
                } else {
                    Err(GltfError::new(
                        name,
                        format!("{spath}/output"),
                        format!(
                            "{len} values for {} keys (expected {})",
                            times.len(),
                            per_key * times.len()
                        ),
                    ))
                }
            };
            let track = &mut tracks[bone];
            match ch.target().property() {
                Property::Translation | Property::Scale => {
                    let values: Vec<Vec3> =
                        buf.floats::<3>(&out)?.into_iter().map(Vec3::from).collect();
                    expect(values.len())?;
                    let c = Channel {
                        interpolation,
                        times,
                        values,
                    };
                    if ch.target().property() == Property::Translation {
                        track.translation = c
                    } else {
                        track.scale = c
                    }
                }
                Property::Rotation => {
                    let values: Vec<Quat> = buf
                        .floats::<4>(&out)?
                        .into_iter()
                        .map(Quat::from_array)
                        .collect();
                    expect(values.len())?;
                    track.rotation = Channel {
                        interpolation,
                        times,
                        values,
                    };
                }
                Property::MorphTargetWeights => morph += 1,
            }
        }
        let clip_name = anim
            .name()
            .map_or_else(|| format!("animation{}", anim.index()), str::to_string);
        if morph > 0 {
            warnings.push(format!("{apath} ('{clip_name}'): {morph} morph-target weight channels skipped (morph targets are not supported yet)"));
        }
        clips.push(Clip {
            name: clip_name,
            tracks,
        });
    }

    let model = Model {
        handedness: Handedness::Right,
        skeleton,
        skins,
        meshes,
        materials,
        clips,
        images,
        bone_nodes,
        warnings,
    };
    model
        .validate()
        .map_err(|e| GltfError::new(name, "", e.to_string()))?;
    Ok(model)
}
