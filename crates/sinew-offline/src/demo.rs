//! The built-in default character: a procedurally built humanoid with the clips a
//! locomotion graph needs — walk, wave, idle, run, strafes and a jump.
//!
//! It follows the M3D conventions of the book's soldier so that it round-trips through M3D
//! unchanged: [`Handedness::Left`] (numbers are +Y up; the book draws such data through a
//! z-mirroring world matrix), the figure faces −Z like the soldier, triangles wound so that
//! `cross(v1 - v0, v2 - v0)` points *against* the outward normal (as in soldier.m3d), every
//! bone keyed in every clip with translation, rotation and scale at the same times, and the
//! rest pose derived from the offsets exactly as the M3D reader derives it.
//! Units are metres: the figure is about 1.8 tall.

use std::f32::consts::{PI, TAU};

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};

use sinew::clip::{Channel, Clip, Track};
use sinew::mesh::{Mesh, Subset};
use sinew::model::{Handedness, Material, Model, Skin};
use sinew::skeleton::Skeleton;

/// The figure is authored facing +Z and turned 180° about Y (x, z negated) to face −Z.
const fn turn(p: [f32; 3]) -> [f32; 3] {
    [-p[0], p[1], -p[2]]
}

/// Bone names and (parent, bind-pose joint position in model space, before the turn).
const BONES: [(&str, Option<usize>, [f32; 3]); 22] = [
    ("hips", None, [0.0, 1.0, 0.0]),
    ("spine", Some(0), [0.0, 1.1, 0.0]),
    ("chest", Some(1), [0.0, 1.3, 0.0]),
    ("neck", Some(2), [0.0, 1.52, 0.0]),
    ("head", Some(3), [0.0, 1.62, 0.01]),
    ("clavicle_l", Some(2), [0.05, 1.45, 0.0]),
    ("upperarm_l", Some(5), [0.19, 1.45, 0.0]),
    ("forearm_l", Some(6), [0.33, 1.2, 0.0]),
    ("hand_l", Some(7), [0.45, 0.97, 0.02]),
    ("clavicle_r", Some(2), [-0.05, 1.45, 0.0]),
    ("upperarm_r", Some(9), [-0.19, 1.45, 0.0]),
    ("forearm_r", Some(10), [-0.33, 1.2, 0.0]),
    ("hand_r", Some(11), [-0.45, 0.97, 0.02]),
    ("thigh_l", Some(0), [0.1, 0.95, 0.0]),
    ("shin_l", Some(13), [0.1, 0.52, 0.01]),
    ("foot_l", Some(14), [0.1, 0.09, 0.0]),
    ("toe_l", Some(15), [0.1, 0.03, 0.13]),
    ("thigh_r", Some(0), [-0.1, 0.95, 0.0]),
    ("shin_r", Some(17), [-0.1, 0.52, 0.01]),
    ("foot_r", Some(18), [-0.1, 0.09, 0.0]),
    ("toe_r", Some(19), [-0.1, 0.03, 0.13]),
    ("jaw", Some(4), [0.0, 1.64, 0.06]),
];

/// A body part: an ellipsoid from `a` to `b` (model space) with radial radii (side, front),
/// skinned mainly to `bone`, drawn with `material`.
struct Part {
    bone: usize,
    a: [f32; 3],
    b: [f32; 3],
    radii: [f32; 2],
    material: usize,
}

const fn part(bone: usize, a: [f32; 3], b: [f32; 3], radii: [f32; 2], material: usize) -> Part {
    Part {
        bone,
        a,
        b,
        radii,
        material,
    }
}

/// Parts grouped by material (0 skin, 1 shirt, 2 trousers) so each material is one subset.
const PARTS: [Part; 19] = [
    part(4, [0.0, 1.6, 0.0], [0.0, 1.86, 0.0], [0.095, 0.105], 0),
    part(21, [0.0, 1.6, 0.05], [0.0, 1.66, 0.1], [0.06, 0.035], 0),
    part(3, [0.0, 1.46, 0.0], [0.0, 1.64, 0.0], [0.05, 0.05], 0),
    part(8, [0.45, 0.98, 0.02], [0.49, 0.83, 0.03], [0.035, 0.022], 0),
    part(
        12,
        [-0.45, 0.98, 0.02],
        [-0.49, 0.83, 0.03],
        [0.035, 0.022],
        0,
    ),
    part(1, [0.0, 1.04, 0.0], [0.0, 1.34, 0.0], [0.15, 0.11], 1),
    part(2, [0.0, 1.24, 0.0], [0.0, 1.53, 0.0], [0.19, 0.12], 1),
    part(5, [0.03, 1.45, 0.0], [0.2, 1.46, 0.0], [0.06, 0.06], 1),
    part(6, [0.19, 1.47, 0.0], [0.33, 1.2, 0.0], [0.058, 0.058], 1),
    part(7, [0.33, 1.2, 0.0], [0.45, 0.97, 0.02], [0.046, 0.046], 1),
    part(9, [-0.03, 1.45, 0.0], [-0.2, 1.46, 0.0], [0.06, 0.06], 1),
    part(10, [-0.19, 1.47, 0.0], [-0.33, 1.2, 0.0], [0.058, 0.058], 1),
    part(
        11,
        [-0.33, 1.2, 0.0],
        [-0.45, 0.97, 0.02],
        [0.046, 0.046],
        1,
    ),
    part(0, [0.0, 0.86, 0.0], [0.0, 1.14, 0.0], [0.17, 0.12], 2),
    part(13, [0.1, 0.98, 0.0], [0.1, 0.52, 0.01], [0.085, 0.085], 2),
    part(14, [0.1, 0.52, 0.01], [0.1, 0.07, 0.0], [0.065, 0.065], 2),
    part(15, [0.1, 0.06, -0.04], [0.1, 0.04, 0.13], [0.05, 0.035], 2),
    part(17, [-0.1, 0.98, 0.0], [-0.1, 0.52, 0.01], [0.085, 0.085], 2),
    part(18, [-0.1, 0.52, 0.01], [-0.1, 0.07, 0.0], [0.065, 0.065], 2),
];

/// Latitude and longitude subdivisions of each part.
const RINGS: usize = 24;
const SEGMENTS: usize = 24;

/// The built-in character: 22 bones, 7 clips ("walk", "wave", "idle", "run", "strafe_l",
/// "strafe_r", "jump"; walk and run share their foot phase, so they blend by normalised
/// time), about 12,000 vertices.
pub fn build() -> Model {
    let parents: Vec<Option<usize>> = BONES.iter().map(|b| b.1).collect();
    let joint = |k: usize| Vec3::from(turn(BONES[k].2));
    let inverse_binds: Vec<Mat4> = (0..BONES.len())
        .map(|k| Mat4::from_translation(-joint(k)))
        .collect();
    let rest = Skeleton::rest_from_inverse_binds(&parents, &inverse_binds);
    let skeleton = Skeleton {
        names: BONES.iter().map(|b| b.0.to_string()).collect(),
        parents: parents.clone(),
        rest,
    };
    let mesh = build_mesh(&parents);
    let materials = vec![
        Material {
            name: "skin".into(),
            diffuse: Vec4::new(0.86, 0.64, 0.5, 1.0),
            roughness: 0.6,
            ..Material::default()
        },
        Material {
            name: "shirt".into(),
            diffuse: Vec4::new(0.18, 0.36, 0.72, 1.0),
            roughness: 0.8,
            ..Material::default()
        },
        Material {
            name: "trousers".into(),
            diffuse: Vec4::new(0.24, 0.22, 0.2, 1.0),
            fresnel_r0: Vec3::splat(0.02),
            roughness: 0.9,
            ..Material::default()
        },
    ];
    let skin = Skin {
        name: "body".into(),
        joints: (0..BONES.len()).collect(),
        inverse_binds,
    };
    let clips = vec![
        walk(&parents),
        wave(&parents),
        idle(&parents),
        run(&parents),
        strafe(&parents, "strafe_l", 1.0),
        strafe(&parents, "strafe_r", -1.0),
        jump(&parents),
    ];
    Model {
        handedness: Handedness::Left,
        skeleton,
        skins: vec![skin],
        meshes: vec![mesh],
        materials,
        clips,
        ..Model::default()
    }
}

fn build_mesh(parents: &[Option<usize>]) -> Mesh {
    let mut m = Mesh {
        name: "demo".into(),
        skin: Some(0),
        ..Mesh::default()
    };
    let mut material_start: Vec<(u32, u32)> = Vec::new();
    for (pi, p) in PARTS.iter().enumerate() {
        if pi == 0 || PARTS[pi - 1].material != p.material {
            material_start.push((m.positions.len() as u32, m.triangle_count() as u32));
        }
        add_part(&mut m, p, parents);
    }
    let ends: Vec<(u32, u32)> = material_start
        .iter()
        .skip(1)
        .copied()
        .chain(std::iter::once((
            m.positions.len() as u32,
            m.triangle_count() as u32,
        )))
        .collect();
    m.subsets = material_start
        .iter()
        .zip(&ends)
        .enumerate()
        .map(|(i, (s, e))| Subset {
            id: i as u32,
            vertex_start: s.0,
            vertex_count: e.0 - s.0,
            face_start: s.1,
            face_count: e.1 - s.1,
            material: i,
        })
        .collect();
    m
}

fn smooth(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Weights of a vertex of a part: its own bone, blended towards the parent and children
/// near the joints they share (0.5 / 0.5 exactly at a joint), at most 4, summing to 1.
fn weights_for(pos: Vec3, part: &Part, parents: &[Option<usize>]) -> ([u16; 4], [f32; 4]) {
    let radius = 1.6 * part.radii[0].max(part.radii[1]).max(0.05);
    let mut cands: Vec<(usize, f32)> = Vec::new();
    let b = part.bone;
    if let Some(p) = parents[b] {
        let d = pos.distance(Vec3::from(turn(BONES[b].2)));
        cands.push((p, 0.5 * smooth(1.0 - d / radius)));
    }
    for (c, pc) in parents.iter().enumerate() {
        if *pc == Some(b) {
            let d = pos.distance(Vec3::from(turn(BONES[c].2)));
            cands.push((c, 0.5 * smooth(1.0 - d / radius)));
        }
    }
    cands.retain(|c| c.1 > 1e-3);
    cands.sort_by(|x, y| y.1.total_cmp(&x.1));
    cands.truncate(3);
    let others: f32 = cands.iter().map(|c| c.1).sum();
    let scale = if others > 0.9 { 0.9 / others } else { 1.0 };
    let mut list = vec![(b, 1.0 - others * scale)];
    list.extend(cands.iter().map(|c| (c.0, c.1 * scale)));
    list.sort_by(|x, y| y.1.total_cmp(&x.1));
    let sum: f32 = list.iter().map(|c| c.1).sum();
    let mut j = [0u16; 4];
    let mut w = [0f32; 4];
    for (i, (bone, wt)) in list.iter().enumerate() {
        j[i] = *bone as u16;
        w[i] = wt / sum;
    }
    (j, w)
}

fn add_part(m: &mut Mesh, p: &Part, parents: &[Option<usize>]) {
    let (a, b) = (Vec3::from(turn(p.a)), Vec3::from(turn(p.b)));
    let axis = (b - a).normalize();
    let center = (a + b) * 0.5;
    let half = (b - a).length() * 0.5 * 1.08;
    let front = {
        let z = Vec3::Z - axis * axis.dot(Vec3::Z);
        if z.length() > 0.3 {
            z.normalize()
        } else {
            (Vec3::Y - axis * axis.dot(Vec3::Y)).normalize()
        }
    };
    let side = front.cross(axis);
    let (r1, r2) = (p.radii[0], p.radii[1]);
    let base = m.positions.len() as u32;
    for i in 0..=RINGS {
        let phi = PI * i as f32 / RINGS as f32;
        let (sp, cp) = phi.sin_cos();
        for j in 0..=SEGMENTS {
            let theta = TAU * j as f32 / SEGMENTS as f32;
            let (st, ct) = theta.sin_cos();
            let pos = center - axis * (half * cp) + side * (r1 * sp * ct) + front * (r2 * sp * st);
            let normal =
                (-axis * (cp / half) + side * (sp * ct / r1) + front * (sp * st / r2)).normalize();
            let tangent = (side * (-st * r1) + front * (ct * r2)).normalize();
            // d(position)/d(phi): the direction of increasing v.
            let dv = axis * (half * sp) + side * (r1 * cp * ct) + front * (r2 * cp * st);
            let w = if normal.cross(tangent).dot(dv) >= 0.0 {
                1.0
            } else {
                -1.0
            };
            let (js, ws) = weights_for(pos, p, parents);
            m.positions.push(pos);
            m.normals.push(normal);
            m.tangents.push(tangent.extend(w));
            m.uvs.push(Vec2::new(
                j as f32 / SEGMENTS as f32,
                i as f32 / RINGS as f32,
            ));
            m.joints.push(js);
            m.weights.push(ws);
        }
    }
    let idx = |i: usize, j: usize| base + (i * (SEGMENTS + 1) + j) as u32;
    // Pick the order whose cross product points against the normal (soldier's winding).
    let (q0, q1, q2) = (
        idx(RINGS / 2, 0),
        idx(RINGS / 2 + 1, 0),
        idx(RINGS / 2 + 1, 1),
    );
    let v = |k: u32| m.positions[k as usize];
    let n = m.normals[q0 as usize];
    let flip = (v(q1) - v(q0)).cross(v(q2) - v(q0)).dot(n) > 0.0;
    let mut tri = |x: u32, y: u32, z: u32| {
        if flip {
            m.indices.extend_from_slice(&[x, z, y]);
        } else {
            m.indices.extend_from_slice(&[x, y, z]);
        }
    };
    for i in 0..RINGS {
        for j in 0..SEGMENTS {
            let (v00, v10, v11, v01) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            if i != 0 {
                tri(v00, v11, v01);
            }
            if i != RINGS - 1 {
                tri(v00, v10, v11);
            }
        }
    }
}

/// Key times `0, 1/fps, ..., duration` (inclusive).
fn key_times(duration: f32, fps: f32) -> Vec<f32> {
    let n = (duration * fps).round() as usize;
    (0..=n).map(|i| duration * i as f32 / n as f32).collect()
}

/// Builds a clip where every bone is keyed at `times` (non-moving bones at the ends only)
/// with `rot(bone, t)` on top of the rest pose and `trans`/`scale` offsets.
fn authored(
    name: &str,
    parents: &[Option<usize>],
    duration: f32,
    animated: &[usize],
    pose: impl Fn(usize, f32) -> (Vec3, Quat, Vec3),
) -> Clip {
    let all = key_times(duration, 30.0);
    let tracks = (0..parents.len())
        .map(|bone| {
            let local = match parents[bone] {
                Some(p) => Vec3::from(turn(BONES[bone].2)) - Vec3::from(turn(BONES[p].2)),
                None => Vec3::from(turn(BONES[bone].2)),
            };
            let times = if animated.contains(&bone) {
                all.clone()
            } else {
                vec![0.0, duration]
            };
            // Turned like the figure: conjugating by a half turn about Y negates x and z.
            let keys: Vec<_> = times
                .iter()
                .map(|&t| {
                    let (tr, r, sc) = pose(bone, t);
                    (
                        Vec3::from(turn(tr.to_array())),
                        Quat::from_xyzw(-r.x, r.y, -r.z, r.w),
                        sc,
                    )
                })
                .collect();
            Track {
                translation: Channel::linear(
                    times.clone(),
                    keys.iter().map(|k| local + k.0).collect(),
                ),
                rotation: Channel::linear(times.clone(), keys.iter().map(|k| k.1).collect()),
                scale: Channel::linear(times.clone(), keys.iter().map(|k| k.2).collect()),
            }
        })
        .collect();
    Clip {
        frame_rate: None,
        morph: Vec::new(),
        name: name.into(),
        tracks,
    }
}

fn walk(parents: &[Option<usize>]) -> Clip {
    let animated = [0, 1, 2, 3, 4, 6, 7, 10, 11, 13, 14, 15, 17, 18, 19];
    authored("walk", parents, 1.0, &animated, |bone, t| {
        let ph = TAU * t;
        let (s, c) = ph.sin_cos();
        let rx = Quat::from_rotation_x;
        let knee = |x: f32| 0.08 + 0.75 * x.max(0.0).powf(1.5);
        let r = match bone {
            0 => Quat::from_rotation_y(0.1 * s),
            1 => Quat::from_rotation_y(-0.05 * s),
            2 => Quat::from_rotation_y(-0.07 * s) * rx(0.05),
            4 => rx(0.06 * (2.0 * ph).sin()),
            6 => rx(0.45 * s),
            10 => rx(-0.45 * s),
            7 => rx(-0.25 - 0.15 * s),
            11 => rx(-0.25 + 0.15 * s),
            13 => rx(-0.5 * s),
            17 => rx(0.5 * s),
            14 => rx(knee(-(ph + 0.9).sin())),
            18 => rx(knee((ph + 0.9).sin())),
            15 => rx(0.25 * c.max(0.0) - 0.1),
            19 => rx(0.25 * (-c).max(0.0) - 0.1),
            _ => Quat::IDENTITY,
        };
        let t = if bone == 0 {
            Vec3::new(0.0, 0.025 * (2.0 * ph).cos() - 0.02, 0.0)
        } else {
            Vec3::ZERO
        };
        (t, r, Vec3::ONE)
    })
}

fn wave(parents: &[Option<usize>]) -> Clip {
    let animated = [2, 3, 4, 6, 7, 10, 11, 12];
    authored("wave", parents, 2.0, &animated, |bone, t| {
        let raise = smooth(t / 0.4) * smooth((2.0 - t) / 0.4);
        let wag = (TAU * 2.0 * t).sin();
        let r = match bone {
            10 => Quat::from_rotation_z(-2.1 * raise) * Quat::from_rotation_x(-0.2 * raise),
            11 => Quat::from_rotation_z(-(0.6 + 0.35 * wag) * raise),
            12 => Quat::from_rotation_z(-0.2 * wag * raise),
            6 => Quat::from_rotation_z(0.08 * raise),
            7 => Quat::from_rotation_x(-0.15 * raise),
            4 => Quat::from_rotation_z(-0.12 * raise) * Quat::from_rotation_y(-0.2 * raise),
            3 => Quat::from_rotation_z(-0.05 * raise),
            _ => Quat::IDENTITY,
        };
        // The chest breathes: a small scale track.
        let s = if bone == 2 {
            Vec3::new(1.0, 1.0, 1.0 + 0.03 * (PI * t).sin())
        } else {
            Vec3::ONE
        };
        (Vec3::ZERO, r, s)
    })
}

/// Standing and breathing: the chest rises, the weight shifts slowly, the head looks about.
fn idle(parents: &[Option<usize>]) -> Clip {
    let animated = [0, 1, 2, 3, 4, 6, 7, 10, 11];
    authored("idle", parents, 2.0, &animated, |bone, t| {
        let ph = TAU * t / 2.0;
        let (s, c) = ph.sin_cos();
        let r = match bone {
            0 => Quat::from_rotation_z(0.02 * s),
            1 => Quat::from_rotation_z(-0.015 * s),
            2 => Quat::from_rotation_x(0.02 * c),
            4 => Quat::from_rotation_y(0.12 * (0.5 * ph).sin()),
            6 => Quat::from_rotation_z(0.03 * s),
            10 => Quat::from_rotation_z(0.03 * s),
            7 => Quat::from_rotation_x(-0.12),
            11 => Quat::from_rotation_x(-0.12),
            _ => Quat::IDENTITY,
        };
        let tr = if bone == 0 {
            Vec3::new(0.01 * s, -0.005 * c, 0.0)
        } else {
            Vec3::ZERO
        };
        let sc = if bone == 2 {
            Vec3::new(1.0 + 0.01 * c, 1.0, 1.0 + 0.02 * c)
        } else {
            Vec3::ONE
        };
        (tr, r, sc)
    })
}

/// A run cycle of 0.7 s with the walk's foot phase (same normalised contact times), longer
/// strides, a forward lean and bent arms.
fn run(parents: &[Option<usize>]) -> Clip {
    let animated = [0, 1, 2, 3, 4, 6, 7, 10, 11, 13, 14, 15, 17, 18, 19];
    authored("run", parents, 0.7, &animated, |bone, t| {
        let ph = TAU * t / 0.7;
        let (s, c) = ph.sin_cos();
        let rx = Quat::from_rotation_x;
        let knee = |x: f32| 0.25 + 1.3 * x.max(0.0).powf(1.3);
        let r = match bone {
            0 => Quat::from_rotation_y(0.15 * s) * rx(0.12),
            1 => Quat::from_rotation_y(-0.08 * s),
            2 => Quat::from_rotation_y(-0.1 * s) * rx(0.08),
            4 => rx(-0.12),
            6 => rx(0.8 * s),
            10 => rx(-0.8 * s),
            7 => rx(-1.3 - 0.2 * s),
            11 => rx(-1.3 + 0.2 * s),
            13 => rx(-0.85 * s - 0.12),
            17 => rx(0.85 * s - 0.12),
            14 => rx(knee(-(ph + 0.9).sin())),
            18 => rx(knee((ph + 0.9).sin())),
            15 => rx(0.35 * c.max(0.0) - 0.15),
            19 => rx(0.35 * (-c).max(0.0) - 0.15),
            _ => Quat::IDENTITY,
        };
        let tr = if bone == 0 {
            Vec3::new(0.0, 0.05 * (2.0 * ph).cos() - 0.06, 0.0)
        } else {
            Vec3::ZERO
        };
        (tr, r, Vec3::ONE)
    })
}

/// Side steps in place, 1 s per cycle: the leading leg opens sideways, then the other; the
/// hips sway; `side` is +1 for the figure's left, −1 for its right.
fn strafe(parents: &[Option<usize>], name: &str, side: f32) -> Clip {
    let animated = [0, 1, 6, 10, 13, 14, 17, 18];
    authored(name, parents, 1.0, &animated, |bone, t| {
        // The left leg leads a step to the left (its first half cycle), the right leg to
        // the right.
        let s = side * (TAU * t).sin();
        let (out_l, out_r) = (s.max(0.0), (-s).max(0.0));
        let rz = Quat::from_rotation_z;
        let r = match bone {
            0 => rz(-0.05 * s),
            1 => rz(0.03 * s),
            6 => rz(0.08 * out_l),
            10 => rz(-0.08 * out_r),
            13 => rz(0.25 * out_l),
            17 => rz(-0.25 * out_r),
            14 => Quat::from_rotation_x(0.3 * out_l),
            18 => Quat::from_rotation_x(0.3 * out_r),
            _ => Quat::IDENTITY,
        };
        let tr = if bone == 0 {
            Vec3::new(0.0, -0.02 * s.abs(), 0.0)
        } else {
            Vec3::ZERO
        };
        (tr, r, Vec3::ONE)
    })
}

/// A standing jump of 1.2 s (played once): crouch, push off, the hips 0.35 higher at the
/// top with the legs tucked, land and stand up.
fn jump(parents: &[Option<usize>]) -> Clip {
    let animated = [0, 1, 2, 4, 6, 7, 10, 11, 13, 14, 15, 17, 18, 19];
    authored("jump", parents, 1.2, &animated, |bone, t| {
        // Crouch 0–0.3, push 0.3–0.45, air 0.45–0.85, land 0.85–1.0, stand 1.0–1.2.
        let crouch = smooth(t / 0.3) * (1.0 - smooth((t - 0.3) / 0.15))
            + smooth((t - 0.85) / 0.1) * (1.0 - smooth((t - 1.0) / 0.2));
        let air = ((t - 0.45) / 0.4).clamp(0.0, 1.0);
        let height = if (0.45..0.85).contains(&t) {
            0.35 * 4.0 * air * (1.0 - air)
        } else {
            0.0
        };
        let tuck = (PI * air).sin() * if (0.45..0.85).contains(&t) { 1.0 } else { 0.0 };
        let bend = 0.9 * crouch + 0.6 * tuck;
        let rx = Quat::from_rotation_x;
        let r = match bone {
            0 => rx(0.25 * crouch),
            2 => rx(0.1 * crouch),
            4 => rx(-0.15 * crouch),
            6 | 10 => {
                rx(0.6 * crouch - 1.8 * smooth((t - 0.3) / 0.15) * (1.0 - smooth((t - 0.8) / 0.2)))
            }
            7 | 11 => rx(-0.3 * crouch),
            13 | 17 => rx(-bend),
            14 | 18 => rx(2.0 * bend),
            15 | 19 => rx(-bend + 0.4 * tuck),
            _ => Quat::IDENTITY,
        };
        let tr = if bone == 0 {
            Vec3::new(0.0, height - 0.25 * crouch, 0.0)
        } else {
            Vec3::ZERO
        };
        (tr, r, Vec3::ONE)
    })
}
