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
use sinew::sample::{lerp, slerp};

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
