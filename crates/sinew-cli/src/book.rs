//! A faithful, straightforward port of the book's animation and skinning code
//! (`SkinnedData.cpp` and the `SKINNED` vertex shader), kept as the benchmark baseline.
//!
//! Linear key scan per bone, `std::vector`-like buffers made on every call, DirectXMath's
//! slerp with `sin`/`atan2`, row-vector matrices multiplied as the book does, and the
//! 4-weight loop over every vertex. Column-vector glam types hold the same numbers.
//!
//! Not library API: it lives with `sinew bench` (and the criterion bench includes this file),
//! and it indexes as the book does (it expects M3D-shaped clips: every track keyed).

use glam::{Mat4, Quat, Vec3, Vec4};

use sinew::Mesh;
use sinew::clip::Clip;

/// `XMVectorLerp`: `a + (b - a) * s`.
fn lerp(a: Vec3, b: Vec3, s: f32) -> Vec3 {
    a + (b - a) * s
}

/// `XMQuaternionSlerp` as DirectXMath writes it: the shorter arc, `sin`/`atan2` weights, plain
/// weights when `cos >= 1 - 1e-5`, no renormalisation.
fn slerp(q0: Quat, q1: Quat, t: f32) -> Quat {
    const ONE_MINUS_EPSILON: f32 = 1.0 - 0.00001;
    let mut cos_omega = q0.x * q1.x + q0.y * q1.y + q0.z * q1.z + q0.w * q1.w;
    let sign = if cos_omega < 0.0 { -1.0 } else { 1.0 };
    cos_omega *= sign;
    let (s0, s1) = if cos_omega < ONE_MINUS_EPSILON {
        let sin_omega = (1.0 - cos_omega * cos_omega).sqrt();
        let omega = sin_omega.atan2(cos_omega);
        (
            ((1.0 - t) * omega).sin() / sin_omega,
            (t * omega).sin() / sin_omega,
        )
    } else {
        (1.0 - t, t)
    };
    let s1 = s1 * sign;
    Quat::from_xyzw(
        q0.x * s0 + q1.x * s1,
        q0.y * s0 + q1.y * s1,
        q0.z * s0 + q1.z * s1,
        q0.w * s0 + q1.w * s1,
    )
}

/// `BoneAnimation::Interpolate`: the local matrix of one bone at `t` (linear key scan).
fn interpolate(clip: &Clip, bone: usize, t: f32) -> Mat4 {
    let tr = &clip.tracks[bone];
    let times = &tr.translation.times;
    let n = times.len();
    let (p, s, q) = if t <= times[0] {
        (
            tr.translation.values[0],
            tr.scale.values[0],
            tr.rotation.values[0],
        )
    } else if t >= times[n - 1] {
        (
            tr.translation.values[n - 1],
            tr.scale.values[n - 1],
            tr.rotation.values[n - 1],
        )
    } else {
        let mut out = (Vec3::ZERO, Vec3::ONE, Quat::IDENTITY);
        for i in 0..n - 1 {
            if t >= times[i] && t <= times[i + 1] {
                let f = (t - times[i]) / (times[i + 1] - times[i]);
                out = (
                    lerp(tr.translation.values[i], tr.translation.values[i + 1], f),
                    lerp(tr.scale.values[i], tr.scale.values[i + 1], f),
                    slerp(tr.rotation.values[i], tr.rotation.values[i + 1], f),
                );
                break;
            }
        }
        out
    };
    Mat4::from_scale_rotation_translation(s, q, p)
}

/// `SkinnedData::GetFinalTransforms`: skinning matrices at `t` (M3D models: every track
/// keyed together, one skin over all bones). Allocates its work vectors, as the book does.
pub fn final_transforms(
    clip: &Clip,
    parents: &[Option<usize>],
    offsets: &[Mat4],
    t: f32,
    out: &mut Vec<Mat4>,
) {
    let n = parents.len();
    let to_parent: Vec<Mat4> = (0..n).map(|b| interpolate(clip, b, t)).collect();
    let mut to_root = vec![Mat4::IDENTITY; n];
    to_root[0] = to_parent[0];
    for i in 1..n {
        let p = parents[i].unwrap_or(0);
        to_root[i] = to_root[p] * to_parent[i];
    }
    out.clear();
    out.extend((0..n).map(|i| to_root[i] * offsets[i]));
}

/// The `SKINNED` vertex shader on the CPU: every vertex blends all 4 slots (w3 rebuilt as
/// `1 - w0 - w1 - w2`), positions, normals and tangents.
pub fn skin(
    mesh: &Mesh,
    palette: &[Mat4],
    positions: &mut [Vec3],
    normals: &mut [Vec3],
    tangents: &mut [Vec4],
) {
    for v in 0..mesh.vertex_count() {
        let w = mesh.weights[v];
        let weights = [w[0], w[1], w[2], 1.0 - w[0] - w[1] - w[2]];
        let (mut p, mut nn, mut tt) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
        for i in 0..4 {
            let m = palette[mesh.joints[v][i] as usize];
            p += weights[i] * m.transform_point3(mesh.positions[v]);
            nn += weights[i] * m.transform_vector3(mesh.normals[v]);
            tt += weights[i] * m.transform_vector3(mesh.tangents[v].truncate());
        }
        positions[v] = p;
        normals[v] = nn;
        tangents[v] = tt.extend(mesh.tangents[v].w);
    }
}
