//! The scene's nodes as sinew's skeleton: every node a bone, parents first.

use sinew::{Skeleton, Transform};

use super::FbxError;
use super::scene::{quat, vec3};

/// The skeleton and where each node of the scene went.
pub(super) struct Nodes {
    /// Every node, parents before children, ufbx's root first.
    pub skeleton: Skeleton,
    /// The bone of each node, by the node's `typed_id` (its index in `scene.nodes`).
    pub bone_of: Vec<usize>,
}

impl Nodes {
    /// The bone of `node`.
    pub fn bone(&self, node: &ufbx::Node) -> usize {
        self.bone_of[node.element.typed_id as usize]
    }
}

/// Walks the node tree from the root, depth first, into bones in that order.
pub(super) fn read_nodes(file: &str, scene: &ufbx::Scene) -> Result<Nodes, FbxError> {
    let count = scene.nodes.len();
    let mut bone_of = vec![usize::MAX; count];
    let (mut names, mut parents, mut rest) = (Vec::new(), Vec::new(), Vec::new());
    // (node, parent bone); children pushed in reverse so they come out in file order.
    let mut stack: Vec<(&ufbx::Node, Option<usize>)> = vec![(&*scene.root_node, None)];
    while let Some((node, parent)) = stack.pop() {
        let id = node.element.typed_id as usize;
        if id >= count || bone_of[id] != usize::MAX {
            return Err(FbxError::invalid(
                file,
                node.element.name.to_string(),
                "a node reached twice (the node tree has a cycle)",
            ));
        }
        let bone = names.len();
        bone_of[id] = bone;
        names.push(node_name(node, bone));
        parents.push(parent);
        rest.push(local_transform(&node.local_transform));
        for child in node.children.iter().rev() {
            stack.push((&**child, Some(bone)));
        }
    }
    // Nodes outside the root's tree (ufbx keeps every node under it): placed at the root.
    for node in scene.nodes.iter() {
        let id = node.element.typed_id as usize;
        if bone_of[id] == usize::MAX {
            bone_of[id] = names.len();
            names.push(node_name(node, names.len()));
            parents.push(Some(0));
            rest.push(local_transform(&node.local_transform));
        }
    }
    Ok(Nodes {
        skeleton: Skeleton {
            names,
            parents,
            rest,
        },
        bone_of,
    })
}

/// The node's name; `RootNode` for ufbx's root, `node{N}` for an unnamed one.
fn node_name(node: &ufbx::Node, bone: usize) -> String {
    if node.is_root {
        "RootNode".into()
    } else if node.element.name.is_empty() {
        format!("node{bone}")
    } else {
        node.element.name.to_string()
    }
}

/// ufbx's local TRS (pivots folded in) as a sinew transform.
pub(super) fn local_transform(t: &ufbx::Transform) -> Transform {
    Transform {
        translation: vec3(t.translation),
        rotation: quat(t.rotation).normalize(),
        scale: vec3(t.scale),
    }
}
