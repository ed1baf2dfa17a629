//! glTF images (their encoded bytes, embedded or from files beside the model) and
//! materials (metallic-roughness, alpha modes, texture maps by image name).

use std::path::Path;

use glam::{Vec3, Vec4};
use sinew::{Image, Material};

use super::GltfError;
use super::parse::{decode_data_uri, read_uri};

/// Every image's encoded bytes (an unreadable external file is a warning: its materials fall
/// back to their colours) and the name each image is known by.
pub(super) fn read_images(
    name: &str,
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    base: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Image>, Vec<String>), GltfError> {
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
    Ok((images, image_names))
}

/// Every material, its texture maps named by `image_names`.
pub(super) fn read_materials(doc: &gltf::Document, image_names: &[String]) -> Vec<Material> {
    let tex_name = |t: gltf::texture::Texture| image_names.get(t.source().index()).cloned();
    doc.materials()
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
        .collect()
}

/// The material of primitives that name none.
pub(super) fn default_material() -> Material {
    Material {
        name: "default".into(),
        kind: "gltf".into(),
        fresnel_r0: Vec3::splat(0.04),
        ..Material::default()
    }
}
