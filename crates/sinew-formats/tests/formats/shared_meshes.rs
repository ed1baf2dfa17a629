//! A glTF mesh placed at many nodes is decoded once: the nodes' meshes share its arrays, the
//! GLB export writes its accessors once, and a re-import shares them again.

use sinew::Shared;
use sinew_formats::{read_gltf, write_glb};

/// tiny.glb with its first mesh also placed at `copies` new root nodes.
fn many_nodes(copies: usize) -> Vec<u8> {
    let glb = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny.glb")).unwrap();
    let jlen = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut j: serde_json::Value = serde_json::from_slice(&glb[20..20 + jlen]).unwrap();
    let bin = &glb[28 + jlen..];
    let first = j["nodes"].as_array().unwrap().len();
    // The same skin as the node that already places mesh 0.
    let skin = j["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["mesh"] == 0)
        .map(|n| n["skin"].clone())
        .unwrap();
    for i in 0..copies {
        let mut node = serde_json::json!({"mesh": 0, "translation": [i as f32, 0.0, 0.0]});
        if !skin.is_null() {
            node["skin"] = skin.clone();
        }
        j["nodes"].as_array_mut().unwrap().push(node);
        j["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!(first + i));
    }
    let mut js = serde_json::to_vec(&j).unwrap();
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

#[test]
fn one_mesh_at_a_thousand_nodes_is_decoded_and_written_once() {
    let one = read_gltf("one.glb", &many_nodes(0), None).unwrap();
    let bytes = many_nodes(1000);
    let m = read_gltf("many.glb", &bytes, None).unwrap();
    // Primitive 0 of mesh 0, at each node that places it.
    let prim0 = |m: &sinew::Model| -> Vec<sinew::Mesh> {
        m.meshes
            .iter()
            .filter(|x| x.source.is_some_and(|s| s[1] == 0 && s[2] == 0))
            .cloned()
            .collect()
    };
    let per_node = one
        .meshes
        .iter()
        .filter(|x| x.source.unwrap()[1] == 0)
        .count();
    assert_eq!(m.meshes.len(), one.meshes.len() + 1000 * per_node);
    let placed = prim0(&m);
    assert_eq!(placed.len(), 1001);
    for x in &placed {
        assert!(Shared::ptr_eq(&x.positions, &placed[0].positions));
        assert!(Shared::ptr_eq(&x.indices, &placed[0].indices));
    }
    // Each placement is at its own node.
    let nodes: std::collections::HashSet<_> = placed.iter().map(|x| x.node).collect();
    assert_eq!(nodes.len(), placed.len());
    // The export writes the vertex data once: no accessor and no buffer byte per copy.
    let glb = write_glb(&m, &mut Vec::new()).unwrap();
    let single = write_glb(&one, &mut Vec::new()).unwrap();
    let json = |g: &[u8]| -> serde_json::Value {
        let jlen = u32::from_le_bytes(g[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&g[20..20 + jlen]).unwrap()
    };
    let (jm, j1) = (json(&glb), json(&single));
    assert_eq!(
        jm["accessors"].as_array().unwrap().len(),
        j1["accessors"].as_array().unwrap().len()
    );
    assert_eq!(
        jm["buffers"][0]["byteLength"],
        j1["buffers"][0]["byteLength"]
    );
    let back = read_gltf("back.glb", &glb, None).unwrap();
    let again: Vec<&sinew::Mesh> = back
        .meshes
        .iter()
        .filter(|x| Shared::ptr_eq(&x.positions, &back.meshes[0].positions))
        .collect();
    assert_eq!(again.len(), 1001);
    // Writing through one placement copies it first: the others keep their data.
    let mut m2 = m.clone();
    let before = m2.meshes[1].positions[0];
    m2.meshes[0].positions[0] += glam::Vec3::ONE;
    assert_eq!(m2.meshes[1].positions[0], before);
}
