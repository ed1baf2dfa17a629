//! glTF nodes and skins: every node as a bone (parents first), every skin's joints and
//! inverse binds.

use glam::{Mat4, Quat, Vec3};
use sinew::skeleton::SkeletonBuilder;
use sinew::{Skeleton, Skin, Transform};

use super::accessor::Buffers;
use super::{GltfError, GltfErrorKind};

/// Every node as a bone, parents first: the skeleton, the new index of each node (`remap`)
/// and the node of each bone (`bone_nodes`). A node graph that is not a forest is refused.
pub(super) fn read_skeleton(
    name: &str,
    doc: &gltf::Document,
) -> Result<(Skeleton, Vec<usize>, Vec<usize>), GltfError> {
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
    Ok((skeleton, remap, bone_nodes))
}

/// Every skin: its joints (as bones) and inverse binds (identity where the file has none).
pub(super) fn read_skins(
    name: &str,
    doc: &gltf::Document,
    buf: &Buffers,
    remap: &[usize],
) -> Result<Vec<Skin>, GltfError> {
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
    Ok(skins)
}
