//! glTF meshes: one sinew mesh per triangle primitive of each mesh node (a primitive placed
//! at several nodes with the same skin is decoded once and shared), with attributes,
//! influences (up to 8), indices and morph targets.

use std::collections::HashMap;

use glam::{Vec2, Vec3, Vec4};
use sinew::{Mesh, Skin, Subset};

use super::accessor::Buffers;
use super::import::MAX_MODEL_VERTICES;
use super::morph::read_morphs;
use super::{GltfError, GltfErrorKind};

/// One JOINTS_n/WEIGHTS_n pair: four joint indices and four weights per vertex.
type InfluenceSet = (Vec<[u16; 4]>, Vec<[f32; 4]>);

/// What the mesh readers need from the rest of the file.
pub(super) struct MeshContext<'a> {
    /// The file, for errors.
    pub name: &'a str,
    /// The buffers' data.
    pub buf: &'a Buffers<'a>,
    /// The bone of each node.
    pub remap: &'a [usize],
    /// The skins, for their joint counts.
    pub skins: &'a [Skin],
    /// The index of the default material (appended when a primitive names none).
    pub default_material: usize,
}

/// What makes two placed primitives the same mesh: skin, indices, material and attributes.
type Key = (
    Option<usize>,
    Option<usize>,
    Option<usize>,
    Vec<(String, usize)>,
);

/// `name#primitive` of a glTF mesh's primitive (`mesh{index}` when it has no name).
fn mesh_name(mesh: &gltf::Mesh, primitive: usize) -> String {
    format!(
        "{}#{primitive}",
        mesh.name()
            .map_or_else(|| format!("mesh{}", mesh.index()), str::to_string)
    )
}

/// Every mesh node's triangle primitives as meshes; and whether one of them needs the
/// default material.
pub(super) fn read_meshes(
    ctx: &MeshContext,
    doc: &gltf::Document,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Mesh>, bool), GltfError> {
    check_vertex_budget(ctx.name, doc)?;
    let remap = ctx.remap;
    let mut meshes: Vec<Mesh> = Vec::new();
    let mut needs_default = false;
    // A primitive placed at several nodes (with the same skin) is decoded once; the other
    // nodes share its arrays (see `sinew::Shared`).
    let mut decoded: HashMap<Key, usize> = HashMap::new();
    for node in doc.nodes() {
        let Some(gmesh) = node.mesh() else { continue };
        let skin = node.skin().map(|s| s.index());
        for prim in gmesh.primitives() {
            let mut attrs: Vec<(String, usize)> = prim
                .attributes()
                .map(|(sem, a)| (sem.to_string(), a.index()))
                .collect();
            attrs.sort();
            let key: Key = (
                skin,
                prim.indices().map(|a| a.index()),
                prim.material().index(),
                attrs,
            );
            if let Some(&first) = decoded.get(&key) {
                let mut m: Mesh = meshes[first].clone();
                m.name = mesh_name(&gmesh, prim.index());
                m.node = Some(remap[node.index()]);
                m.source = Some([node.index(), gmesh.index(), prim.index()]);
                if let Some(w) = node.weights().or_else(|| gmesh.weights()) {
                    m.morph_weights = w
                        .iter()
                        .copied()
                        .take(m.morph_targets.len())
                        .filter(|x| x.is_finite())
                        .collect();
                }
                meshes.push(m);
                continue;
            }
            let placed = Placed {
                node: &node,
                mesh: &gmesh,
                prim: &prim,
                skin,
            };
            let Some(mesh) = read_primitive(ctx, &placed, &mut needs_default, warnings)? else {
                continue;
            };
            meshes.push(mesh);
            decoded.insert(key, meshes.len() - 1);
        }
    }
    Ok((meshes, needs_default))
}

/// Each node that uses a mesh places it once more (skinned and drawn on its own, its arrays
/// shared): the sum is bounded before anything is decoded, so a small file naming one mesh
/// from millions of nodes cannot make the later steps allocate without limit.
fn check_vertex_budget(name: &str, doc: &gltf::Document) -> Result<(), GltfError> {
    let mut total_vertices = 0usize;
    for node in doc.nodes() {
        let Some(gmesh) = node.mesh() else { continue };
        for prim in gmesh.primitives() {
            let count = prim
                .get(&gltf::Semantic::Positions)
                .map_or(0, |a| a.count());
            total_vertices = total_vertices.saturating_add(count);
            if total_vertices > MAX_MODEL_VERTICES {
                return Err(GltfError::of(
                    name,
                    format!("/nodes/{}/mesh", node.index()),
                    GltfErrorKind::Limit(format!(
                        "the meshes placed at the nodes up to this one hold {total_vertices} vertices, more than the {MAX_MODEL_VERTICES} one model may have (a mesh used by many nodes counts once per node)"
                    )),
                ));
            }
        }
    }
    Ok(())
}

/// A primitive as placed: its node, mesh and the node's skin.
struct Placed<'a, 'b> {
    node: &'b gltf::Node<'a>,
    mesh: &'b gltf::Mesh<'a>,
    prim: &'b gltf::Primitive<'a>,
    skin: Option<usize>,
}

/// One triangle primitive as a mesh (`None`, with a warning, for other modes).
fn read_primitive(
    ctx: &MeshContext,
    placed: &Placed,
    needs_default: &mut bool,
    warnings: &mut Vec<String>,
) -> Result<Option<Mesh>, GltfError> {
    let (name, buf, remap) = (ctx.name, ctx.buf, ctx.remap);
    let (node, gmesh, prim, skin) = (placed.node, placed.mesh, placed.prim, placed.skin);
    let ppath = format!("/meshes/{}/primitives/{}", gmesh.index(), prim.index());
    if prim.mode() != gltf::mesh::Mode::Triangles {
        warnings.push(format!(
            "{ppath}: mode {:?} skipped (only triangles are drawn)",
            prim.mode()
        ));
        return Ok(None);
    }
    let (positions, normals, tangents, uvs) = read_attributes(ctx, &ppath, prim)?;
    let n = positions.len();
    let colors = read_colors(ctx, &ppath, prim, n)?;
    let sets = read_influences(ctx, &ppath, placed, n, warnings)?;
    let indices = read_indices(ctx, &ppath, prim, n)?;
    let material = match prim.material().index() {
        Some(m) => m,
        None => {
            *needs_default = true;
            ctx.default_material
        }
    };
    let mut sets = sets.into_iter();
    let (joints, weights) = sets.next().unwrap_or_default();
    let (extra_joints, extra_weights) = sets.next().unwrap_or_default();
    let skinned = !joints.is_empty();
    let (morph_targets, morph_weights) = read_morphs(buf, name, node, gmesh, prim, n)?;
    Ok(Some(Mesh {
        morph_targets,
        morph_weights,
        name: mesh_name(gmesh, prim.index()),
        skin: if skinned { skin } else { None },
        subsets: vec![Subset {
            id: 0,
            vertex_start: 0,
            vertex_count: n as u32,
            face_start: 0,
            face_count: (indices.len() / 3) as u32,
            material,
        }],
        positions: positions.into(),
        normals: normals.into(),
        tangents: tangents.into(),
        uvs: uvs.into(),
        colors: colors.into(),
        joints: joints.into(),
        weights: weights.into(),
        extra_joints: extra_joints.into(),
        extra_weights: extra_weights.into(),
        node: Some(remap[node.index()]),
        source: Some([node.index(), gmesh.index(), prim.index()]),
        indices: indices.into(),
    }))
}

/// An attribute's element count against POSITION's.
fn check_count(name: &str, ppath: &str, what: &str, len: usize, n: usize) -> Result<(), GltfError> {
    if len == n {
        Ok(())
    } else {
        Err(GltfError::new(
            name,
            format!("{ppath}/attributes/{what}"),
            format!("{len} elements, POSITION has {n}"),
        ))
    }
}

/// Positions (required), normals, tangents and the first UV set, each as long as POSITION.
#[allow(clippy::type_complexity)]
fn read_attributes(
    ctx: &MeshContext,
    ppath: &str,
    prim: &gltf::Primitive,
) -> Result<(Vec<Vec3>, Vec<Vec3>, Vec<Vec4>, Vec<Vec2>), GltfError> {
    let (name, buf) = (ctx.name, ctx.buf);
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
    let check = |what: &str, len: usize| check_count(name, ppath, what, len, n);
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
    Ok((positions, normals, tangents, uvs))
}

/// The first colour set (`COLOR_0`, RGB or RGBA: float or normalised integers) as linear
/// RGBA, as long as POSITION; empty when the primitive has none.
fn read_colors(
    ctx: &MeshContext,
    ppath: &str,
    prim: &gltf::Primitive,
    n: usize,
) -> Result<Vec<Vec4>, GltfError> {
    let Some(a) = prim.get(&gltf::Semantic::Colors(0)) else {
        return Ok(Vec::new());
    };
    let colors: Vec<Vec4> = match a.dimensions() {
        gltf::accessor::Dimensions::Vec3 => (ctx.buf.floats::<3>(&a)?.into_iter())
            .map(|c| Vec3::from(c).extend(1.0))
            .collect(),
        _ => (ctx.buf.floats::<4>(&a)?.into_iter())
            .map(Vec4::from)
            .collect(),
    };
    check_count(ctx.name, ppath, "COLOR_0", colors.len(), n)?;
    Ok(colors)
}

/// Up to two JOINTS_n/WEIGHTS_n sets (8 influences) when the node has a skin: weights >= 0
/// with a finite sum, joints inside the skin.
fn read_influences(
    ctx: &MeshContext,
    ppath: &str,
    placed: &Placed,
    n: usize,
    warnings: &mut Vec<String>,
) -> Result<Vec<InfluenceSet>, GltfError> {
    let (name, buf, skins) = (ctx.name, ctx.buf, ctx.skins);
    let (node, prim, skin) = (placed.node, placed.prim, placed.skin);
    let attr = |s: gltf::Semantic| prim.get(&s);
    let check = |what: &str, len: usize| check_count(name, ppath, what, len, n);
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
                    format!("vertex {v}: expected weights >= 0 with a finite sum, found {wv:?}"),
                ));
            }
        }
        let mut js = Vec::with_capacity(n);
        for (v, jv) in joints.iter().enumerate() {
            if let Some(bad) = jv.iter().find(|x| **x as usize >= count) {
                return Err(GltfError::new(
                    name,
                    &jpath,
                    format!("vertex {v}: joint index {bad} >= the skin's joint count {count}"),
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
    Ok(sets)
}

/// The triangle indices (0..n when the primitive has none), each below the vertex count.
fn read_indices(
    ctx: &MeshContext,
    ppath: &str,
    prim: &gltf::Primitive,
    n: usize,
) -> Result<Vec<u32>, GltfError> {
    let (name, buf) = (ctx.name, ctx.buf);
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
    Ok(indices)
}
