//! The names M3D cannot hold, kept in the asset file beside it (`"names"` in
//! `<stem>.asset.json`): bone names (M3D numbers its bones), material names with white space
//! (M3D names are single tokens), the skin's name, and the meshes written one after the other
//! as M3D's one mesh (each mesh's name and its counts of vertices, triangles and subsets), so
//! that reading the file back gives the meshes apart again.

use serde_json::{Value, json};
use sinew::{Mesh, Model, Subset};

use super::write::name_token;

/// The names the M3D text of `model` loses, as the asset file's `"names"` object; `None`
/// where the text keeps them all (bones named `bone0`…, one mesh named `mesh`, material
/// names that are tokens).
pub(super) fn names_json(model: &Model) -> Option<Value> {
    let mut names = serde_json::Map::new();
    let bones = &model.skeleton.names;
    if bones
        .iter()
        .enumerate()
        .any(|(k, n)| *n != format!("bone{k}"))
    {
        names.insert("bones".into(), json!(bones));
    }
    let materials: Vec<&str> = model.materials.iter().map(|m| m.name.as_str()).collect();
    if materials.iter().any(|n| name_token(n, "material") != *n) {
        names.insert("materials".into(), json!(materials));
    }
    if let Some(skin) = model.skins.first().filter(|s| s.name != "skin") {
        names.insert("skin".into(), json!(skin.name));
    }
    let meshes = &model.meshes;
    if meshes.len() > 1 || meshes.first().is_some_and(|m| m.name != "mesh") {
        // As the writer writes them: one mesh's own subsets, several meshes' drawn ranges.
        let subsets = |m: &Mesh| {
            if meshes.len() == 1 {
                m.subsets.len()
            } else {
                m.draw_subsets().len()
            }
        };
        let list: Vec<Value> = meshes
            .iter()
            .map(|m| {
                json!({
                    "name": m.name,
                    "vertices": m.vertex_count(),
                    "triangles": m.triangle_count(),
                    "subsets": subsets(m),
                })
            })
            .collect();
        names.insert("meshes".into(), Value::Array(list));
    }
    (!names.is_empty()).then_some(Value::Object(names))
}

/// Gives `model` (as read from M3D text) the names of the asset file's `"names"` object `v`,
/// each kind on its own: what does not fit the model is left as it was and said in the
/// returned problems.
pub(super) fn apply_names(v: &Value, model: &mut Model) -> Vec<String> {
    let mut problems = Vec::new();
    if let Some(bones) = v.get("bones") {
        match strings(bones, "names.bones", model.skeleton.len()) {
            Ok(names) => model.skeleton.names = names,
            Err(e) => problems.push(e),
        }
    }
    if let Some(materials) = v.get("materials") {
        match strings(materials, "names.materials", model.materials.len()) {
            Ok(names) => {
                for (m, n) in model.materials.iter_mut().zip(names) {
                    m.name = n;
                }
            }
            Err(e) => problems.push(e),
        }
    }
    if let Some(skin) = v.get("skin") {
        match (skin.as_str(), model.skins.first_mut()) {
            (Some(name), Some(s)) => s.name = name.to_string(),
            _ => problems.push("names.skin: expected a string, for the one skin".into()),
        }
    }
    if let Some(meshes) = v.get("meshes") {
        match split_mesh(&model.meshes, meshes) {
            Ok(parts) => model.meshes = parts,
            Err(e) => problems.push(e),
        }
    }
    problems
}

/// The array of `len` strings `v` (at `path` in the file).
fn strings(v: &Value, path: &str, len: usize) -> Result<Vec<String>, String> {
    let items = v.as_array().ok_or(format!("{path}: expected an array"))?;
    if items.len() != len {
        return Err(format!(
            "{path}: {} names for {len} in the M3D file",
            items.len()
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, s)| {
            s.as_str()
                .map(str::to_string)
                .ok_or(format!("{path}[{i}]: expected a string"))
        })
        .collect()
}

/// One entry of `names.meshes`: its name and its counts of vertices, triangles and subsets.
struct Part<'a> {
    name: &'a str,
    vertices: usize,
    triangles: usize,
    subsets: usize,
}

/// Entry `i` of `names.meshes`, each count at most `limits`' (the M3D mesh's).
fn part_entry<'a>(item: &'a Value, i: usize, limits: [usize; 3]) -> Result<Part<'a>, String> {
    let name = item["name"]
        .as_str()
        .ok_or(format!("names.meshes[{i}].name: expected a string"))?;
    let count = |key: &str, limit: usize| -> Result<usize, String> {
        item[key]
            .as_u64()
            .and_then(|c| usize::try_from(c).ok())
            .filter(|c| *c <= limit)
            .ok_or(format!(
                "names.meshes[{i}].{key}: expected a count of at most {limit} (the M3D mesh's)"
            ))
    };
    Ok(Part {
        name,
        vertices: count("vertices", limits[0])?,
        triangles: count("triangles", limits[1])?,
        subsets: count("subsets", limits[2])?,
    })
}

/// M3D's one mesh split back into the meshes `list` names (`[{"name", "vertices",
/// "triangles", "subsets"}]`, in the order they were written one after the other): the
/// counts must add up to the M3D mesh's exactly.
fn split_mesh(meshes: &[Mesh], list: &Value) -> Result<Vec<Mesh>, String> {
    let [whole] = meshes else {
        return Err(format!("names.meshes: {} meshes to split", meshes.len()));
    };
    let items = list.as_array().ok_or("names.meshes: expected an array")?;
    let limits = [
        whole.vertex_count(),
        whole.triangle_count(),
        whole.subsets.len(),
    ];
    if items.is_empty() || items.len() > limits[0].max(1) {
        return Err(format!(
            "names.meshes: {} meshes for an M3D mesh of {} vertices",
            items.len(),
            limits[0]
        ));
    }
    let mut parts = Vec::with_capacity(items.len());
    let (mut vertex, mut face, mut subset) = (0usize, 0usize, 0usize);
    for (i, item) in items.iter().enumerate() {
        let p = part_entry(item, i, limits)?;
        let (v_end, f_end, s_end) = (vertex + p.vertices, face + p.triangles, subset + p.subsets);
        if v_end > limits[0] || f_end > limits[1] || s_end > limits[2] {
            return Err(format!(
                "names.meshes[{i}]: its counts run past the M3D mesh's ({} vertices, {} triangles, {} subsets)",
                limits[0], limits[1], limits[2]
            ));
        }
        let subsets = &whole.subsets[subset..s_end];
        parts.push(
            part(whole, p.name, subsets, (vertex, v_end), (face, f_end))
                .map_err(|e| format!("names.meshes[{i}] ('{}'): {e}", p.name))?,
        );
        (vertex, face, subset) = (v_end, f_end, s_end);
    }
    if [vertex, face, subset] != limits {
        return Err(format!(
            "names.meshes: {vertex} vertices, {face} triangles and {subset} subsets in all, the M3D mesh has {}, {} and {}",
            limits[0], limits[1], limits[2]
        ));
    }
    Ok(parts)
}

/// The part of `whole` with vertices `v.0..v.1` and triangles `f.0..f.1`, drawn by
/// `subsets`, named `name`: indices and subsets made relative to its first vertex and
/// triangle.
fn part(
    whole: &Mesh,
    name: &str,
    subsets: &[Subset],
    v: (usize, usize),
    f: (usize, usize),
) -> Result<Mesh, String> {
    for s in subsets {
        let (vs, fs) = (s.vertex_start as usize, s.face_start as usize);
        let inside = vs >= v.0
            && vs + s.vertex_count as usize <= v.1
            && fs >= f.0
            && fs + s.face_count as usize <= f.1;
        if !inside {
            return Err(format!(
                "subset {} lies outside vertices {}..{} and triangles {}..{}",
                s.id, v.0, v.1, f.0, f.1
            ));
        }
    }
    let base = v.0 as u32;
    let indices: Vec<u32> = whole.indices[3 * f.0..3 * f.1]
        .iter()
        .map(|i| i.wrapping_sub(base))
        .collect();
    if let Some(i) = indices.iter().find(|i| **i as usize >= v.1 - v.0) {
        return Err(format!(
            "a triangle uses vertex {} outside its vertices {}..{}",
            i.wrapping_add(base),
            v.0,
            v.1
        ));
    }
    let vr = v.0..v.1;
    Ok(Mesh {
        name: name.to_string(),
        skin: whole.skin,
        positions: range(&whole.positions, &vr).into(),
        normals: range(&whole.normals, &vr).into(),
        tangents: range(&whole.tangents, &vr).into(),
        uvs: range(&whole.uvs, &vr).into(),
        joints: range(&whole.joints, &vr).into(),
        weights: range(&whole.weights, &vr).into(),
        indices: indices.into(),
        subsets: subsets
            .iter()
            .map(|s| Subset {
                vertex_start: s.vertex_start - base,
                face_start: s.face_start - f.0 as u32,
                ..*s
            })
            .collect(),
        ..Mesh::default()
    })
}

/// The elements `r` of a per-vertex array (an empty one stays empty).
fn range<T: Clone>(s: &[T], r: &std::ops::Range<usize>) -> Vec<T> {
    if s.is_empty() {
        Vec::new()
    } else {
        s[r.clone()].to_vec()
    }
}
