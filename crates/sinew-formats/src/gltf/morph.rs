//! Reading morph targets (blend shapes) of glTF primitives.

use glam::Vec3;
use sinew::morph::{MAX_MORPH_TARGETS, MorphTarget};

use super::GltfError;
use super::accessor::Buffers;

/// The morph targets of a primitive (POSITION, NORMAL and TANGENT offsets, sparse or dense)
/// and its default weights (the node's, else the mesh's), with the mesh's `targetNames`.
pub(crate) fn read_morphs(
    buf: &Buffers,
    name: &str,
    node: &gltf::Node,
    gmesh: &gltf::Mesh,
    prim: &gltf::Primitive,
    n: usize,
) -> Result<(Vec<MorphTarget>, Vec<f32>), GltfError> {
    let ppath = format!("/meshes/{}/primitives/{}", gmesh.index(), prim.index());
    let count = prim.morph_targets().len();
    if count > MAX_MORPH_TARGETS {
        return Err(GltfError::new(
            name,
            format!("{ppath}/targets"),
            format!("{count} morph targets, more than the {MAX_MORPH_TARGETS} supported"),
        ));
    }
    let names: Vec<String> = gmesh
        .extras()
        .as_ref()
        .and_then(|e| serde_json::from_str::<serde_json::Value>(e.get()).ok())
        .and_then(|v| {
            v.get("targetNames")?.as_array().map(|a| {
                a.iter()
                    .map(|x| x.as_str().unwrap_or_default().to_string())
                    .collect()
            })
        })
        .unwrap_or_default();
    let mut targets = Vec::with_capacity(count);
    for (t, mt) in prim.morph_targets().enumerate() {
        let read = |a: Option<gltf::Accessor>, what: &str| -> Result<Vec<Vec3>, GltfError> {
            let Some(a) = a else { return Ok(Vec::new()) };
            let v: Vec<Vec3> = buf.floats::<3>(&a)?.into_iter().map(Vec3::from).collect();
            if v.len() != n {
                return Err(GltfError::new(
                    name,
                    format!("{ppath}/targets/{t}/{what}"),
                    format!("{} elements, POSITION has {n}", v.len()),
                ));
            }
            Ok(v)
        };
        targets.push(MorphTarget {
            name: names.get(t).cloned().unwrap_or_default(),
            positions: read(mt.positions(), "POSITION")?.into(),
            normals: read(mt.normals(), "NORMAL")?.into(),
            tangents: read(mt.tangents(), "TANGENT")?.into(),
        });
    }
    let weights: Vec<f32> = node
        .weights()
        .or_else(|| gmesh.weights())
        .map(|w| w.iter().copied().take(count).collect())
        .unwrap_or_default();
    if let Some(bad) = weights.iter().find(|w| !w.is_finite()) {
        return Err(GltfError::new(
            name,
            format!("/meshes/{}/weights", gmesh.index()),
            format!("expected finite weights, found {bad}"),
        ));
    }
    Ok((targets, weights))
}
