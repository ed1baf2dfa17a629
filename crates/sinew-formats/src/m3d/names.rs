//! The names M3D cannot hold, kept in the asset file beside it (`"names"` in
//! `<stem>.asset.json`): bone names (M3D numbers its bones), material names with white space
//! (M3D names are single tokens), the skin's name, and the meshes written one after the other
//! as M3D's one mesh (each mesh's name and how many subsets it has), so that reading the file
//! back gives the meshes apart again.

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
        let list: Vec<Value> = meshes
            .iter()
            .map(|m| json!({"name": m.name, "subsets": m.draw_subsets().len()}))
            .collect();
        names.insert("meshes".into(), Value::Array(list));
    }
    (!names.is_empty()).then_some(Value::Object(names))
}

/// Gives `model` (as read from M3D text) the names of the asset file's `"names"` object `v`:
/// an error says what does not fit the model, which is then left as it was.
pub(super) fn apply_names(v: &Value, model: &mut Model) -> Result<(), String> {
    let mut named = model.clone();
    if let Some(bones) = v.get("bones") {
        named.skeleton.names = strings(bones, "names.bones", model.skeleton.len())?;
    }
    if let Some(materials) = v.get("materials") {
        let names = strings(materials, "names.materials", model.materials.len())?;
        for (m, n) in named.materials.iter_mut().zip(names) {
            m.name = n;
        }
    }
    if let Some(skin) = v.get("skin") {
        let name = skin.as_str().ok_or("names.skin: expected a string")?;
        if let Some(s) = named.skins.first_mut() {
            s.name = name.to_string();
        }
    }
    if let Some(meshes) = v.get("meshes") {
        named.meshes = split_mesh(&model.meshes, meshes)?;
    }
    *model = named;
    Ok(())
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

/// M3D's one mesh split back into the meshes `list` names (`[{"name", "subsets"}]`, in the
/// order they were written): each takes its count of the next subsets, and the vertices and
/// triangles from where the previous one ended to the end of its last subset's (the last
/// one to the end).
fn split_mesh(meshes: &[Mesh], list: &Value) -> Result<Vec<Mesh>, String> {
    let [whole] = meshes else {
        return Err(format!("names.meshes: {} meshes to split", meshes.len()));
    };
    let items = list.as_array().ok_or("names.meshes: expected an array")?;
    let mut parts = Vec::with_capacity(items.len().min(whole.subsets.len() + 1));
    let mut groups = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let name = item["name"]
            .as_str()
            .ok_or(format!("names.meshes[{i}].name: expected a string"))?;
        let count = item["subsets"]
            .as_u64()
            .ok_or(format!("names.meshes[{i}].subsets: expected a count"))?;
        groups.push((name, count as usize));
    }
    let total: usize = groups.iter().map(|g| g.1).sum();
    if total != whole.subsets.len() {
        return Err(format!(
            "names.meshes: {total} subsets in all, the M3D mesh has {}",
            whole.subsets.len()
        ));
    }
    let (mut first_subset, mut vertex, mut face) = (0usize, 0u32, 0u32);
    for (g, &(name, count)) in groups.iter().enumerate() {
        let subsets = &whole.subsets[first_subset..first_subset + count];
        first_subset += count;
        let last = g + 1 == groups.len();
        let vertex_end = if last {
            whole.vertex_count() as u32
        } else {
            subsets
                .iter()
                .map(|s| s.vertex_start.saturating_add(s.vertex_count))
                .max()
                .unwrap_or(vertex)
        };
        let face_end = if last {
            whole.triangle_count() as u32
        } else {
            subsets
                .iter()
                .map(|s| s.face_start.saturating_add(s.face_count))
                .max()
                .unwrap_or(face)
        };
        parts.push(
            part(whole, name, subsets, (vertex, vertex_end), (face, face_end))
                .map_err(|e| format!("names.meshes[{g}] ('{name}'): {e}"))?,
        );
        (vertex, face) = (vertex_end, face_end);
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
    v: (u32, u32),
    f: (u32, u32),
) -> Result<Mesh, String> {
    if v.0 > v.1 || f.0 > f.1 {
        return Err("its subsets start before the previous mesh ends".into());
    }
    for s in subsets {
        let inside = s.vertex_start >= v.0
            && s.vertex_start.saturating_add(s.vertex_count) <= v.1
            && s.face_start >= f.0
            && s.face_start.saturating_add(s.face_count) <= f.1;
        if !inside {
            return Err(format!(
                "subset {} lies outside vertices {}..{} and triangles {}..{}",
                s.id, v.0, v.1, f.0, f.1
            ));
        }
    }
    let (vr, ir) = (
        v.0 as usize..v.1 as usize,
        3 * f.0 as usize..3 * f.1 as usize,
    );
    let indices: Vec<u32> = whole.indices[ir]
        .iter()
        .map(|i| i.wrapping_sub(v.0))
        .collect();
    if let Some(i) = indices.iter().find(|i| **i >= v.1 - v.0) {
        return Err(format!(
            "a triangle uses vertex {} outside its vertices {}..{}",
            i.wrapping_add(v.0),
            v.0,
            v.1
        ));
    }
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
                vertex_start: s.vertex_start - v.0,
                face_start: s.face_start - f.0,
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
