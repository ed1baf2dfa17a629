//! Export a right-handed [`Model`] as a self-contained `.glb` (buffers and images embedded).

use std::path::Path;

use serde_json::{Value, json};
use sinew::{Channel, Handedness, Interpolation, Model};

use super::{GltfError, GltfErrorKind};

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

/// Vertex attribute accessors of `m` for the vertex range `r`.
fn attributes(
    o: &mut Out,
    m: &sinew::Mesh,
    r: std::ops::Range<usize>,
) -> serde_json::Map<String, Value> {
    let mut attrs = serde_json::Map::new();
    let pos: Vec<[f32; 3]> = m.positions[r.clone()]
        .iter()
        .map(|p| p.to_array())
        .collect();
    attrs.insert(
        "POSITION".into(),
        json!(o.floats(&pos, "VEC3", Some(ARRAY_BUFFER), true)),
    );
    if !m.normals.is_empty() {
        let v: Vec<[f32; 3]> = m.normals[r.clone()].iter().map(|p| p.to_array()).collect();
        attrs.insert(
            "NORMAL".into(),
            json!(o.floats(&v, "VEC3", Some(ARRAY_BUFFER), false)),
        );
    }
    if !m.tangents.is_empty() {
        let v: Vec<[f32; 4]> = m.tangents[r.clone()].iter().map(|p| p.to_array()).collect();
        attrs.insert(
            "TANGENT".into(),
            json!(o.floats(&v, "VEC4", Some(ARRAY_BUFFER), false)),
        );
    }
    if !m.uvs.is_empty() {
        let v: Vec<[f32; 2]> = m.uvs[r.clone()].iter().map(|p| p.to_array()).collect();
        attrs.insert(
            "TEXCOORD_0".into(),
            json!(o.floats(&v, "VEC2", Some(ARRAY_BUFFER), false)),
        );
    }
    if m.skin.is_some() && m.is_skinned() {
        attrs.insert("JOINTS_0".into(), json!(o.u16x4(&m.joints[r.clone()])));
        attrs.insert(
            "WEIGHTS_0".into(),
            json!(o.floats(&m.weights[r.clone()], "VEC4", Some(ARRAY_BUFFER), false)),
        );
        if !m.extra_joints.is_empty() {
            attrs.insert(
                "JOINTS_1".into(),
                json!(o.u16x4(&m.extra_joints[r.clone()])),
            );
            attrs.insert(
                "WEIGHTS_1".into(),
                json!(o.floats(&m.extra_weights[r], "VEC4", Some(ARRAY_BUFFER), false)),
            );
        }
    }
    attrs
}

/// Morph target accessors of `m` for the vertex range `r` (POSITION with bounds, as glTF
/// requires; NORMAL and TANGENT where the target has them).
fn morph_targets(o: &mut Out, m: &sinew::Mesh, r: std::ops::Range<usize>) -> Value {
    let targets: Vec<Value> = m
        .morph_targets
        .iter()
        .map(|t| {
            let mut a = serde_json::Map::new();
            let vecs = |v: &[glam::Vec3]| -> Vec<[f32; 3]> {
                if v.is_empty() {
                    vec![[0.0; 3]; r.len()]
                } else {
                    v[r.clone()].iter().map(|x| x.to_array()).collect()
                }
            };
            a.insert(
                "POSITION".into(),
                json!(o.floats(&vecs(&t.positions), "VEC3", Some(ARRAY_BUFFER), true)),
            );
            if !t.normals.is_empty() && !m.normals.is_empty() {
                a.insert(
                    "NORMAL".into(),
                    json!(o.floats(&vecs(&t.normals), "VEC3", Some(ARRAY_BUFFER), false)),
                );
            }
            if !t.tangents.is_empty() && !m.tangents.is_empty() {
                a.insert(
                    "TANGENT".into(),
                    json!(o.floats(&vecs(&t.tangents), "VEC3", Some(ARRAY_BUFFER), false)),
                );
            }
            Value::Object(a)
        })
        .collect();
    json!(targets)
}

/// Writes `model` as GLB bytes. Bone k becomes node k; each mesh becomes a primitive of the
/// node it is placed at (a new root node for model-space meshes, as M3D's); texture names
/// that match an embedded image embed it. `warnings` receives what could not be written
/// (textures that are only file names, clips without keys).
pub fn write_glb(model: &Model, warnings: &mut Vec<String>) -> Result<Vec<u8>, GltfError> {
    const WRITER: &str = "<glb writer>";
    let err = |kind: GltfErrorKind| GltfError::of(WRITER, "", kind);
    model
        .validate()
        .map_err(|e| err(GltfErrorKind::Model(Box::new(e))))?;
    if model.handedness != Handedness::Right {
        return Err(err(GltfErrorKind::Unsupported("glTF is right-handed: convert the model first (sinew_formats::convert::to_right_handed)".into())));
    }
    let mut o = Out::default();
    let s = &model.skeleton;
    let mut nodes: Vec<Value> = (0..s.len())
        .map(|b| {
            let r = s.rest[b];
            json!({"name": s.names[b], "translation": r.translation.to_array(), "rotation": r.rotation.to_array(), "scale": r.scale.to_array()})
        })
        .collect();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); s.len()];
    let mut roots: Vec<usize> = Vec::new();
    for (b, p) in s.parents.iter().enumerate() {
        match p {
            Some(p) => children[*p].push(b),
            None => roots.push(b),
        }
    }

    // Images and materials.
    let mut images = Vec::new();
    let mut textures = Vec::new();
    let mut texture_of =
        |name: &Option<String>, o: &mut Out, warnings: &mut Vec<String>| -> Option<usize> {
            let name = name.as_ref()?;
            let Some(img) = model.images.iter().find(|i| &i.name == name) else {
                warnings.push(format!(
                    "texture '{name}' is a file name, not an embedded image: not written to the GLB"
                ));
                return None;
            };
            let view = o.view(&img.bytes, None);
            images.push(json!({"name": img.name, "bufferView": view, "mimeType": img.mime}));
            textures.push(json!({"source": images.len() - 1, "sampler": 0}));
            Some(textures.len() - 1)
        };
    let mut materials = Vec::new();
    for m in &model.materials {
        let mut pbr = json!({"baseColorFactor": m.diffuse.to_array(), "metallicFactor": m.metallic, "roughnessFactor": m.roughness});
        if let Some(t) = texture_of(&m.diffuse_map, &mut o, warnings) {
            pbr["baseColorTexture"] = json!({"index": t});
        }
        if let Some(t) = texture_of(&m.metallic_roughness_map, &mut o, warnings) {
            pbr["metallicRoughnessTexture"] = json!({"index": t});
        }
        let mut mat =
            json!({"name": m.name, "pbrMetallicRoughness": pbr, "doubleSided": m.double_sided});
        if let Some(t) = texture_of(&m.normal_map, &mut o, warnings) {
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

    // Skins.
    let skins: Vec<Value> = model
        .skins
        .iter()
        .map(|sk| {
            let ibm: Vec<[f32; 16]> = sk.inverse_binds.iter().map(|m| m.to_cols_array()).collect();
            let a = o.floats(&ibm, "MAT4", None, false);
            json!({"name": sk.name, "joints": sk.joints, "inverseBindMatrices": a})
        })
        .collect();

    // Meshes, grouped by the node they are placed at (model-space meshes on a new root).
    let mut meshes: Vec<Value> = Vec::new();
    let mut mesh_of_node: Vec<Option<usize>> = vec![None; s.len()];
    type Prims = Vec<(Vec<sinew::Subset>, Vec<Value>)>;
    let mut written: std::collections::HashMap<[usize; 9], Prims> = Default::default();
    for m in &model.meshes {
        if m.vertex_count() == 0 || m.triangle_count() == 0 {
            warnings.push(format!(
                "mesh '{}' has no triangles: not written (glTF accessors hold at least one element)",
                m.name
            ));
            continue;
        }
        // Meshes that share their arrays (one glTF mesh placed at many nodes) share their
        // accessors too: written once.
        let key = m.data_key();
        let cached = written
            .get(&key)
            .and_then(|v| v.iter().find(|(subs, _)| *subs == m.subsets))
            .map(|w| w.1.clone());
        let prims = match cached {
            Some(p) => p,
            None => {
                let (r, notes) = super::repair::gltf_ready(m);
                warnings.extend(notes);
                let r = r.as_ref();
                // One primitive per subset (each has one material). A subset whose triangles stay in
                // its own vertex range gets just those vertices; otherwise it shares the whole arrays.
                let subsets = r.draw_subsets();
                let mut prims = Vec::new();
                let mut shared: Option<serde_json::Map<String, Value>> = None;
                for sub in subsets.iter().filter(|s| s.face_count > 0) {
                    let idx = &r.indices[3 * sub.face_start as usize
                        ..3 * (sub.face_start + sub.face_count) as usize];
                    let (lo, hi) = (sub.vertex_start, sub.vertex_start + sub.vertex_count);
                    let own = idx.iter().all(|i| (lo..hi).contains(i));
                    let (attrs, rebased): (serde_json::Map<String, Value>, Vec<u32>) = if own {
                        (
                            attributes(&mut o, r, lo as usize..hi as usize),
                            idx.iter().map(|i| i - lo).collect(),
                        )
                    } else {
                        let a = shared
                            .get_or_insert_with(|| attributes(&mut o, r, 0..r.vertex_count()))
                            .clone();
                        (a, idx.to_vec())
                    };
                    let a = o.indices(&rebased);
                    let mut p = json!({"attributes": attrs, "indices": a, "mode": 4});
                    if !r.morph_targets.is_empty() {
                        let range = if own {
                            lo as usize..hi as usize
                        } else {
                            0..r.vertex_count()
                        };
                        p["targets"] = morph_targets(&mut o, r, range);
                    }
                    if sub.material < materials.len() {
                        p["material"] = json!(sub.material);
                    }
                    prims.push(p);
                }
                written
                    .entry(key)
                    .or_default()
                    .push((m.subsets.clone(), prims.clone()));
                prims
            }
        };
        if prims.is_empty() {
            continue;
        }
        let node = match m.node {
            Some(n) => n,
            None => {
                nodes.push(json!({"name": m.name}));
                children.push(Vec::new());
                mesh_of_node.push(None);
                roots.push(nodes.len() - 1);
                nodes.len() - 1
            }
        };
        // A node holds one mesh with one skin: a mesh with another skin (or none) goes on a
        // new child node with the identity transform, which is the same space.
        let node = match mesh_of_node[node] {
            Some(gm) if meshes[gm]["skin_tmp"] != json!(m.skin) => {
                nodes.push(json!({"name": format!("{}.{}", m.name, nodes.len())}));
                children.push(Vec::new());
                mesh_of_node.push(None);
                let child = nodes.len() - 1;
                children[node].push(child);
                child
            }
            _ => node,
        };
        match mesh_of_node[node] {
            Some(gm) => {
                meshes[gm]["primitives"]
                    .as_array_mut()
                    .unwrap()
                    .extend(prims);
            }
            None => {
                meshes.push(json!({"name": m.name, "primitives": prims, "skin_tmp": m.skin}));
                if !m.morph_targets.is_empty() {
                    let gm = meshes.last_mut().expect("pushed above");
                    let mut w = m.morph_weights.clone();
                    w.resize(m.morph_targets.len(), 0.0);
                    gm["weights"] = json!(w);
                    if m.morph_targets.iter().any(|t| !t.name.is_empty()) {
                        let names: Vec<&str> =
                            m.morph_targets.iter().map(|t| t.name.as_str()).collect();
                        gm["extras"] = json!({ "targetNames": names });
                    }
                }
                mesh_of_node[node] = Some(meshes.len() - 1);
                nodes[node]["mesh"] = json!(meshes.len() - 1);
                if let Some(sk) = m.skin {
                    nodes[node]["skin"] = json!(sk);
                }
            }
        }
    }
    for m in &mut meshes {
        m.as_object_mut().unwrap().remove("skin_tmp");
    }
    for (n, c) in children.iter().enumerate() {
        if !c.is_empty() {
            nodes[n]["children"] = json!(c);
        }
    }

    // Animations.
    let mut animations = Vec::new();
    for clip in &model.clips {
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        for (b, t) in clip.tracks.iter().enumerate() {
            let mut add = |path: &str, input: usize, output: usize, i: Interpolation| {
                samplers.push(
                    json!({"input": input, "output": output, "interpolation": interp_name(i)}),
                );
                channels.push(
                    json!({"sampler": samplers.len() - 1, "target": {"node": b, "path": path}}),
                );
            };
            let times = |o: &mut Out, c: &[f32]| {
                o.floats(
                    &c.iter().map(|x| [*x]).collect::<Vec<_>>(),
                    "SCALAR",
                    None,
                    true,
                )
            };
            let v3 =
                |c: &Channel<glam::Vec3>| c.values.iter().map(|v| v.to_array()).collect::<Vec<_>>();
            if !t.translation.is_empty() {
                let (i, v) = (
                    times(&mut o, &t.translation.times),
                    o.floats(&v3(&t.translation), "VEC3", None, false),
                );
                add("translation", i, v, t.translation.interpolation);
            }
            if !t.rotation.is_empty() {
                let q: Vec<[f32; 4]> = t.rotation.values.iter().map(|q| q.to_array()).collect();
                let (i, v) = (
                    times(&mut o, &t.rotation.times),
                    o.floats(&q, "VEC4", None, false),
                );
                add("rotation", i, v, t.rotation.interpolation);
            }
            if !t.scale.is_empty() {
                let (i, v) = (
                    times(&mut o, &t.scale.times),
                    o.floats(&v3(&t.scale), "VEC3", None, false),
                );
                add("scale", i, v, t.scale.interpolation);
            }
        }
        for mc in &clip.morph {
            let input = o.floats(
                &mc.times.iter().map(|x| [*x]).collect::<Vec<_>>(),
                "SCALAR",
                None,
                true,
            );
            let output = o.floats(
                &mc.values.iter().map(|x| [*x]).collect::<Vec<_>>(),
                "SCALAR",
                None,
                false,
            );
            samplers.push(json!({"input": input, "output": output, "interpolation": interp_name(mc.interpolation)}));
            channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": mc.node, "path": "weights"}}));
        }
        if channels.is_empty() {
            warnings.push(format!(
                "clip '{}' has no keys: not written (glTF animations need a channel)",
                clip.name
            ));
            continue;
        }
        animations.push(json!({"name": clip.name, "samplers": samplers, "channels": channels}));
    }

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
    if !images.is_empty() {
        put(&mut root, "images", images);
        put(&mut root, "textures", textures);
        root["samplers"] = json!([{}]);
    }
    let mut json_bytes =
        serde_json::to_vec(&root).map_err(|e| err(GltfErrorKind::Invalid(e.to_string())))?;
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + o.bin.len();
    let total32 = u32::try_from(total).map_err(|_| {
        err(GltfErrorKind::Limit(format!(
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
    glb.extend_from_slice(&(o.bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&o.bin);
    Ok(glb)
}

/// Writes `model` as a `.glb` file; returns the writer's warnings.
pub fn write_glb_file(model: &Model, path: &Path) -> Result<Vec<String>, GltfError> {
    let mut warnings = Vec::new();
    let bytes = write_glb(model, &mut warnings)?;
    crate::file::write_atomic(path, &bytes)
        .map_err(|e| GltfError::of(&path.display().to_string(), "", GltfErrorKind::Io(e.into())))?;
    Ok(warnings)
}
