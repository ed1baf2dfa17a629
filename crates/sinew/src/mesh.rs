//! Triangle meshes with per-vertex skinning influences.

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};

use crate::morph::{MAX_MORPH_TARGETS, MorphTarget};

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

/// A per-vertex (or index) array that meshes holding the same data share: a glTF mesh placed
/// at many nodes is decoded once. Cloning is O(1); writing through it copies the array first
/// if another mesh shares it (copy on write), so it reads and writes like the `Vec` it holds.
#[derive(Clone, Default)]
pub struct Shared<T>(Arc<Vec<T>>);

impl<T> Shared<T> {
    /// True when `a` and `b` are the same array (not merely equal).
    pub fn ptr_eq(a: &Self, b: &Self) -> bool {
        Arc::ptr_eq(&a.0, &b.0)
    }

    /// An address identifying the shared array (for caches keyed by it).
    pub fn id(&self) -> usize {
        Arc::as_ptr(&self.0) as usize
    }
}

impl<T> std::ops::Deref for Shared<T> {
    type Target = Vec<T>;
    fn deref(&self) -> &Vec<T> {
        &self.0
    }
}

impl<T: Clone> std::ops::DerefMut for Shared<T> {
    fn deref_mut(&mut self) -> &mut Vec<T> {
        Arc::make_mut(&mut self.0)
    }
}

impl<T> From<Vec<T>> for Shared<T> {
    fn from(v: Vec<T>) -> Self {
        Self(Arc::new(v))
    }
}

impl<T> FromIterator<T> for Shared<T> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        Self(Arc::new(iter.into_iter().collect()))
    }
}

impl<'a, T> IntoIterator for &'a Shared<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl<T: PartialEq> PartialEq for Shared<T> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0 == other.0
    }
}

impl<T: std::fmt::Debug> std::fmt::Debug for Shared<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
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
    pub positions: Shared<Vec3>,
    /// Bind-pose normals.
    pub normals: Shared<Vec3>,
    /// Bind-pose tangents: xyz and the handedness sign w (kept even where the book drops it).
    pub tangents: Shared<Vec4>,
    /// Texture coordinates.
    pub uvs: Shared<Vec2>,
    /// Vertex colours, linear RGBA multiplying the material's base colour (glTF `COLOR_0`,
    /// FBX's first colour layer); empty when the mesh has none.
    pub colors: Shared<Vec4>,
    /// Up to 4 joint indices per vertex (into the skin's joints); unused slots have weight 0.
    pub joints: Shared<[u16; 4]>,
    /// The 4 weights per vertex, as read from the file (skinning normalises a set whose sum is off).
    pub weights: Shared<[f32; 4]>,
    /// Influences 5..8 (glTF `JOINTS_1`/`WEIGHTS_1`); empty for at most 4 influences.
    pub extra_joints: Shared<[u16; 4]>,
    /// Weights of influences 5..8; empty or one per vertex.
    pub extra_weights: Shared<[f32; 4]>,
    /// Bone whose space the mesh's own positions are in (a glTF mesh node); `None` means
    /// model space (M3D). Skinned results are expressed in this bone's bind-free space.
    pub node: Option<usize>,
    /// Where the mesh came from in its file: glTF (node, mesh, primitive) indices.
    pub source: Option<[usize; 3]>,
    /// Triangle list, three absolute vertex indices per triangle.
    pub indices: Shared<u32>,
    /// Material ranges; empty means one range over the whole mesh with material 0.
    pub subsets: Vec<Subset>,
    /// Blend shapes, applied to the bind pose before skinning (see [`crate::morph`]).
    pub morph_targets: Vec<MorphTarget>,
    /// Default weight of each morph target (glTF `mesh.weights`, or the node's); empty or
    /// one per target (missing weights are 0).
    pub morph_weights: Vec<f32>,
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

    /// The material ranges to draw: the subsets, or one range over the whole mesh with
    /// material 0 when it has none.
    pub fn draw_subsets(&self) -> std::borrow::Cow<'_, [Subset]> {
        if self.subsets.is_empty() {
            std::borrow::Cow::Owned(vec![Subset {
                id: 0,
                vertex_start: 0,
                vertex_count: self.vertex_count() as u32,
                face_start: 0,
                face_count: self.triangle_count() as u32,
                material: 0,
            }])
        } else {
            std::borrow::Cow::Borrowed(&self.subsets)
        }
    }

    /// Identifies the mesh's shared arrays ([`Shared::id`] of each, in field order): meshes
    /// with equal keys hold the very same data (caches of uploads and exports key on it).
    pub fn data_key(&self) -> [usize; 10] {
        [
            self.positions.id(),
            self.normals.id(),
            self.tangents.id(),
            self.uvs.id(),
            self.colors.id(),
            self.joints.id(),
            self.weights.id(),
            self.extra_joints.id(),
            self.extra_weights.id(),
            self.indices.id(),
        ]
    }

    /// True when the mesh carries skinning influences.
    pub fn is_skinned(&self) -> bool {
        !self.joints.is_empty()
    }

    /// Checks array lengths, index ranges and subset ranges; `joint_count` is the skin's
    /// joint count (0 for a rigid mesh). Names the first problem.
    pub fn validate(&self, joint_count: usize, material_count: usize) -> Result<(), MeshError> {
        self.check_lengths()?;
        self.check_indices()?;
        self.check_influences(joint_count)?;
        self.check_morph()?;
        self.check_subsets(material_count)
    }

    /// Every per-vertex array as long as the positions (or empty where it may be).
    fn check_lengths(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        let same = |what: &'static str, len: usize, optional: bool| {
            if len == n || (optional && len == 0) {
                Ok(())
            } else {
                Err(MeshError::Length {
                    what,
                    len,
                    vertices: n,
                })
            }
        };
        same("normals", self.normals.len(), true)?;
        same("tangents", self.tangents.len(), true)?;
        same("uvs", self.uvs.len(), true)?;
        same("colors", self.colors.len(), true)?;
        same("joints", self.joints.len(), true)?;
        same("weights", self.weights.len(), self.joints.is_empty())?;
        same("extra joints", self.extra_joints.len(), true)?;
        same(
            "extra weights",
            self.extra_weights.len(),
            self.extra_joints.is_empty(),
        )?;
        if !self.extra_joints.is_empty() && self.joints.is_empty() {
            return Err(MeshError::ExtraWithoutFirst);
        }
        Ok(())
    }

    /// Whole triangles, each index naming a vertex.
    fn check_indices(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        if !self.indices.len().is_multiple_of(3) {
            return Err(MeshError::PartialTriangle {
                indices: self.indices.len(),
            });
        }
        if let Some((i, v)) = self
            .indices
            .iter()
            .enumerate()
            .find(|(_, v)| **v as usize >= n)
        {
            return Err(MeshError::IndexOutOfRange {
                triangle: i / 3,
                index: *v,
                vertices: n,
            });
        }
        Ok(())
    }

    /// Every influence (the first four, then 5..8) naming one of the skin's `joint_count`
    /// joints with a finite weight.
    fn check_influences(&self, joint_count: usize) -> Result<(), MeshError> {
        let n = self.positions.len();
        let all = self
            .joints
            .iter()
            .zip(&self.weights)
            .chain(self.extra_joints.iter().zip(&self.extra_weights));
        for (i, (js, ws)) in all.enumerate() {
            let vertex = i % n.max(1);
            for (j, w) in js.iter().zip(ws) {
                if *j as usize >= joint_count {
                    return Err(MeshError::JointOutOfRange {
                        vertex,
                        joint: *j,
                        joints: joint_count,
                    });
                }
                if !w.is_finite() {
                    return Err(MeshError::WeightNotFinite { vertex, weight: *w });
                }
            }
        }
        Ok(())
    }

    /// The morph targets: not too many, their default weights, and every target's offsets
    /// (one per vertex or none, finite).
    fn check_morph(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        if self.morph_targets.len() > MAX_MORPH_TARGETS {
            return Err(MeshError::Morph {
                target: self.morph_targets.len(),
                problem: format!("more than {MAX_MORPH_TARGETS} morph targets"),
            });
        }
        if self.morph_weights.len() > self.morph_targets.len()
            || !self.morph_weights.iter().all(|w| w.is_finite())
        {
            return Err(MeshError::Morph {
                target: 0,
                problem: format!(
                    "{} default weights for {} targets (or one not finite)",
                    self.morph_weights.len(),
                    self.morph_targets.len()
                ),
            });
        }
        for (target, t) in self.morph_targets.iter().enumerate() {
            for (what, len, finite) in [
                (
                    "positions",
                    t.positions.len(),
                    t.positions.iter().all(|v| v.is_finite()),
                ),
                (
                    "normals",
                    t.normals.len(),
                    t.normals.iter().all(|v| v.is_finite()),
                ),
                (
                    "tangents",
                    t.tangents.len(),
                    t.tangents.iter().all(|v| v.is_finite()),
                ),
            ] {
                if len != 0 && len != n {
                    return Err(MeshError::Morph {
                        target,
                        problem: format!("{len} {what} offsets for {n} vertices"),
                    });
                }
                if !finite {
                    return Err(MeshError::Morph {
                        target,
                        problem: format!("{what} offsets not finite"),
                    });
                }
            }
        }
        Ok(())
    }

    /// Every subset's vertex and face ranges inside the mesh, and its material one of the
    /// model's `material_count` (or 0 when there are none).
    fn check_subsets(&self, material_count: usize) -> Result<(), MeshError> {
        let n = self.positions.len();
        let faces = self.triangle_count() as u64;
        for (subset, s) in self.subsets.iter().enumerate() {
            if s.vertex_start as u64 + s.vertex_count as u64 > n as u64 {
                return Err(MeshError::SubsetVertices {
                    subset,
                    start: s.vertex_start,
                    count: s.vertex_count,
                    vertices: n,
                });
            }
            if s.face_start as u64 + s.face_count as u64 > faces {
                return Err(MeshError::SubsetFaces {
                    subset,
                    start: s.face_start,
                    count: s.face_count,
                    faces,
                });
            }
            if s.material >= material_count.max(1) {
                return Err(MeshError::SubsetMaterial {
                    subset,
                    material: s.material,
                    materials: material_count,
                });
            }
        }
        Ok(())
    }
}

/// What is wrong with a mesh, and where.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MeshError {
    /// A vertex array's length differs from the position count.
    #[error("{what}: {len} entries for {vertices} vertices")]
    Length {
        /// Which array.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The vertex (position) count.
        vertices: usize,
    },
    /// Influences 5..8 without the first four.
    #[error("extra joints without the first four")]
    ExtraWithoutFirst,
    /// The mesh is placed at a bone past the skeleton's end.
    #[error("placed at node (bone) {node}, but the skeleton has {bones} bones")]
    NodeOutOfRange {
        /// The mesh's node.
        node: usize,
        /// The bone count.
        bones: usize,
    },
    /// The index count is not a multiple of 3.
    #[error("{indices} indices is not a whole number of triangles")]
    PartialTriangle {
        /// The index count.
        indices: usize,
    },
    /// A triangle refers to a vertex past the end.
    #[error("triangle {triangle}: vertex index {index} >= vertex count {vertices}")]
    IndexOutOfRange {
        /// Triangle number.
        triangle: usize,
        /// The index.
        index: u32,
        /// The vertex count.
        vertices: usize,
    },
    /// A vertex refers to a joint past the skin's end.
    #[error("vertex {vertex}: joint index {joint} >= joint count {joints}")]
    JointOutOfRange {
        /// The vertex.
        vertex: usize,
        /// The joint index.
        joint: u16,
        /// The skin's joint count.
        joints: usize,
    },
    /// A blend weight is NaN or infinite.
    #[error("vertex {vertex}: weight {weight} is not finite")]
    WeightNotFinite {
        /// The vertex.
        vertex: usize,
        /// The weight.
        weight: f32,
    },
    /// A subset's vertex range runs past the end.
    #[error("subset {subset}: vertices {start}+{count} exceed {vertices}")]
    SubsetVertices {
        /// Subset index.
        subset: usize,
        /// First vertex.
        start: u32,
        /// Vertex count.
        count: u32,
        /// The mesh's vertex count.
        vertices: usize,
    },
    /// A subset's face range runs past the end.
    #[error("subset {subset}: faces {start}+{count} exceed {faces}")]
    SubsetFaces {
        /// Subset index.
        subset: usize,
        /// First face.
        start: u32,
        /// Face count.
        count: u32,
        /// The mesh's face count.
        faces: u64,
    },
    /// A subset's material does not exist.
    #[error("subset {subset}: material {material} >= material count {materials}")]
    SubsetMaterial {
        /// Subset index.
        subset: usize,
        /// Its material.
        material: usize,
        /// Materials in the model.
        materials: usize,
    },
    /// A morph target does not fit the mesh.
    #[error("morph target {target}: {problem}")]
    Morph {
        /// Target index.
        target: usize,
        /// What is wrong.
        problem: String,
    },
    /// The mesh names a skin the model lacks.
    #[error("skin {0} does not exist")]
    NoSuchSkin(usize),
    /// The mesh has joints but no skin.
    #[error("has joints but no skin")]
    JointsWithoutSkin,
}
