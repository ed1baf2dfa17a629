//! FBX materials: base colour, roughness, metalness and their textures; embedded images
//! kept in the model, external ones named by their file name (found beside the model).

use std::collections::HashMap;

use glam::{Vec3, Vec4};
use sinew::{Image, Material};

/// The model's materials, its embedded images, and the model material of each FBX
/// material (by `typed_id`).
pub(super) fn read_materials(
    scene: &ufbx::Scene,
    warnings: &mut Vec<String>,
) -> (Vec<Material>, Vec<Image>, Vec<usize>) {
    let mut images = Images::default();
    let mut materials = Vec::with_capacity(scene.materials.len());
    let mut material_of = vec![0; scene.materials.len()];
    for m in scene.materials.iter() {
        material_of[m.element.typed_id as usize] = materials.len();
        materials.push(material(m, &mut images, warnings));
    }
    (materials, images.list, material_of)
}

/// The material of faces that name none.
pub(super) fn default_material() -> Material {
    Material {
        name: "default".into(),
        kind: "fbx".into(),
        fresnel_r0: Vec3::splat(0.04),
        ..Material::default()
    }
}

fn material(m: &ufbx::Material, images: &mut Images, warnings: &mut Vec<String>) -> Material {
    let pbr = &m.pbr;
    let base = pbr.base_color.value_vec4;
    let factor = if pbr.base_factor.has_value {
        pbr.base_factor.value_vec4.x
    } else {
        1.0
    };
    let opacity = if pbr.opacity.has_value {
        pbr.opacity.value_vec4.x
    } else {
        1.0
    };
    let diffuse = Vec4::new(
        (base.x * factor) as f32,
        (base.y * factor) as f32,
        (base.z * factor) as f32,
        opacity.clamp(0.0, 1.0) as f32,
    );
    let roughness = if pbr.roughness.has_value {
        pbr.roughness.value_vec4.x as f32
    } else {
        0.5
    };
    let metallic = if pbr.metalness.has_value {
        pbr.metalness.value_vec4.x as f32
    } else {
        0.0
    };
    let diffuse_map = (pbr.base_color.texture.as_ref())
        .or(m.fbx.diffuse_color.texture.as_ref())
        .and_then(|t| images.name_of(t, warnings));
    let normal_map = (pbr.normal_map.texture.as_ref())
        .or(m.fbx.normal_map.texture.as_ref())
        .and_then(|t| images.name_of(t, warnings));
    Material {
        name: m.element.name.to_string(),
        diffuse,
        fresnel_r0: Vec3::splat(0.04),
        roughness: roughness.clamp(0.0, 1.0),
        metallic: metallic.clamp(0.0, 1.0),
        kind: "fbx".into(),
        diffuse_map,
        normal_map,
        alpha_blend: diffuse.w < 1.0,
        ..Material::default()
    }
}

/// Texture names handed out so far, and the embedded images among them.
#[derive(Default)]
struct Images {
    list: Vec<Image>,
    by_texture: HashMap<u32, Option<String>>,
}

impl Images {
    /// The name materials use for `texture`: an embedded image's (added to the model once),
    /// else the file it names, by its file name alone (an FBX often keeps the absolute path
    /// of the machine it was made on; the file is looked for beside the model).
    fn name_of(&mut self, texture: &ufbx::Texture, warnings: &mut Vec<String>) -> Option<String> {
        let id = texture.element.typed_id;
        if let Some(done) = self.by_texture.get(&id) {
            return done.clone();
        }
        let named = file_name(texture);
        let name = match (named, texture.content.is_empty()) {
            (Some(n), false) => {
                if !self.list.iter().any(|i| i.name == n) {
                    self.list.push(Image {
                        name: n.clone(),
                        mime: mime_of(&texture.content).into(),
                        bytes: texture.content.to_vec(),
                    });
                }
                Some(n)
            }
            (Some(n), true) => Some(n),
            (None, _) => {
                warnings.push(format!(
                    "texture '{}' names no file: its material keeps its colour",
                    texture.element.name
                ));
                None
            }
        };
        self.by_texture.insert(id, name.clone());
        name
    }
}

/// The last component of the texture's file name (either slash), or none.
fn file_name(texture: &ufbx::Texture) -> Option<String> {
    let raw: &str = if texture.relative_filename.is_empty() {
        &texture.filename
    } else {
        &texture.relative_filename
    };
    let last = raw.rsplit(['/', '\\']).next().unwrap_or("").trim();
    (!last.is_empty() && last != "." && last != "..").then(|| last.to_string())
}

/// The MIME type an embedded image's bytes start with.
fn mime_of(bytes: &[u8]) -> &'static str {
    if bytes.starts_with(b"\x89PNG") {
        "image/png"
    } else if bytes.starts_with(&[0xff, 0xd8]) {
        "image/jpeg"
    } else if bytes.starts_with(b"DDS ") {
        "image/vnd-ms.dds"
    } else {
        "application/octet-stream"
    }
}
