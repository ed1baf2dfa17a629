//! FastSkin (sorted, grouped) against the reference skinning job, vertex by vertex.

use glam::{Vec3, Vec4};
use sinew::fast_skin::FastSkin;
use sinew::{Frame, demo};

#[test]
fn fast_skin_matches_reference_on_every_vertex() {
    let m = demo::build();
    let mesh = &m.meshes[0];
    let mut portable = FastSkin::new(mesh);
    portable.force_portable();
    // Both kernels (AVX2 + FMA where this CPU has them, and the portable one) are checked.
    for fast in [FastSkin::new(mesh), portable] {
        check(&m, &fast);
    }
}

fn check(m: &sinew::Model, fast: &FastSkin) {
    let mesh = &m.meshes[0];
    assert_eq!(fast.len(), mesh.vertex_count());
    // Groups are ordered and cover everything.
    assert_eq!(fast.group_ends[4], mesh.vertex_count());
    assert!(fast.group_ends.windows(2).all(|w| w[0] <= w[1]));
    let mut frame = Frame::new(m);
    let mut out = fast.output();
    let mut file = vec![Vec3::ZERO; fast.len()];
    let mut file_n = vec![Vec3::ZERO; fast.len()];
    let mut file_t = vec![Vec4::ZERO; fast.len()];
    for (c, t) in [(0, 0.13f32), (0, 0.77), (1, 1.1)] {
        frame.evaluate(m, Some(c), t, false).unwrap();
        let palette = &frame.palettes[0];
        fast.skin_full(
            palette,
            0,
            &mut out.positions,
            &mut out.normals,
            &mut out.tangents,
        )
        .unwrap();
        fast.scatter(&out.positions, &mut file);
        fast.scatter(&out.normals, &mut file_n);
        fast.scatter(&out.tangents, &mut file_t);
        let r = &frame.skinned[0];
        for v in 0..fast.len() {
            assert!(
                (file[v] - r.positions[v]).abs().max_element() < 2e-6,
                "v{v}: {} vs {}",
                file[v],
                r.positions[v]
            );
            assert!((file_n[v] - r.normals[v]).abs().max_element() < 2e-6);
            assert!((file_t[v] - r.tangents[v]).abs().max_element() < 2e-6);
        }
        // Positions only, and in two halves (as two threads would), give the same numbers.
        let half = fast.len() / 2;
        let mut p = vec![Vec3::ZERO; fast.len()];
        let (a, b) = p.split_at_mut(half);
        fast.skin_positions(palette, 0, a).unwrap();
        fast.skin_positions(palette, half, b).unwrap();
        assert_eq!(p, out.positions);
    }
    // The sorted order with remapped indices draws the same triangles.
    let idx = fast.remap_indices(&mesh.indices);
    for (a, b) in idx.iter().zip(&mesh.indices) {
        assert_eq!(fast.order[*a as usize], *b);
    }
}

#[test]
fn fast_skin_rejects_a_short_palette() {
    let m = demo::build();
    let fast = FastSkin::new(&m.meshes[0]);
    let mut out = fast.output();
    assert!(
        fast.skin_positions(&[glam::Mat4::IDENTITY; 3], 0, &mut out.positions)
            .is_err()
    );
}
