//! The node tree: bone k is node k; meshes are placed at their node (model-space meshes on
//! a new root, meshes of another skin on a new child) and grouped into glTF meshes.

use serde_json::{Value, json};

/// The nodes, their children and roots, and the glTF meshes placed at them.
pub(super) struct Scene {
    nodes: Vec<Value>,
    children: Vec<Vec<usize>>,
    roots: Vec<usize>,
    /// Each still carries `skin_tmp`, the skin of its primitives, until [`Scene::finish`].
    meshes: Vec<Value>,
    mesh_of_node: Vec<Option<usize>>,
}

impl Scene {
    /// One node per bone, with its rest transform.
    pub(super) fn of_skeleton(s: &sinew::Skeleton) -> Self {
        let nodes: Vec<Value> = (0..s.len())
            .map(|b| {
                let r = s.rest[b];
                json!({"name": s.names[b], "translation": r.translation.to_array(), "rotation": r.rotation.to_array(), "scale": r.scale.to_array()})
            })
            .collect();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); s.len()];
        let mut roots: Vec<usize> = Vec::new();
        for (b, p) in s.parents.iter().enumerate() {
            match p {
                Some(p) => children[*p].push(b),
                None => roots.push(b),
            }
        }
        Self {
            nodes,
            children,
            roots,
            meshes: Vec::new(),
            mesh_of_node: vec![None; s.len()],
        }
    }

    /// Places the primitives `prims` of `m` at its node: added to the glTF mesh already
    /// there when its skin is the same, else a new glTF mesh.
    pub(super) fn place(&mut self, m: &sinew::Mesh, prims: Vec<Value>) {
        let node = match m.node {
            Some(n) => n,
            None => self.new_root(&m.name),
        };
        let node = self.node_for_skin(node, m);
        match self.mesh_of_node[node] {
            Some(gm) => {
                self.meshes[gm]["primitives"]
                    .as_array_mut()
                    .unwrap()
                    .extend(prims);
            }
            None => self.add_mesh(node, m, prims),
        }
    }

    /// A new root node named `name` (for a mesh in model space).
    fn new_root(&mut self, name: &str) -> usize {
        self.nodes.push(json!({ "name": name }));
        self.children.push(Vec::new());
        self.mesh_of_node.push(None);
        self.roots.push(self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// `node`, or a new child of it when `node` holds a mesh of another skin than `m`'s.
    fn node_for_skin(&mut self, node: usize, m: &sinew::Mesh) -> usize {
        // A node holds one mesh with one skin: a mesh with another skin (or none) goes on a
        // new child node with the identity transform, which is the same space.
        match self.mesh_of_node[node] {
            Some(gm) if self.meshes[gm]["skin_tmp"] != json!(m.skin) => {
                self.nodes
                    .push(json!({"name": format!("{}.{}", m.name, self.nodes.len())}));
                self.children.push(Vec::new());
                self.mesh_of_node.push(None);
                let child = self.nodes.len() - 1;
                self.children[node].push(child);
                child
            }
            _ => node,
        }
    }

    /// A new glTF mesh of `prims` at `node` (with `m`'s morph weights and target names, and
    /// its skin on the node).
    fn add_mesh(&mut self, node: usize, m: &sinew::Mesh, prims: Vec<Value>) {
        self.meshes.push(
            json!({"name": gltf_mesh_name(&m.name), "primitives": prims, "skin_tmp": m.skin}),
        );

        if !m.morph_targets.is_empty() {
            let gm = self.meshes.last_mut().expect("pushed above");
            let mut w = m.morph_weights.clone();
            w.resize(m.morph_targets.len(), 0.0);
            gm["weights"] = json!(w);
            if m.morph_targets.iter().any(|t| !t.name.is_empty()) {
                let names: Vec<&str> = m.morph_targets.iter().map(|t| t.name.as_str()).collect();
                gm["extras"] = json!({ "targetNames": names });
            }
        }
        self.mesh_of_node[node] = Some(self.meshes.len() - 1);
        self.nodes[node]["mesh"] = json!(self.meshes.len() - 1);
        if let Some(sk) = m.skin {
            self.nodes[node]["skin"] = json!(sk);
        }
    }

    /// Puts the skeleton's roots under one new root node (the identity, so nothing moves)
    /// where a skin's joints hang from more than one of them: glTF asks that a skin's joints
    /// have a common root (an M3D's rigid parts bound to separate bones have none).
    pub(super) fn join_roots(&mut self, skeleton: &sinew::Skeleton, skins: &[sinew::Skin]) {
        let mut root: Vec<usize> = (0..skeleton.len()).collect();
        for (b, p) in skeleton.parents.iter().enumerate() {
            if let Some(p) = *p {
                root[b] = root.get(p).copied().unwrap_or(b);
            }
        }
        let split = skins.iter().any(|s| {
            let mut roots = s.joints.iter().filter_map(|j| root.get(*j));
            let first = roots.next();
            roots.any(|r| Some(r) != first)
        });
        if !split {
            return;
        }
        let bone_roots: Vec<usize> = self
            .roots
            .iter()
            .copied()
            .filter(|r| *r < skeleton.len())
            .collect();
        self.nodes.push(json!({ "name": "root" }));
        self.children.push(bone_roots);
        self.mesh_of_node.push(None);
        let joined = self.nodes.len() - 1;
        self.roots.retain(|r| *r >= skeleton.len());
        self.roots.insert(0, joined);
    }

    /// The nodes (with their children), the root nodes and the glTF meshes.
    pub(super) fn finish(mut self) -> (Vec<Value>, Vec<usize>, Vec<Value>) {
        for m in &mut self.meshes {
            m.as_object_mut().unwrap().remove("skin_tmp");
        }
        for (n, c) in self.children.iter().enumerate() {
            if !c.is_empty() {
                self.nodes[n]["children"] = json!(c);
            }
        }
        (self.nodes, self.roots, self.meshes)
    }
}

/// The glTF mesh name of a mesh: its name less the `#k` that glTF import adds to tell a
/// mesh's primitives apart (`Torso#1` is primitive 1 of the glTF mesh `Torso`).
fn gltf_mesh_name(name: &str) -> &str {
    match name.rsplit_once('#') {
        Some((base, k))
            if !base.is_empty() && !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()) =>
        {
            base
        }
        _ => name,
    }
}
