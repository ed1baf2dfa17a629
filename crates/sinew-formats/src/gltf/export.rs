//! Export a right-handed [`Model`] as a self-contained `.glb` (buffers and images embedded).

use std::path::Path;

use serde_json::{Value, json};
use sinew::{Handedness, Interpolation, Model};

use super::{GltfError, GltfErrorKind};

mod animation;
mod mesh;
mod scene;

use animation::animations;
use mesh::Written;
use scene::Scene;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;

#[derive(Default)]
struct Out {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Out {
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// A float accessor of `N`-component elements, with min/max when `bounds`.
    fn floats<const N: usize>(
        &mut self,
        data: &[[f32; N]],
        kind: &str,
        target: Option<u32>,
        bounds: bool,
    ) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        let view = self.view(&bytes, target);
        let mut a =
            json!({"bufferView": view, "componentType": FLOAT, "count": data.len(), "type": kind});
        if bounds && !data.is_empty() {
            let mut lo = [f32::MAX; N];
            let mut hi = [f32::MIN; N];
            for e in data {
                for k in 0..N {
                    lo[k] = lo[k].min(e[k]);
                    hi[k] = hi[k].max(e[k]);
                }
            }
            a["min"] = json!(lo.to_vec());
            a["max"] = json!(hi.to_vec());
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn u16x4(&mut self, data: &[[u16; 4]]) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(ARRAY_BUFFER));
        self.accessors.push(json!({"bufferView": view, "componentType": UNSIGNED_SHORT, "count": data.len(), "type": "VEC4"}));
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessors.push(json!({"bufferView": view, "componentType": UNSIGNED_INT, "count": data.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

fn interp_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Linear => "LINEAR",
        Interpolation::Step => "STEP",
        Interpolation::CubicSpline => "CUBICSPLINE",
    }
}

/// A writer's error (the writer has no file name yet).
fn writer_error(kind: GltfErrorKind) -> GltfError {
    GltfError::of("<glb writer>", "", kind)
}

/// The embedded images and the textures that sample them, as materials refer to them.
#[derive(Default)]
struct Textures {
    images: Vec<Value>,
    textures: Vec<Value>,
}

impl Textures {
    /// The texture index of the embedded image `name` names, its bytes written on first use;
    /// `None` for no name, or (with a warning) a name that is only a file name.
    fn texture_of(
        &mut self,
        model: &Model,
        name: &Option<String>,
        o: &mut Out,
        warnings: &mut Vec<String>,
    ) -> Option<usize> {
        let name = name.as_ref()?;
        let Some(img) = model.images.iter().find(|i| &i.name == name) else {
            warnings.push(format!(
                "texture '{name}' is a file name, not an embedded image: not written to the GLB"
            ));
            return None;
        };
        let view = o.view(&img.bytes, None);
        self.images
            .push(json!({"name": img.name, "bufferView": view, "mimeType": img.mime}));
        self.textures
            .push(json!({"source": self.images.len() - 1, "sampler": 0}));
        Some(self.textures.len() - 1)
    }
}

/// The model's materials as glTF PBR materials, their maps' images written to `o`.
fn materials(
    model: &Model,
    o: &mut Out,
    tex: &mut Textures,
    warnings: &mut Vec<String>,
) -> Vec<Value> {
    let mut materials = Vec::new();
    for m in &model.materials {
        let mut pbr = json!({"baseColorFactor": m.diffuse.to_array(), "metallicFactor": m.metallic, "roughnessFactor": m.roughness});
        if let Some(t) = tex.texture_of(model, &m.diffuse_map, o, warnings) {
            pbr["baseColorTexture"] = json!({"index": t});
        }
        if let Some(t) = tex.texture_of(model, &m.metallic_roughness_map, o, warnings) {
            pbr["metallicRoughnessTexture"] = json!({"index": t});
        }
        let mut mat =
            json!({"name": m.name, "pbrMetallicRoughness": pbr, "doubleSided": m.double_sided});
        if let Some(t) = tex.texture_of(model, &m.normal_map, o, warnings) {
            mat["normalTexture"] = json!({"index": t});
        }
        if m.alpha_clip {
            mat["alphaMode"] = json!("MASK");
            mat["alphaCutoff"] = json!(m.alpha_cutoff);
        } else if m.alpha_blend {
            mat["alphaMode"] = json!("BLEND");
        }
        materials.push(mat);
    }
    materials
}

/// The model's skins, their inverse bind matrices written to `o`.
fn skins(model: &Model, o: &mut Out, warnings: &mut Vec<String>) -> Vec<Value> {
    model
        .skins
        .iter()
        .map(|sk| {
            let ibm: Vec<[f32; 16]> = sk.inverse_binds.iter().map(affine_columns).collect();
            let off = sk
                .inverse_binds
                .iter()
                .filter(|m| (m.row(3) - glam::Vec4::W).abs().max_element() > 1e-4)
                .count();
            if off > 0 {
                warnings.push(format!(
                    "skin '{}': {off} inverse bind matrices with a last row other than 0 0 0 1 written with it (glTF's are affine)",
                    sk.name
                ));
            }
            let a = o.floats(&ibm, "MAT4", None, false);
            json!({"name": sk.name, "joints": sk.joints, "inverseBindMatrices": a})
        })
        .collect()
}

/// `m`'s columns with the last row exactly 0 0 0 1, as glTF requires of inverse bind
/// matrices (a float product leaves 0.99999994 there).
fn affine_columns(m: &glam::Mat4) -> [f32; 16] {
    let mut c = m.to_cols_array();
    c[3] = 0.0;
    c[7] = 0.0;
    c[11] = 0.0;
    c[15] = 1.0;
    c
}

/// Writes each mesh's primitives to `o` and places them in `scene` (meshes without
/// triangles are left out, with a warning).
fn write_meshes(
    model: &Model,
    o: &mut Out,
    scene: &mut Scene,
    materials: usize,
    warnings: &mut Vec<String>,
) {
    let mut written = Written::default();
    for m in &model.meshes {
        if m.vertex_count() == 0 || m.triangle_count() == 0 {
            warnings.push(format!(
                "mesh '{}' has no triangles: not written (glTF accessors hold at least one element)",
                m.name
            ));
            continue;
        }
        let prims = written.primitives(o, m, materials, warnings);
        if prims.is_empty() {
            continue;
        }
        scene.place(m, prims);
    }
}

/// Writes `model` as GLB bytes. Bone k becomes node k; each mesh becomes a primitive of the
/// node it is placed at (a new root node for model-space meshes, as M3D's); texture names
/// that match an embedded image embed it. `warnings` receives what could not be written
/// (textures that are only file names, clips without keys).
pub fn write_glb(model: &Model, warnings: &mut crate::Notes) -> Result<Vec<u8>, GltfError> {
    model
        .validate()
        .map_err(|e| writer_error(GltfErrorKind::Model(Box::new(e))))?;
    if model.handedness != Handedness::Right {
        return Err(writer_error(GltfErrorKind::Unsupported("glTF is right-handed: convert the model first (sinew_formats::convert::to_right_handed)".into())));
    }
    let mut o = Out::default();
    let mut scene = Scene::of_skeleton(&model.skeleton);
    let mut tex = Textures::default();
    let materials = materials(model, &mut o, &mut tex, warnings);
    let skins = skins(model, &mut o, warnings);
    // Meshes, grouped by the node they are placed at (model-space meshes on a new root).
    write_meshes(model, &mut o, &mut scene, materials.len(), warnings);
    scene.join_roots(&model.skeleton, &model.skins);

    let animations = animations(model, &mut o, warnings);
    let (nodes, roots, meshes) = scene.finish();

    while !o.bin.len().is_multiple_of(4) {
        o.bin.push(0);
    }
    let mut root = json!({
        "asset": {"version": "2.0", "generator": concat!("sinew ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"nodes": roots}],
        "nodes": nodes,
        "buffers": [{"byteLength": o.bin.len()}],
        "bufferViews": o.views,
        "accessors": o.accessors,
    });
    let put = |root: &mut Value, key: &str, v: Vec<Value>| {
        if !v.is_empty() {
            root[key] = Value::Array(v);
        }
    };
    if let Some(c) = &model.asset.copyright {
        root["asset"]["copyright"] = Value::String(c.clone());
    }
    if let Some(e) = &model.asset.extras {
        // Kept as it came; text that is not JSON (written by hand into the model) as a string.
        root["asset"]["extras"] =
            serde_json::from_str(e).unwrap_or_else(|_| Value::String(e.clone()));
    }
    put(&mut root, "meshes", meshes);
    put(&mut root, "skins", skins);
    put(&mut root, "materials", materials);
    put(&mut root, "animations", animations);
    if !tex.images.is_empty() {
        put(&mut root, "images", tex.images);
        put(&mut root, "textures", tex.textures);
        root["samplers"] = json!([{}]);
    }
    glb(&root, &o.bin)
}

/// The GLB container: header, the JSON chunk (padded with spaces) and the BIN chunk.
fn glb(root: &Value, bin: &[u8]) -> Result<Vec<u8>, GltfError> {
    let mut json_bytes = serde_json::to_vec(root)
        .map_err(|e| writer_error(GltfErrorKind::Invalid(e.to_string())))?;
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let total32 = u32::try_from(total).map_err(|_| {
        writer_error(GltfErrorKind::Limit(format!(
            "{total} bytes is too large for a GLB"
        )))
    })?;
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&total32.to_le_bytes());
    glb.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json_bytes);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(bin);
    Ok(glb)
}

/// Writes `model` as a `.glb` file; returns the writer's warnings.
pub fn write_glb_file(model: &Model, path: &Path) -> Result<crate::Notes, GltfError> {
    let mut warnings = Vec::new();
    let bytes = write_glb(model, &mut warnings)?;
    crate::file::write_atomic(path, &bytes)
        .map_err(|e| GltfError::of(&path.display().to_string(), "", GltfErrorKind::Io(e.into())))?;
    Ok(warnings)
}
