//! A mesh's primitives: vertex attribute, morph target and index accessors, one primitive
//! per subset, written once for meshes that share their arrays.

use std::collections::HashMap;

use serde_json::{Value, json};

use super::{ARRAY_BUFFER, Out};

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
    if !m.colors.is_empty() {
        let v: Vec<[f32; 4]> = m.colors[r.clone()].iter().map(|c| c.to_array()).collect();
        attrs.insert(
            "COLOR_0".into(),
            json!(o.floats(&v, "VEC4", Some(ARRAY_BUFFER), false)),
        );
    }
    if m.skin.is_some() && m.is_skinned() {
        let joints = used_joints(&m.joints[r.clone()], &m.weights[r.clone()]);
        attrs.insert("JOINTS_0".into(), json!(o.u16x4(&joints)));
        attrs.insert(
            "WEIGHTS_0".into(),
            json!(o.floats(&m.weights[r.clone()], "VEC4", Some(ARRAY_BUFFER), false)),
        );
        if !m.extra_joints.is_empty() {
            let joints = used_joints(&m.extra_joints[r.clone()], &m.extra_weights[r.clone()]);
            attrs.insert("JOINTS_1".into(), json!(o.u16x4(&joints)));
            attrs.insert(
                "WEIGHTS_1".into(),
                json!(o.floats(&m.extra_weights[r], "VEC4", Some(ARRAY_BUFFER), false)),
            );
        }
    }
    attrs
}

/// `joints` with the joint of every zero weight written as 0: glTF asks that joints a vertex
/// does not use be 0 (the influence is the same).
fn used_joints(joints: &[[u16; 4]], weights: &[[f32; 4]]) -> Vec<[u16; 4]> {
    joints
        .iter()
        .zip(weights)
        .map(|(j, w)| std::array::from_fn(|k| if w[k] == 0.0 { 0 } else { j[k] }))
        .collect()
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

/// The primitives written from one mesh's arrays, by the subsets they were written for.
type Prims = Vec<(Vec<sinew::Subset>, Vec<Value>)>;

/// The primitives written so far, by the arrays they were written from
/// ([`sinew::Mesh::data_key`]) and their subsets.
#[derive(Default)]
pub(super) struct Written(HashMap<[usize; 10], Prims>);

impl Written {
    /// The primitives of `m` (one per subset with faces), written to `o` unless a mesh
    /// with the same arrays and subsets was written before.
    pub(super) fn primitives(
        &mut self,
        o: &mut Out,
        m: &sinew::Mesh,
        materials: usize,
        warnings: &mut Vec<String>,
    ) -> Vec<Value> {
        // Meshes that share their arrays (one glTF mesh placed at many nodes) share their
        // accessors too: written once.
        let key = m.data_key();
        let cached = self
            .0
            .get(&key)
            .and_then(|v| v.iter().find(|(subs, _)| *subs == m.subsets))
            .map(|w| w.1.clone());
        if let Some(p) = cached {
            return p;
        }
        let prims = write_primitives(o, m, materials, warnings);
        self.0
            .entry(key)
            .or_default()
            .push((m.subsets.clone(), prims.clone()));
        prims
    }
}

/// Writes the primitives of `m` (repaired for glTF first, the repairs in `warnings`).
fn write_primitives(
    o: &mut Out,
    m: &sinew::Mesh,
    materials: usize,
    warnings: &mut Vec<String>,
) -> Vec<Value> {
    let (r, notes) = super::super::repair::gltf_ready(m);
    warnings.extend(notes);
    let r = r.as_ref();
    // One primitive per subset (each has one material). A subset whose triangles stay in
    // its own vertex range gets just those vertices; otherwise it shares the whole arrays.
    let subsets = r.draw_subsets();
    let mut prims = Vec::new();
    let mut shared: Option<serde_json::Map<String, Value>> = None;
    for sub in subsets.iter().filter(|s| s.face_count > 0) {
        prims.push(primitive(o, r, sub, &mut shared, materials));
    }
    prims
}

/// The primitive of subset `sub` of `r`: its own vertex range's attributes, or the whole
/// arrays' (written once, into `shared`) when its triangles reach outside the range.
fn primitive(
    o: &mut Out,
    r: &sinew::Mesh,
    sub: &sinew::Subset,
    shared: &mut Option<serde_json::Map<String, Value>>,
    materials: usize,
) -> Value {
    let idx =
        &r.indices[3 * sub.face_start as usize..3 * (sub.face_start + sub.face_count) as usize];
    let (lo, hi) = (sub.vertex_start, sub.vertex_start + sub.vertex_count);
    let own = idx.iter().all(|i| (lo..hi).contains(i));
    let (attrs, rebased): (serde_json::Map<String, Value>, Vec<u32>) = if own {
        (
            attributes(o, r, lo as usize..hi as usize),
            idx.iter().map(|i| i - lo).collect(),
        )
    } else {
        let a = shared
            .get_or_insert_with(|| attributes(o, r, 0..r.vertex_count()))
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
        p["targets"] = morph_targets(o, r, range);
    }
    if sub.material < materials {
        p["material"] = json!(sub.material);
    }
    p
}
