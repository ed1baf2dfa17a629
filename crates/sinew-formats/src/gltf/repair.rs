//! What glTF requires of vertex data that M3D and sloppy exporters do not guarantee, made
//! true on export and reported: unit normals, unit tangents with w = ±1, weights summing to 1
//! (over both sets of an 8-influence mesh). Only meshes that need it are copied.

use std::borrow::Cow;

use glam::{Vec3, Vec4};
use sinew::Mesh;

/// Largest deviation from unit length (or from a weight sum of 1) left as it is; the glTF
/// Validator's own threshold is 5e-4 for lengths, so repaired values are well inside it.
const TOLERANCE: f32 = 1e-5;

/// `mesh` as glTF can hold it, and one note per kind of repair made.
pub(crate) fn gltf_ready(mesh: &Mesh) -> (Cow<'_, Mesh>, Vec<String>) {
    let bad_normal = |n: &Vec3| (n.length() - 1.0).abs() > TOLERANCE;
    let bad_tangent =
        |t: &Vec4| (t.truncate().length() - 1.0).abs() > TOLERANCE || t.w.abs() != 1.0;
    let eight = !mesh.extra_weights.is_empty();
    let sum = |v: usize| -> f32 {
        let s: f32 = mesh.weights[v].iter().sum();
        s + if eight {
            mesh.extra_weights[v].iter().sum::<f32>()
        } else {
            0.0
        }
    };
    let skinned = mesh.skin.is_some() && mesh.is_skinned();
    let n_normals = mesh.normals.iter().filter(|n| bad_normal(n)).count();
    let n_tangents = mesh.tangents.iter().filter(|t| bad_tangent(t)).count();
    let n_weights = if skinned {
        (0..mesh.weights.len())
            .filter(|v| (sum(*v) - 1.0).abs() > TOLERANCE)
            .count()
    } else {
        0
    };
    if n_normals + n_tangents + n_weights == 0 {
        return (Cow::Borrowed(mesh), Vec::new());
    }
    let mut m = mesh.clone();
    let mut notes = Vec::new();
    if n_normals > 0 {
        for n in m.normals.iter_mut().filter(|n| bad_normal(n)) {
            *n = n.normalize_or(Vec3::Z);
        }
        notes.push(format!(
            "mesh '{}': {n_normals} normals were not unit length: normalised (glTF requires unit normals)",
            mesh.name
        ));
    }
    if n_tangents > 0 {
        for t in m.tangents.iter_mut().filter(|t| bad_tangent(t)) {
            let w = if t.w < 0.0 { -1.0 } else { 1.0 };
            *t = t.truncate().normalize_or(Vec3::X).extend(w);
        }
        notes.push(format!(
            "mesh '{}': {n_tangents} tangents were not unit length with w = ±1: normalised (glTF requires it)",
            mesh.name
        ));
    }
    if n_weights > 0 {
        for v in 0..m.weights.len() {
            let s = sum(v);
            if (s - 1.0).abs() <= TOLERANCE {
                continue;
            }
            if s > 0.0 {
                m.weights[v] = m.weights[v].map(|w| w / s);
                if eight {
                    m.extra_weights[v] = m.extra_weights[v].map(|w| w / s);
                }
            } else {
                // All zero: bound to its first joint, as skinning treats it.
                m.weights[v] = [1.0, 0.0, 0.0, 0.0];
                if eight {
                    m.extra_weights[v] = [0.0; 4];
                }
            }
        }
        notes.push(format!(
            "mesh '{}': {n_weights} vertices had weights not summing to 1: normalised (glTF requires it; skinning normalises them the same way)",
            mesh.name
        ));
    }
    (Cow::Owned(m), notes)
}
