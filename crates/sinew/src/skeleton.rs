//! The bone hierarchy: names, parent indices (parents before children) and the rest pose.

use std::collections::BinaryHeap;

use glam::Mat4;
use thiserror::Error;

use crate::transform::Transform;

/// Why a hierarchy was refused.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum SkeletonError {
    /// The per-bone arrays have different lengths.
    #[error(
        "skeleton arrays differ in length: {names} names, {parents} parents, {rest} rest transforms"
    )]
    Lengths {
        /// Number of names.
        names: usize,
        /// Number of parents.
        parents: usize,
        /// Number of rest transforms.
        rest: usize,
    },
    /// A parent index points past the last bone.
    #[error(
        "bone {bone} ('{name}'): parent index {parent} is out of range (the skeleton has {len} bones)"
    )]
    ParentOutOfRange {
        /// The bone.
        bone: usize,
        /// Its name.
        name: String,
        /// The bad parent index.
        parent: usize,
        /// Bone count.
        len: usize,
    },
    /// A bone's parent comes at or after the bone itself.
    #[error(
        "bone {bone} ('{name}'): parent {parent} does not come before it (parents must precede children)"
    )]
    ParentAfterChild {
        /// The bone.
        bone: usize,
        /// Its name.
        name: String,
        /// The parent index.
        parent: usize,
    },
    /// The parent links form a cycle.
    #[error("bone {bone} ('{name}') is part of a parent cycle")]
    Cycle {
        /// A bone in the cycle.
        bone: usize,
        /// Its name.
        name: String,
    },
    /// A rest transform holds NaN or infinity.
    #[error("bone {bone} ('{name}'): rest transform is not finite")]
    NotFinite {
        /// The bone.
        bone: usize,
        /// Its name.
        name: String,
    },
}

/// A bone hierarchy stored parents-before-children (`parents[k] < k`); any number of roots.
///
/// `rest[k]` is bone k's local (to-parent) transform in the rest pose: the pose a bone holds
/// when a clip has no track for it, and the pose sampled when no clip is chosen.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skeleton {
    /// Bone names, in bone order (not required to be unique).
    pub names: Vec<String>,
    /// Parent of each bone, `None` for a root; always smaller than the bone's own index.
    pub parents: Vec<Option<usize>>,
    /// Rest pose, one local (to-parent) transform per bone.
    pub rest: Vec<Transform>,
}

impl Skeleton {
    /// Builds a skeleton from bones already in parents-before-children order.
    pub fn new(
        names: Vec<String>,
        parents: Vec<Option<usize>>,
        rest: Vec<Transform>,
    ) -> Result<Self, SkeletonError> {
        let s = Self {
            names,
            parents,
            rest,
        };
        s.validate()?;
        Ok(s)
    }

    /// Number of bones.
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// True when there are no bones.
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// Checks lengths, parent ranges, order (parents before children, hence no cycles) and
    /// finiteness of the rest pose.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        let n = self.parents.len();
        if self.names.len() != n || self.rest.len() != n {
            return Err(SkeletonError::Lengths {
                names: self.names.len(),
                parents: n,
                rest: self.rest.len(),
            });
        }
        for (bone, parent) in self.parents.iter().enumerate() {
            if let Some(p) = *parent {
                let name = self.names[bone].clone();
                if p >= n {
                    return Err(SkeletonError::ParentOutOfRange {
                        bone,
                        name,
                        parent: p,
                        len: n,
                    });
                }
                if p >= bone {
                    return Err(SkeletonError::ParentAfterChild {
                        bone,
                        name,
                        parent: p,
                    });
                }
            }
            if !self.rest[bone].is_finite() {
                return Err(SkeletonError::NotFinite {
                    bone,
                    name: self.names[bone].clone(),
                });
            }
        }
        Ok(())
    }

    /// Index of the first bone with this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The first `max` bone names joined by commas ("…" when there are more), for messages.
    pub fn name_list(&self, max: usize) -> String {
        let mut s: Vec<&str> = self.names.iter().take(max).map(String::as_str).collect();
        if self.len() > max {
            s.push("…");
        }
        s.join(", ")
    }

    /// The direct children of every bone, each list in index order; O(bones) in all (build
    /// it once rather than scanning the parents per bone).
    pub fn child_lists(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.parents.len()];
        for (bone, parent) in self.parents.iter().enumerate() {
            if let Some(p) = parent.filter(|p| *p < out.len()) {
                out[p].push(bone);
            }
        }
        out
    }

    /// Number of ancestors of a bone (0 for a root). On parents that break the skeleton's
    /// order (a cycle put in by hand), it stops after as many steps as there are bones.
    pub fn depth(&self, mut bone: usize) -> usize {
        let mut d = 0;
        while let Some(p) = self.parents.get(bone).copied().flatten() {
            if d >= self.parents.len() {
                break;
            }
            bone = p;
            d += 1;
        }
        d
    }

    /// Rest pose (local transforms) implied by bind-pose inverse-bind matrices.
    ///
    /// `inverse_binds[k]` maps model (bind) space to bone k's space (column vectors), so the
    /// bind-pose to-root matrix is its inverse, and the local transform is
    /// `inverse(to_root[parent]) * to_root[k]`, decomposed into T, R, S.
    pub fn rest_from_inverse_binds(
        parents: &[Option<usize>],
        inverse_binds: &[Mat4],
    ) -> Vec<Transform> {
        let to_root: Vec<Mat4> = inverse_binds.iter().map(|m| m.inverse()).collect();
        parents
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let local = match p {
                    Some(p) if *p < to_root.len() => to_root[*p].inverse() * to_root[k],
                    _ => to_root[k],
                };
                Transform::from_mat4(&local)
            })
            .collect()
    }
}

/// Editable bone list in any order; [`SkeletonBuilder::build`] sorts it parents-first.
#[derive(Clone, Debug, Default)]
pub struct SkeletonBuilder {
    names: Vec<String>,
    parents: Vec<Option<usize>>,
    rest: Vec<Transform>,
}

impl SkeletonBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a bone; `parent` indexes the bones in the order they were added. Returns its index.
    pub fn add(
        &mut self,
        name: impl Into<String>,
        parent: Option<usize>,
        rest: Transform,
    ) -> usize {
        self.names.push(name.into());
        self.parents.push(parent);
        self.rest.push(rest);
        self.names.len() - 1
    }

    /// Sorts the bones parents-before-children (stable: an already sorted list keeps its
    /// order) and returns the skeleton with the remap table `new_index[old_index]`.
    ///
    /// Fails on an out-of-range parent or a cycle.
    pub fn build(self) -> Result<(Skeleton, Vec<usize>), SkeletonError> {
        let n = self.parents.len();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut ready = BinaryHeap::new();
        for (bone, parent) in self.parents.iter().enumerate() {
            match *parent {
                None => ready.push(std::cmp::Reverse(bone)),
                Some(p) if p >= n => {
                    return Err(SkeletonError::ParentOutOfRange {
                        bone,
                        name: self.names[bone].clone(),
                        parent: p,
                        len: n,
                    });
                }
                Some(p) => children[p].push(bone),
            }
        }
        let mut order = Vec::with_capacity(n);
        while let Some(std::cmp::Reverse(b)) = ready.pop() {
            order.push(b);
            for &c in &children[b] {
                ready.push(std::cmp::Reverse(c));
            }
        }
        if order.len() < n {
            let mut placed = vec![false; n];
            for &b in &order {
                placed[b] = true;
            }
            // Every unplaced bone has a parent (roots are placed); walking up n steps from
            // one of them must end inside the cycle.
            let mut bone = placed.iter().position(|p| !p).unwrap_or(0);
            for _ in 0..n {
                bone = self.parents[bone].unwrap_or(bone);
            }
            return Err(SkeletonError::Cycle {
                bone,
                name: self.names[bone].clone(),
            });
        }
        let mut remap = vec![0; n];
        for (new, &old) in order.iter().enumerate() {
            remap[old] = new;
        }
        let skeleton = Skeleton::new(
            order.iter().map(|&o| self.names[o].clone()).collect(),
            order
                .iter()
                .map(|&o| self.parents[o].map(|p| remap[p]))
                .collect(),
            order.iter().map(|&o| self.rest[o]).collect(),
        )?;
        Ok((skeleton, remap))
    }
}
