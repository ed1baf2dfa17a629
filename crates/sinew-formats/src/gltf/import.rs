//! glTF / GLB import into a [`Model`].

use std::path::Path;

use gltf::animation::Interpolation as GInterp;
use sinew::{Handedness, Interpolation, Model};

use super::accessor::Buffers;
use super::animation::read_clips;
use super::materials::{default_material, read_images, read_materials};
use super::mesh::{MeshContext, read_meshes};
use super::nodes::{read_skeleton, read_skins};
use super::parse::{decode_data_uri, read_uri};
use super::{GltfError, GltfErrorKind};

/// Most vertices one imported model may place, counting a mesh once per node that uses it:
/// the arrays are shared, but each placement is skinned and drawn on its own.
pub const MAX_MODEL_VERTICES: usize = 1 << 25;

/// Reads a `.gltf` or `.glb` file; external buffers and images resolve beside it.
pub fn read_gltf_file(path: &Path) -> Result<Model, GltfError> {
    let name = path.display().to_string();
    let bytes = crate::file::read_regular(path, crate::file::MAX_MODEL_BYTES)
        .map_err(|e| GltfError::of(&name, "", GltfErrorKind::Io(e.into())))?;
    read_gltf(&name, &bytes, path.parent())
}

pub(crate) fn convert_interp(i: GInterp) -> Interpolation {
    match i {
        GInterp::Linear => Interpolation::Linear,
        GInterp::Step => Interpolation::Step,
        GInterp::CubicSpline => Interpolation::CubicSpline,
    }
}

/// Reads glTF JSON or GLB bytes (`name` is used in errors; `base` resolves external files).
pub fn read_gltf(name: &str, bytes: &[u8], base: Option<&Path>) -> Result<Model, GltfError> {
    let gltf = super::parse::parse(name, bytes)?;
    let doc = &gltf.document;
    let mut warnings = Vec::new();
    let buffers = read_buffers(name, &gltf, base)?;
    let buf = Buffers {
        file: name,
        data: &buffers,
    };
    let (skeleton, remap, bone_nodes) = read_skeleton(name, doc)?;
    let skins = read_skins(name, doc, &buf, &remap)?;
    let (images, image_names) = read_images(name, doc, &buffers, base, &mut warnings)?;
    let mut materials = read_materials(doc, &image_names);
    let context = MeshContext {
        name,
        buf: &buf,
        remap: &remap,
        skins: &skins,
        default_material: materials.len(),
    };
    let (meshes, needs_default) = read_meshes(&context, doc, &mut warnings)?;
    if needs_default {
        materials.push(default_material());
    }
    let clips = read_clips(doc, &buf, name, &remap, skeleton.len())?;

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
        // glTF's unit is the metre (glTF 2.0, 3.4).
        unit_meters: Some(1.0),
        asset: sinew::Asset {
            copyright: doc.as_json().asset.copyright.clone(),
            extras: doc
                .as_json()
                .asset
                .extras
                .as_ref()
                .map(|e| e.get().to_string()),
        },
    };
    model
        .validate()
        .map_err(|e| GltfError::of(name, "", GltfErrorKind::Model(Box::new(e))))?;
    Ok(model)
}

/// The data of every buffer: the GLB binary chunk, base64 data URIs or files beside the
/// model (inside its folder only), each padded to a multiple of 4 bytes.
fn read_buffers(
    name: &str,
    gltf: &gltf::Gltf,
    base: Option<&Path>,
) -> Result<Vec<gltf::buffer::Data>, GltfError> {
    let doc = &gltf.document;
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
                .map_err(|kind| {
                    let why =
                        |e: &dyn std::fmt::Display| format!("cannot read buffer file '{uri}': {e}");
                    let kind = match kind {
                        GltfErrorKind::Io(e) => GltfErrorKind::Io(crate::file::IoFailure(
                            std::sync::Arc::new(std::io::Error::new(e.kind(), why(&e))),
                        )),
                        GltfErrorKind::Outside(e) => GltfErrorKind::Outside(why(&e)),
                        other => GltfErrorKind::Unsupported(why(&other)),
                    };
                    GltfError::of(name, format!("{path}/uri"), kind)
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
    Ok(buffers)
}
