//! Triangle meshes with per-vertex skinning influences.

use glam::{Vec2, Vec3, Vec4};

/// A range of triangles drawn with one material (the M3D subset table).
///
/// Triangle indices are absolute vertex indices (not relative to `vertex_start`), as in the
/// book's demo.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Subset {
    /// The subset's id as stored in the file.
    pub id: u32,
    /// First vertex the subset uses.
    pub vertex_start: u32,
    /// Number of vertices the subset uses.
    pub vertex_count: u32,
    /// First triangle.
    pub face_start: u32,
    /// Number of triangles.
    pub face_count: u32,
    /// Index into the model's materials.
    pub material: usize,
}

/// A mesh in its bind pose, in the model's own space (see [`crate::Handedness`]).
///
/// Every per-vertex array has the same length, except that `tangents`, `uvs`, `joints` and
/// `weights` may be empty when the mesh has none. `joints[v][i]` indexes the joints of the
/// mesh's skin (not the skeleton's bones directly).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// The mesh's name.
    pub name: String,
    /// Skin (index into the model's skins) that deforms this mesh; `None` for a rigid mesh.
    pub skin: Option<usize>,
    /// Bind-pose positions.
    pub positions: Vec<Vec3>,
    /// Bind-pose normals.
    pub normals: Vec<Vec3>,
    /// Bind-pose tangents: xyz and the handedness sign w (kept even where the book drops it).
    pub tangents: Vec<Vec4>,
    /// Texture coordinates.
    pub uvs: Vec<Vec2>,
    /// Up to 4 joint indices per vertex (into the skin's joints); unused slots have weight 0.
    pub joints: Vec<[u16; 4]>,
    /// The 4 weights per vertex, as read from the file (skinning normalises a set whose sum is off).
    pub weights: Vec<[f32; 4]>,
    /// Influences 5..8 (glTF `JOINTS_1`/`WEIGHTS_1`); empty for at most 4 influences.
    pub extra_joints: Vec<[u16; 4]>,
    /// Weights of influences 5..8; empty or one per vertex.
    pub extra_weights: Vec<[f32; 4]>,
    /// Bone whose space the mesh's own positions are in (a glTF mesh node); `None` means
    /// model space (M3D). Skinned results are expressed in this bone's bind-free space.
    pub node: Option<usize>,
    /// Where the mesh came from in its file: glTF (node, mesh, primitive) indices.
    pub source: Option<[usize; 3]>,
    /// Triangle list, three absolute vertex indices per triangle.
    pub indices: Vec<u32>,
    /// Material ranges; empty means one range over the whole mesh with material 0.
    pub subsets: Vec<Subset>,
}

impl Mesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// True when the mesh carries skinning influences.
    pub fn is_skinned(&self) -> bool {
        !self.joints.is_empty()
    }

    /// Checks array lengths, index ranges and subset ranges; `joint_count` is the skin's
    /// joint count (0 for a rigid mesh). Returns a message naming the first problem.
    pub fn validate(&self, joint_count: usize, material_count: usize) -> Result<(), String> {
        let n = self.positions.len();
        let same = |what: &str, len: usize, optional: bool| {
            if len == n || (optional && len == 0) {
                Ok(())
            } else {
                Err(format!("{what}: {len} entries for {n} vertices"))
            }
        };
        same("normals", self.normals.len(), true)?;
        same("tangents", self.tangents.len(), true)?;
        same("uvs", self.uvs.len(), true)?;
        same("joints", self.joints.len(), true)?;
        same("weights", self.weights.len(), self.joints.is_empty())?;
        same("extra joints", self.extra_joints.len(), true)?;
        same(
            "extra weights",
            self.extra_weights.len(),
            self.extra_joints.is_empty(),
        )?;
        if !self.extra_joints.is_empty() && self.joints.is_empty() {
            return Err("extra joints without the first four".into());
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!(
                "{} indices is not a whole number of triangles",
                self.indices.len()
            ));
        }
        if let Some((i, v)) = self
            .indices
            .iter()
            .enumerate()
            .find(|(_, v)| **v as usize >= n)
        {
            return Err(format!(
                "triangle {}: vertex index {v} >= vertex count {n}",
                i / 3
            ));
        }
        let all = self
            .joints
            .iter()
            .zip(&self.weights)
            .chain(self.extra_joints.iter().zip(&self.extra_weights));
        for (i, (js, ws)) in all.enumerate() {
            let v = i % n.max(1);
            for (j, w) in js.iter().zip(ws) {
                if *j as usize >= joint_count {
                    return Err(format!(
                        "vertex {v}: joint index {j} >= joint count {joint_count}"
                    ));
                }
                if !w.is_finite() {
                    return Err(format!("vertex {v}: weight {w} is not finite"));
                }
            }
        }
        let faces = self.triangle_count() as u64;
        for (i, s) in self.subsets.iter().enumerate() {
            if s.vertex_start as u64 + s.vertex_count as u64 > n as u64 {
                return Err(format!(
                    "subset {i}: vertices {}+{} exceed {n}",
                    s.vertex_start, s.vertex_count
                ));
            }
            if s.face_start as u64 + s.face_count as u64 > faces {
                return Err(format!(
                    "subset {i}: faces {}+{} exceed {faces}",
                    s.face_start, s.face_count
                ));
            }
            if s.material >= material_count.max(1) {
                return Err(format!(
                    "subset {i}: material {} >= material count {material_count}",
                    s.material
                ));
            }
        }
        Ok(())
    }
}
