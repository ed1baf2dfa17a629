//! FBX meshes: triangulated, one vertex per polygon corner, faces grouped by material into
//! subsets; skins from their deformers' clusters; one placement per instancing node.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use sinew::{Mesh, Shared, Skin, Subset};

use super::morph::{Morphs, TargetSource, read_morphs};
use super::nodes::Nodes;
use super::scene::{mat4, vec3};
use super::{FbxError, MAX_FBX_VERTICES};

/// Most influences kept per vertex (glTF's two sets of four).
const MAX_INFLUENCES: usize = 8;

/// The meshes and skins of the scene.
pub(super) struct Built {
    /// One per mesh and instancing node.
    pub meshes: Vec<Mesh>,
    /// One per skinned mesh.
    pub skins: Vec<Skin>,
    /// Whether some faces name no material (the default one is added after the file's).
    pub needs_default_material: bool,
    /// The nodes whose meshes have morph targets.
    pub morph_nodes: Vec<MorphNode>,
}

/// A node whose mesh has morph targets: where each target's weight comes from, and each
/// target's default weight.
pub(super) struct MorphNode {
    /// The node's bone.
    pub node: usize,
    /// Per target: its blend channel and place among the channel's shapes.
    pub sources: Vec<TargetSource>,
    /// Per target: its weight as saved.
    pub weights: Vec<f32>,
}

/// Every mesh of `scene`, placed at each node that instances it.
pub(super) fn read_meshes(
    file: &str,
    scene: &ufbx::Scene,
    nodes: &Nodes,
    material_of: &[usize],
    warnings: &mut Vec<String>,
) -> Result<Built, FbxError> {
    let mut built = Built {
        meshes: Vec::new(),
        skins: Vec::new(),
        needs_default_material: false,
        morph_nodes: Vec::new(),
    };
    let default_material = material_of.len().max(scene.materials.len());
    let mut vertices = 0usize;
    for mesh in scene.meshes.iter() {
        let instances = mesh.element.instances.len();
        vertices = vertices.saturating_add(mesh.num_indices.saturating_mul(instances));
        if vertices > MAX_FBX_VERTICES {
            return Err(FbxError::limit(
                file,
                mesh.element.name.to_string(),
                format!(
                    "more than {MAX_FBX_VERTICES} vertices (polygon corners, counting each instance)"
                ),
            ));
        }
        if mesh.num_triangles == 0 || instances == 0 {
            continue;
        }
        if !mesh.cache_deformers.is_empty() {
            warnings.push(format!(
                "mesh '{}': {} geometry caches (external point-cache files) deform it; they are not read, the mesh is drawn without them",
                instance_name(mesh),
                mesh.cache_deformers.len()
            ));
        }
        let corners = Corners::of(mesh);
        let skin = match mesh.skin_deformers.first() {
            Some(deformer) => Some(read_skin(file, mesh, deformer, &corners, nodes, warnings)?),
            None => None,
        };
        let skin_index = skin.as_ref().map(|_| built.skins.len());
        if let Some((s, _)) = &skin {
            built.skins.push(s.clone());
        }
        for node in mesh.element.instances.iter() {
            let ctx = Placement {
                mesh,
                node,
                corners: &corners,
                material_of,
                default_material,
            };
            let (m, used_default, morphs) =
                ctx.mesh(nodes, skin_index, skin.as_ref().map(|s| &s.1));
            built.needs_default_material |= used_default;
            if !morphs.targets.is_empty() {
                built.morph_nodes.push(MorphNode {
                    node: nodes.bone(node),
                    sources: morphs.sources,
                    weights: morphs.weights,
                });
            }
            built.meshes.push(m);
        }
    }
    Ok(built)
}

/// The name a mesh is known by: its first instancing node's, else its own.
fn instance_name(mesh: &ufbx::Mesh) -> String {
    match mesh.element.instances.first() {
        Some(n) if !n.element.name.is_empty() => n.element.name.to_string(),
        _ => mesh.element.name.to_string(),
    }
}

/// The triangulated corners of a mesh, in material order: each entry is a ufbx index (a
/// polygon corner), three per triangle; `parts` the (material slot, first triangle,
/// triangles, first corner, corners) of each run of faces with one material.
pub(super) struct Corners {
    /// The ufbx index of each sinew vertex.
    pub index: Vec<u32>,
    /// Three sinew vertices per triangle.
    triangles: Vec<u32>,
    /// (material slot, first triangle, triangle count, first vertex, vertex count).
    parts: Vec<(usize, u32, u32, u32, u32)>,
}

impl Corners {
    fn of(mesh: &ufbx::Mesh) -> Self {
        let slots = mesh.materials.len().max(1);
        let slot_of = |f: usize| -> usize {
            mesh.face_material
                .get(f)
                .map_or(0, |&s| (s as usize).min(slots - 1))
        };
        let mut order: Vec<usize> = (0..mesh.faces.len()).collect();
        order.sort_by_key(|&f| slot_of(f));
        let mut out = Corners {
            index: Vec::with_capacity(mesh.num_indices),
            triangles: Vec::with_capacity(mesh.num_triangles * 3),
            parts: Vec::new(),
        };
        let mut scratch = vec![0u32; mesh.max_face_triangles * 3];
        for f in order {
            let face = mesh.faces[f];
            if face.num_indices < 3 {
                // Points and lines draw no triangle.
                continue;
            }
            let slot = slot_of(f);
            if out.parts.last().is_none_or(|p| p.0 != slot) {
                let (t, v) = (out.triangles.len() / 3, out.index.len());
                out.parts.push((slot, t as u32, 0, v as u32, 0));
            }
            let first = out.index.len() as u32;
            let n = mesh.triangulate_face(&mut scratch, face) as usize;
            for k in 0..face.num_indices {
                out.index.push(face.index_begin + k);
            }
            for &ix in &scratch[..3 * n] {
                out.triangles.push(first + (ix - face.index_begin));
            }
            let part = out.parts.last_mut().expect("pushed above");
            part.2 += n as u32;
            part.4 += face.num_indices;
        }
        out
    }
}

/// A skin and, per sinew vertex, its joints and weights (up to eight, largest first).
type SkinData = (Skin, Vec<([u16; 8], [f32; 8])>);

/// The skin of `deformer`: a joint per cluster with its geometry-to-bone matrix as the
/// inverse bind, and each corner's influences from its control point.
fn read_skin(
    file: &str,
    mesh: &ufbx::Mesh,
    deformer: &ufbx::SkinDeformer,
    corners: &Corners,
    nodes: &Nodes,
    warnings: &mut Vec<String>,
) -> Result<SkinData, FbxError> {
    if deformer.clusters.len() > u16::MAX as usize {
        return Err(FbxError::limit(
            file,
            mesh.element.name.to_string(),
            format!(
                "{} skin clusters: at most {} joints a skin",
                deformer.clusters.len(),
                u16::MAX
            ),
        ));
    }
    let mut skin = Skin {
        name: deformer.element.name.to_string(),
        joints: Vec::with_capacity(deformer.clusters.len()),
        inverse_binds: Vec::with_capacity(deformer.clusters.len()),
    };
    for c in deformer.clusters.iter() {
        skin.joints
            .push(c.bone_node.as_ref().map_or(0, |b| nodes.bone(b)));
        skin.inverse_binds.push(mat4(&c.geometry_to_bone));
    }
    let mut truncated = 0usize;
    let all_weights: &[ufbx::SkinWeight] = &deformer.weights;
    let mut influences: Vec<([u16; 8], [f32; 8])> = (corners.index.iter())
        .map(|&ix| {
            let cp = mesh.vertex_indices[ix as usize] as usize;
            let mut joints = [0u16; 8];
            let mut weights = [0f32; 8];
            if let Some(v) = deformer.vertices.get(cp) {
                let begin = (v.weight_begin as usize).min(all_weights.len());
                let end = (begin + v.num_weights as usize).min(all_weights.len());
                let list = &all_weights[begin..end];
                truncated += usize::from(list.len() > MAX_INFLUENCES);
                let kept = &list[..list.len().min(MAX_INFLUENCES)];
                let sum: f64 = kept.iter().map(|w| w.weight).sum();
                let scale = if list.len() > MAX_INFLUENCES && sum > 0.0 {
                    1.0 / sum
                } else {
                    1.0
                };
                for (k, w) in kept.iter().enumerate() {
                    joints[k] = w.cluster_index as u16;
                    weights[k] = (w.weight * scale) as f32;
                }
            }
            (joints, weights)
        })
        .collect();
    bind_unweighted(mesh, &mut skin, &mut influences, nodes);
    if truncated > 0 {
        warnings.push(format!(
            "mesh '{}': {truncated} vertices have more than {MAX_INFLUENCES} influences; the {MAX_INFLUENCES} largest are kept, renormalised",
            mesh.element.name
        ));
    }
    Ok((skin, influences))
}

/// Vertices the skin leaves without weight follow the mesh's node (as the tools draw them):
/// they get one more joint, that node, whose inverse bind takes geometry space to the node's.
fn bind_unweighted(
    mesh: &ufbx::Mesh,
    skin: &mut Skin,
    influences: &mut [([u16; 8], [f32; 8])],
    nodes: &Nodes,
) {
    let unweighted = |w: &[f32; 8]| w.iter().sum::<f32>() <= 0.0;
    let Some(node) = mesh.element.instances.first() else {
        return;
    };
    if !influences.iter().any(|(_, w)| unweighted(w)) {
        return;
    }
    let joint = skin.joints.len() as u16;
    skin.joints.push(nodes.bone(node));
    skin.inverse_binds.push(mat4(&node.geometry_to_node));
    for (j, w) in influences.iter_mut() {
        if unweighted(w) {
            *j = [joint, 0, 0, 0, 0, 0, 0, 0];
            *w = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        }
    }
}

/// One mesh placed at one of its instancing nodes.
struct Placement<'a> {
    mesh: &'a ufbx::Mesh,
    node: &'a ufbx::Node,
    corners: &'a Corners,
    material_of: &'a [usize],
    default_material: usize,
}

impl Placement<'_> {
    /// The sinew mesh, whether it uses the default material, and its blend shapes.
    fn mesh(
        &self,
        nodes: &Nodes,
        skin: Option<usize>,
        influences: Option<&Vec<([u16; 8], [f32; 8])>>,
    ) -> (Mesh, bool, Morphs) {
        let mesh = self.mesh;
        // A rigid mesh's positions are in its node's space (the geometry transform applied);
        // a skinned one's stay in geometry space, where the inverse binds start.
        let to_node = if skin.is_some() {
            Mat4::IDENTITY
        } else {
            mat4(&self.node.geometry_to_node)
        };
        let normal_matrix = Mat3::from_mat4(to_node).inverse().transpose();
        let corner = |ix: &u32| *ix as usize;
        let positions: Vec<Vec3> = (self.corners.index.iter().map(corner))
            .map(|ix| to_node.transform_point3(vec3(mesh.vertex_position[ix])))
            .collect();
        let normals: Vec<Vec3> = if mesh.vertex_normal.exists {
            (self.corners.index.iter().map(corner))
                .map(|ix| (normal_matrix * vec3(mesh.vertex_normal[ix])).normalize_or_zero())
                .collect()
        } else {
            vec![Vec3::Y; positions.len()]
        };
        let uvs: Vec<Vec2> = if mesh.vertex_uv.exists {
            (self.corners.index.iter().map(corner))
                .map(|ix| {
                    let uv = mesh.vertex_uv[ix];
                    Vec2::new(uv.x as f32, 1.0 - uv.y as f32)
                })
                .collect()
        } else {
            Vec::new()
        };
        // Colours as the file stores them (the tools that write FBX keep them unconverted);
        // a component that is not a finite number reads as 1 (no tint).
        let colors: Vec<Vec4> = if mesh.vertex_color.exists {
            let finite = |x: f64| if x.is_finite() { x as f32 } else { 1.0 };
            (self.corners.index.iter().map(corner))
                .map(|ix| {
                    let c = mesh.vertex_color[ix];
                    Vec4::new(finite(c.x), finite(c.y), finite(c.z), finite(c.w))
                })
                .collect()
        } else {
            Vec::new()
        };
        let tangents: Vec<Vec4> = if uvs.is_empty() {
            Vec::new()
        } else {
            sinew_offline::surface::tangents(&positions, &normals, &uvs, &self.corners.triangles)
        };
        let (subsets, used_default) = self.subsets();
        let morphs = read_morphs(mesh, self.corners, Mat3::from_mat4(to_node), normal_matrix);
        let (joints, weights, extra_joints, extra_weights) = split_influences(influences);
        let m = Mesh {
            name: if self.node.element.name.is_empty() {
                mesh.element.name.to_string()
            } else {
                self.node.element.name.to_string()
            },
            skin,
            positions: positions.into(),
            normals: normals.into(),
            tangents: tangents.into(),
            uvs: uvs.into(),
            colors: colors.into(),
            joints,
            weights,
            extra_joints,
            extra_weights,
            node: Some(nodes.bone(self.node)),
            source: None,
            indices: self.corners.triangles.clone().into(),
            subsets,
            morph_targets: morphs.targets.clone(),
            morph_weights: morphs.weights.clone(),
        };
        (m, used_default, morphs)
    }

    /// A subset per run of faces with one material (the node's own materials where it has
    /// them, else the mesh's).
    fn subsets(&self) -> (Vec<Subset>, bool) {
        let materials = if self.node.materials.is_empty() {
            &self.mesh.materials
        } else {
            &self.node.materials
        };
        let mut used_default = false;
        let subsets = (self.corners.parts.iter().enumerate())
            .map(
                |(id, &(slot, face_start, face_count, vertex_start, vertex_count))| {
                    let material = match materials.get(slot) {
                        Some(m) => self.material_of[m.element.typed_id as usize],
                        None => {
                            used_default = true;
                            self.default_material
                        }
                    };
                    Subset {
                        id: id as u32,
                        vertex_start,
                        vertex_count,
                        face_start,
                        face_count,
                        material,
                    }
                },
            )
            .collect();
        (subsets, used_default)
    }
}

/// Joints and weights of influences 1–4, then of 5–8 (empty when none has more than four).
type Influences = (
    Shared<[u16; 4]>,
    Shared<[f32; 4]>,
    Shared<[u16; 4]>,
    Shared<[f32; 4]>,
);

/// The first four influences and the next four (empty when no vertex has more than four).
fn split_influences(influences: Option<&Vec<([u16; 8], [f32; 8])>>) -> Influences {
    let Some(list) = influences else {
        return (
            Vec::new().into(),
            Vec::new().into(),
            Vec::new().into(),
            Vec::new().into(),
        );
    };
    let four = |a: &[u16; 8], from: usize| [a[from], a[from + 1], a[from + 2], a[from + 3]];
    let fourf = |a: &[f32; 8], from: usize| [a[from], a[from + 1], a[from + 2], a[from + 3]];
    let joints = list.iter().map(|(j, _)| four(j, 0)).collect();
    let weights = list.iter().map(|(_, w)| fourf(w, 0)).collect();
    if list.iter().all(|(_, w)| w[4] == 0.0) {
        return (joints, weights, Vec::new().into(), Vec::new().into());
    }
    let extra_joints = list.iter().map(|(j, _)| four(j, 4)).collect();
    let extra_weights = list.iter().map(|(_, w)| fourf(w, 4)).collect();
    (joints, weights, extra_joints, extra_weights)
}
