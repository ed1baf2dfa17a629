//! FastSkin (sorted, grouped) against the reference skinning job, vertex by vertex.

use glam::{Vec3, Vec4};
use sinew::Character;
use sinew::fast_skin::FastSkin;
use sinew_offline::demo;

use sinew_reference::chain as reference;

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
    let mut out = fast.output();
    let mut file = vec![Vec3::ZERO; fast.len()];
    let mut file_n = vec![Vec3::ZERO; fast.len()];
    let mut file_t = vec![Vec4::ZERO; fast.len()];
    let mut in_order = sinew::skin::SkinnedVertices::for_mesh(mesh);
    for (c, t) in [(0, 0.13f32), (0, 0.77), (1, 1.1)] {
        let r = reference::evaluate(m, Some(c), t, false);
        let palette = &r.palettes[0];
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
        // Written straight in the mesh's order: the same numbers as the scatter.
        fast.skin_mesh_order(palette, &mut in_order).unwrap();
        assert_eq!(in_order.positions, file);
        assert_eq!(in_order.normals, file_n);
        assert_eq!(in_order.tangents, file_t);
        let r = &r.skinned[0];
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

#[test]
fn the_simd_kernel_runs_where_the_cpu_has_it() {
    let m = demo::build();
    let fast = FastSkin::new(&m.meshes[0]);
    #[cfg(target_arch = "x86_64")]
    let has =
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let has = false;
    assert_eq!(
        fast.uses_simd(),
        has,
        "AVX2+FMA detected: {has}, but the SIMD kernel in use: {}",
        fast.uses_simd()
    );
    // CI runs on x86-64 machines with AVX2: there the SIMD kernel must be what was tested.
    if std::env::var("CI").is_ok_and(|v| v == "true") && cfg!(target_arch = "x86_64") {
        assert!(
            fast.uses_simd(),
            "CI machine without AVX2+FMA: the SIMD kernel went untested"
        );
    }
}

#[test]
fn a_start_that_would_wrap_is_an_error() {
    let m = demo::build();
    let fast = FastSkin::new(&m.meshes[0]);
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, Some(0), 0.2, false).unwrap();
    let mut out = vec![Vec3::ZERO; 2];
    for start in [usize::MAX, usize::MAX - 1, fast.len(), fast.len() - 1] {
        assert!(
            fast.skin_positions(&frame.palettes[0], start, &mut out)
                .is_err(),
            "start {start} accepted"
        );
    }
}

/// The demo with 8 influences on every third vertex (weights 0.3 0.2 0.1 0.1 | 0.1 0.1 0.05
/// 0.05, over eight different joints) and more than 4 on none of the rest.
fn eight_influence_demo() -> sinew::Model {
    let mut m = demo::build();
    let bones = m.skins[0].joints.len() as u16;
    let mesh = &mut m.meshes[0];
    let n = mesh.vertex_count();
    mesh.extra_joints = vec![[0; 4]; n].into();
    mesh.extra_weights = vec![[0.0; 4]; n].into();
    for v in (0..n).step_by(3) {
        let j: [u16; 8] = std::array::from_fn(|k| (v as u16 + 3 * k as u16) % bones);
        mesh.joints[v] = [j[0], j[1], j[2], j[3]];
        mesh.weights[v] = [0.3, 0.2, 0.1, 0.1];
        mesh.extra_joints[v] = [j[4], j[5], j[6], j[7]];
        mesh.extra_weights[v] = [0.1, 0.1, 0.05, 0.05];
    }
    m.validate().unwrap();
    m
}

#[test]
fn eight_influence_kernels_match_the_reference() {
    let m = eight_influence_demo();
    let mesh = &m.meshes[0];
    let mut portable = FastSkin::new(mesh);
    portable.force_portable();
    for fast in [FastSkin::new(mesh), portable] {
        // Vertices with 5..=8 influences land in the last group.
        assert!(fast.group_ends[4] - fast.group_ends[3] >= mesh.vertex_count() / 3);
        check(&m, &fast);
    }
}
