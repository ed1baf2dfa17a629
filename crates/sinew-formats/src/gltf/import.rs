//! glTF / GLB import into a [`Model`].

use std::path::Path;

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::animation::Interpolation as GInterp;
use sinew::skeleton::SkeletonBuilder;
use sinew::{Handedness, Image, Interpolation, Material, Mesh, Model, Skin, Subset, Transform};

use super::accessor::Buffers;
use super::animation::read_clips;
use super::morph::read_morphs;
use super::parse::{decode_data_uri, read_uri};
use super::{GltfError, GltfErrorKind};

/// Most vertices one imported model may place, counting a mesh once per node that uses it:
/// the arrays are shared, but each placement is skinned and drawn on its own.
pub const MAX_MODEL_VERTICES: usize = 1 << 25;

/// One JOINTS_n/WEIGHTS_n pair: four joint indices and four weights per vertex.
type InfluenceSet = (Vec<[u16; 4]>, Vec<[f32; 4]>);

/// Reads a `.gltf` or `.glb` file; external buffers and images resolve beside it.
pub fn read_gltf_file(path: &Path) -> Result<Model, GltfError> {
    let name = path.display().to_string();
    let bytes = crate::file::read_regular(path, crate::file::MAX_MODEL_BYTES)
        .map_err(|e| GltfError::of(&name, "", GltfErrorKind::Io(e.into())))?;
    read_gltf(&name, &bytes, path.parent())
}

/// `name#primitive` of a glTF mesh's primitive (`mesh{index}` when it has no name).
fn mesh_name(mesh: &gltf::Mesh, primitive: usize) -> String {
    format!(
        "{}#{primitive}",
        mesh.name()
            .map_or_else(|| format!("mesh{}", mesh.index()), str::to_string)
    )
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

    // Buffers: GLB chunk, data URIs or files beside the model.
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
    let buf = Buffers {
        file: name,
        data: &buffers,
    };

    // Nodes → skeleton (every node; parents first).
    let n_nodes = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; n_nodes];
    for n in doc.nodes() {
        for c in n.children() {
            if c.index() == n.index() {
                return Err(GltfError::new(
                    name,
                    format!("/nodes/{}/children", n.index()),
                    "a node cannot be its own child (cyclic node graph)",
                ));
            }
            if let Some(p) = parent[c.index()] {
                return Err(GltfError::new(
                    name,
                    format!("/nodes/{}/children", n.index()),
                    format!(
                        "node {} already has parent {p}: the node graph must be a forest",
                        c.index()
                    ),
                ));
            }
            parent[c.index()] = Some(n.index());
        }
    }
    let mut builder = SkeletonBuilder::new();
    for n in doc.nodes() {
        let (t, r, s) = n.transform().decomposed();
        let rest = Transform {
            translation: Vec3::from(t),
            rotation: Quat::from_array(r),
            scale: Vec3::from(s),
        };
        if !rest.is_finite() {
            return Err(GltfError::new(
                name,
                format!("/nodes/{}", n.index()),
                "transform is not finite",
            ));
        }
        builder.add(
            n.name()
                .map_or_else(|| format!("node{}", n.index()), str::to_string),
            parent[n.index()],
            rest,
        );
    }
    let (skeleton, remap) = builder.build().map_err(|e| {
        let at = match &e {
            sinew::SkeletonError::Cycle { bone, .. } => format!("/nodes/{bone}"),
            _ => "/nodes".into(),
        };
        GltfError::new(name, at, format!("cyclic node graph: {e}"))
    })?;
    let mut bone_nodes = vec![0; n_nodes];
    for (old, new) in remap.iter().enumerate() {
        bone_nodes[*new] = old;
    }

    // Skins.
    let mut skins = Vec::new();
    for s in doc.skins() {
        let joints: Vec<usize> = s.joints().map(|j| remap[j.index()]).collect();
        let inverse_binds = match s.inverse_bind_matrices() {
            Some(a) => {
                let m = buf.mat4s(&a)?;
                if m.len() < joints.len() {
                    return Err(GltfError::new(
                        name,
                        format!("/skins/{}/inverseBindMatrices", s.index()),
                        format!("{} matrices for {} joints", m.len(), joints.len()),
                    ));
                }
                m[..joints.len()].to_vec()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if joints.len() > u16::MAX as usize {
            return Err(GltfError::of(
                name,
                format!("/skins/{}/joints", s.index()),
                GltfErrorKind::Limit("more than 65535 joints".into()),
            ));
        }
        skins.push(Skin {
            name: s
                .name()
                .map_or_else(|| format!("skin{}", s.index()), str::to_string),
            joints,
            inverse_binds,
        });
    }

    // Images (encoded bytes) and materials.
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
    let tex_name = |t: gltf::texture::Texture| image_names.get(t.source().index()).cloned();
    let mut materials: Vec<Material> = doc
        .materials()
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
        .collect();
    let default_material = materials.len();
    let mut need_default = false;

    // Meshes: one per triangle primitive of each mesh node.
    let mut meshes: Vec<Mesh> = Vec::new();
    // Each node that uses a mesh places it once more (skinned and drawn on its own, its
    // arrays shared): the sum is bounded before anything is decoded, so a small file naming
    // one mesh from millions of nodes cannot make the later steps allocate without limit.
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
    // A primitive placed at several nodes (with the same skin) is decoded once; the other
    // nodes share its arrays (see `sinew::Shared`).
    // Keyed by what the mesh is made of (accessors, material, skin), so that glTF meshes that
    // repeat the same accessors share too.
    type Key = (
        Option<usize>,
        Option<usize>,
        Option<usize>,
        Vec<(String, usize)>,
    );
    let mut decoded: std::collections::HashMap<Key, usize> = std::collections::HashMap::new();
    for node in doc.nodes() {
        let Some(gmesh) = node.mesh() else { continue };
        let skin = node.skin().map(|s| s.index());
        for prim in gmesh.primitives() {
            let ppath = format!("/meshes/{}/primitives/{}", gmesh.index(), prim.index());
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
            if prim.mode() != gltf::mesh::Mode::Triangles {
                warnings.push(format!(
                    "{ppath}: mode {:?} skipped (only triangles are drawn)",
                    prim.mode()
                ));
                continue;
            }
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
            let check = |what: &str, len: usize| {
                if len == n {
                    Ok(())
                } else {
                    Err(GltfError::new(
                        name,
                        format!("{ppath}/attributes/{what}"),
                        format!("{len} elements, POSITION has {n}"),
                    ))
                }
            };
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
                            format!(
                                "vertex {v}: expected weights >= 0 with a finite sum, found {wv:?}"
                            ),
                        ));
                    }
                }
                let mut js = Vec::with_capacity(n);
                for (v, jv) in joints.iter().enumerate() {
                    if let Some(bad) = jv.iter().find(|x| **x as usize >= count) {
                        return Err(GltfError::new(
                            name,
                            &jpath,
                            format!(
                                "vertex {v}: joint index {bad} >= the skin's joint count {count}"
                            ),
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
            let material = match prim.material().index() {
                Some(m) => m,
                None => {
                    need_default = true;
                    default_material
                }
            };
            let mut sets = sets.into_iter();
            let (joints, weights) = sets.next().unwrap_or_default();
            let (extra_joints, extra_weights) = sets.next().unwrap_or_default();
            let skinned = !joints.is_empty();
            let (morph_targets, morph_weights) = read_morphs(&buf, name, &node, &gmesh, &prim, n)?;
            meshes.push(Mesh {
                morph_targets,
                morph_weights,
                name: mesh_name(&gmesh, prim.index()),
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
                joints: joints.into(),
                weights: weights.into(),
                extra_joints: extra_joints.into(),
                extra_weights: extra_weights.into(),
                node: Some(remap[node.index()]),
                source: Some([node.index(), gmesh.index(), prim.index()]),
                indices: indices.into(),
            });
            decoded.insert(key, meshes.len() - 1);
        }
    }
    if need_default {
        materials.push(Material {
            name: "default".into(),
            kind: "gltf".into(),
            fresnel_r0: Vec3::splat(0.04),
            ..Material::default()
        });
    }

    // Animations.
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
