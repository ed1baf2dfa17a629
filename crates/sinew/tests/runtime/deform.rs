//! The deformation job (`FastSkin::deform`): dual-quaternion skinning against an f64
//! implementation of the paper and on a twisted cylinder, normals under non-uniform scale
//! against the inverse transpose, and morphs against the reference (dense morph, then the
//! reference skinning).

use sinew_reference::dual_quat as dq_reference;

use glam::{DMat3, DMat4, DVec3, Mat4, Quat, Vec3, Vec4};
use sinew::deform::DeformScratch;
use sinew::fast_skin::FastSkin;
use sinew::morph::MorphTarget;
use sinew::skin::SkinnedVertices;
use sinew::{Mesh, Skinning};
use sinew_reference::skin::skin_mesh;

/// A cylinder along +x from 0 to `len`, radius `r`, bound to bone 0 near x = 0 and bone 1
/// near x = len, with a smooth blend across the middle fifth.
fn cylinder(len: f32, r: f32, rings: usize, sides: usize) -> Mesh {
    let mut m = Mesh {
        name: "cylinder".into(),
        skin: Some(0),
        ..Default::default()
    };
    let (mut p, mut n, mut t, mut j, mut w) = (vec![], vec![], vec![], vec![], vec![]);
    for i in 0..=rings {
        let x = len * i as f32 / rings as f32;
        let s = ((x / len - 0.4) / 0.2).clamp(0.0, 1.0);
        let b = s * s * (3.0 - 2.0 * s);
        for k in 0..sides {
            let a = std::f32::consts::TAU * k as f32 / sides as f32;
            let (sa, ca) = a.sin_cos();
            p.push(Vec3::new(x, r * ca, r * sa));
            n.push(Vec3::new(0.0, ca, sa));
            t.push(Vec4::new(0.0, -sa, ca, 1.0));
            j.push([0u16, 1, 0, 0]);
            w.push([1.0 - b, b, 0.0, 0.0]);
        }
    }
    let mut idx = vec![];
    for i in 0..rings as u32 {
        for k in 0..sides as u32 {
            let a = i * sides as u32 + k;
            let b = i * sides as u32 + (k + 1) % sides as u32;
            idx.extend([
                a,
                b,
                a + sides as u32,
                b,
                b + sides as u32,
                a + sides as u32,
            ]);
        }
    }
    m.positions = p.into();
    m.normals = n.into();
    m.tangents = t.into();
    m.joints = j.into();
    m.weights = w.into();
    m.indices = idx.into();
    m
}

fn deform(mesh: &Mesh, palette: &[Mat4], weights: &[f32], method: Skinning) -> SkinnedVertices {
    deform_with(FastSkin::new(mesh), mesh, palette, weights, method)
}

fn deform_with(
    fast: FastSkin,
    mesh: &Mesh,
    palette: &[Mat4],
    weights: &[f32],
    method: Skinning,
) -> SkinnedVertices {
    let mut out = SkinnedVertices::for_mesh(mesh);
    let mut scratch = DeformScratch::for_skin(&fast, palette.len());
    fast.deform(palette, weights, method, &mut scratch, &mut out)
        .unwrap();
    out
}

#[test]
fn twisted_cylinder_keeps_its_radius_with_dual_quaternions() {
    let (len, r) = (4.0, 0.5);
    let mesh = cylinder(len, r, 40, 24);
    let pivot = Vec3::new(len / 2.0, 0.0, 0.0);
    for degrees in [90.0f32, 150.0, 180.0] {
        let twist = Mat4::from_translation(pivot)
            * Mat4::from_quat(Quat::from_rotation_x(degrees.to_radians()))
            * Mat4::from_translation(-pivot);
        let palette = [Mat4::IDENTITY, twist];
        let radius = |v: &SkinnedVertices| {
            v.positions
                .iter()
                .map(|p| Vec3::new(0.0, p.y, p.z).length() / r)
                .fold(f32::MAX, f32::min)
        };
        let dq = radius(&deform(&mesh, &palette, &[], Skinning::DualQuaternion));
        let lbs = radius(&deform(&mesh, &palette, &[], Skinning::Linear));
        eprintln!("{degrees}°: smallest radius / r: DQ {dq:.4}, LBS {lbs:.4}");
        assert!((dq - 1.0).abs() <= 0.02, "{degrees}°: DQ radius {dq}");
        if degrees == 180.0 {
            assert!(lbs < 0.2, "180°: LBS radius {lbs} (the candy wrapper)");
        }
        assert!(lbs < dq, "{degrees}°: LBS {lbs} vs DQ {dq}");
    }
}

/// A deterministic pseudo-random stream (no test depends on another's state).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
    fn unit(&mut self) -> Vec3 {
        Vec3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        )
        .normalize_or(Vec3::X)
    }
}

/// A mesh of `n` random vertices with 1 to 8 influences over `joints` joints.
fn random_mesh(rng: &mut Lcg, n: usize, joints: u16) -> Mesh {
    let mut m = Mesh {
        name: "random".into(),
        skin: Some(0),
        ..Default::default()
    };
    let (mut p, mut nn, mut t, mut j, mut w, mut ej, mut ew) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for v in 0..n {
        p.push(Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(0.0, 2.0),
            rng.range(-1.0, 1.0),
        ));
        let nv = rng.unit();
        nn.push(nv);
        t.push(nv.any_orthonormal_vector().extend(1.0));
        let k = 1 + v % 8;
        let mut js = [0u16; 8];
        let mut ws = [0f32; 8];
        for i in 0..k {
            js[i] = (rng.next() * joints as f32) as u16 % joints;
            ws[i] = rng.range(0.05, 1.0);
        }
        let sum: f32 = ws.iter().sum();
        ws.iter_mut().for_each(|x| *x /= sum);
        j.push([js[0], js[1], js[2], js[3]]);
        w.push([ws[0], ws[1], ws[2], ws[3]]);
        ej.push([js[4], js[5], js[6], js[7]]);
        ew.push([ws[4], ws[5], ws[6], ws[7]]);
    }
    m.positions = p.into();
    m.normals = nn.into();
    m.tangents = t.into();
    m.joints = j.into();
    m.weights = w.into();
    m.extra_joints = ej.into();
    m.extra_weights = ew.into();
    m
}

/// Palettes: rigid, rigid with uniform scale, and with non-uniform stretch and shear.
fn random_palette(rng: &mut Lcg, joints: usize, kind: usize) -> Vec<Mat4> {
    (0..joints)
        .map(|_| {
            let q = Quat::from_axis_angle(rng.unit(), rng.range(-3.0, 3.0));
            let t = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let s = match kind {
                0 => Mat4::IDENTITY,
                1 => Mat4::from_scale(Vec3::splat(rng.range(0.5, 2.0))),
                _ => {
                    let mut m = Mat4::from_scale(Vec3::new(
                        rng.range(0.5, 2.0),
                        rng.range(0.5, 2.0),
                        rng.range(0.5, 2.0),
                    ));
                    m.y_axis.x = rng.range(-0.3, 0.3);
                    m
                }
            };
            Mat4::from_rotation_translation(q, t) * s
        })
        .collect()
}

#[test]
fn dual_quaternions_match_an_f64_implementation_of_the_paper() {
    let mut rng = Lcg(7);
    for kind in 0..3 {
        let joints = 12;
        let mesh = random_mesh(&mut rng, 400, joints as u16);
        // Joints within 2.4 rad of each other, as a skeleton's around a vertex are
        // (antipodal blends are ill-posed for any implementation).
        let base = Mat4::from_quat(Quat::from_axis_angle(rng.unit(), 2.0));
        let palette: Vec<Mat4> = random_palette(&mut rng, joints, kind)
            .iter()
            .map(|m| {
                let q = Quat::from_axis_angle(rng.unit(), rng.range(-1.2, 1.2));
                let stretch = Mat4::from_mat3(glam::Mat3::from_mat4(*m));
                let stretch =
                    stretch * Mat4::from_quat(m.to_scale_rotation_translation().1).inverse();
                base * Mat4::from_rotation_translation(q, m.w_axis.truncate()) * stretch
            })
            .collect();
        let out = deform(&mesh, &palette, &[], Skinning::DualQuaternion);
        // The SIMD kernel (where this CPU has it) and the portable loop agree.
        let mut portable = FastSkin::new(&mesh);
        portable.force_portable();
        let slow = deform_with(portable, &mesh, &palette, &[], Skinning::DualQuaternion);
        for v in 0..mesh.vertex_count() {
            assert!(
                (out.positions[v] - slow.positions[v]).length() < 1e-5,
                "kind {kind} vertex {v}"
            );
            assert!(
                (out.normals[v] - slow.normals[v]).length() < 1e-5,
                "kind {kind} vertex {v}"
            );
            assert!(
                (out.tangents[v] - slow.tangents[v]).length() < 1e-5,
                "kind {kind} vertex {v}"
            );
        }
        let refs: Vec<_> = palette
            .iter()
            .map(|m| dq_reference::joint(&m.as_dmat4()))
            .collect();
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for v in 0..mesh.vertex_count() {
            let mut inf: Vec<(usize, f64)> = vec![];
            for (j, w) in mesh.joints[v]
                .iter()
                .zip(&mesh.weights[v])
                .chain(mesh.extra_joints[v].iter().zip(&mesh.extra_weights[v]))
            {
                if *w > 0.0 {
                    inf.push((*j as usize, *w as f64));
                }
            }
            let (p, n, t) = dq_reference::skin(
                &refs,
                &inf,
                mesh.positions[v].as_dvec3(),
                mesh.normals[v].as_dvec3(),
                mesh.tangents[v].truncate().as_dvec3(),
            );
            worst.0 = worst.0.max((out.positions[v].as_dvec3() - p).length());
            worst.1 = worst.1.max((out.normals[v].as_dvec3() - n).length());
            worst.2 = worst
                .2
                .max((out.tangents[v].truncate().as_dvec3() - t).length());
            assert_eq!(out.tangents[v].w, mesh.tangents[v].w);
        }
        assert!(
            worst.0 <= 1e-4 && worst.1 <= 1e-4 && worst.2 <= 1e-4,
            "palette kind {kind}: {worst:?}"
        );
    }
}

#[test]
fn rigid_palettes_give_lbs_and_dq_the_same_result_for_one_influence() {
    let mut rng = Lcg(11);
    let mut mesh = random_mesh(&mut rng, 200, 6);
    mesh.weights = mesh.joints.iter().map(|_| [1.0, 0.0, 0.0, 0.0]).collect();
    mesh.extra_joints = Vec::new().into();
    mesh.extra_weights = Vec::new().into();
    for kind in 0..3 {
        let palette = random_palette(&mut rng, 6, kind);
        let a = deform(&mesh, &palette, &[], Skinning::Linear);
        let b = deform(&mesh, &palette, &[], Skinning::DualQuaternion);
        for v in 0..mesh.vertex_count() {
            assert!(
                (a.positions[v] - b.positions[v]).length() < 1e-4,
                "kind {kind} vertex {v}"
            );
            assert!(
                (a.normals[v] - b.normals[v]).length() < 1e-4,
                "kind {kind} vertex {v}"
            );
            assert!(
                (a.tangents[v] - b.tangents[v]).length() < 1e-4,
                "kind {kind} vertex {v}"
            );
        }
    }
}

#[test]
fn normals_under_non_uniform_scale_follow_the_inverse_transpose() {
    let mut rng = Lcg(3);
    let mesh = random_mesh(&mut rng, 300, 4);
    for kind in [1usize, 2] {
        let palette = random_palette(&mut rng, 4, kind);
        let fast = deform(&mesh, &palette, &[], Skinning::Linear);
        let palette64: Vec<DMat4> = palette.iter().map(Mat4::as_dmat4).collect();
        let reference = skin_mesh(&palette64, &mesh, false);
        for v in 0..mesh.vertex_count() {
            // The blended matrix, in f64.
            let mut m = DMat4::ZERO;
            for (j, w) in mesh.joints[v]
                .iter()
                .zip(&mesh.weights[v])
                .chain(mesh.extra_joints[v].iter().zip(&mesh.extra_weights[v]))
            {
                m += palette[*j as usize].as_dmat4() * *w as f64;
            }
            let a = DMat3::from_mat4(m);
            let got = fast.normals[v].as_dvec3();
            // The reference job agrees.
            assert!(
                (reference.normals[v] - fast.normals[v]).length()
                    < 1e-4 * got.length().max(1.0) as f32
            );
            if kind == 1 {
                // Rotations times uniform scales: the fast path, normals by the blended
                // matrix itself (the book's).
                let direct = a * mesh.normals[v].as_dvec3();
                assert!(
                    (direct - got).length() < 1e-4 * direct.length().max(1.0),
                    "vertex {v}"
                );
                continue;
            }
            let expect: DVec3 = a.inverse().transpose() * mesh.normals[v].as_dvec3();
            let cos = got.normalize().dot(expect.normalize());
            assert!(
                cos > 1.0 - 1e-6,
                "vertex {v}: normal {got} vs inverse transpose {expect}"
            );
            // Deformed tangents stay in the deformed surface: perpendicular to the normal.
            let t = fast.tangents[v].truncate().as_dvec3().normalize();
            assert!(t.dot(got.normalize()).abs() < 1e-4, "vertex {v}");
        }
    }
}

#[test]
fn morphs_on_the_runtime_path_equal_the_reference() {
    let mut model = sinew_offline::demo::build();
    let mesh = &mut model.meshes[0];
    let n = mesh.vertex_count();
    let mut rng = Lcg(5);
    // Each target moves a different quarter of the vertices (sparse), with normals and
    // tangents.
    let mut sparse = |k: usize, scale: f32| -> sinew::Shared<Vec3> {
        (0..n)
            .map(|v| {
                if v % 4 == k {
                    rng.unit() * scale
                } else {
                    Vec3::ZERO
                }
            })
            .collect()
    };
    mesh.morph_targets = (0..4)
        .map(|k| MorphTarget {
            name: format!("t{k}"),
            positions: sparse(k, 0.05),
            normals: sparse(k, 0.1),
            tangents: sparse(k, 0.1),
        })
        .collect();
    let rig = sinew::Rig::build(&model).unwrap();
    let mut frame = sinew::Character::new(&rig);
    frame.pose(&rig, Some(0), 0.4).unwrap();
    let palette = frame.palettes[0].clone();
    let mesh = &model.meshes[0];
    for weights in [
        [0.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 0.5, 0.0],
        [0.3, -0.7, 1.2, 0.9],
    ] {
        for method in [Skinning::Linear, Skinning::DualQuaternion] {
            let fast = deform(mesh, &palette, &weights, method);
            let mut m = mesh.clone();
            let (mut p, mut nn, mut t) = (
                vec![Vec3::ZERO; n],
                vec![Vec3::ZERO; n],
                vec![Vec4::ZERO; n],
            );
            sinew::morph::morph_mesh(mesh, &weights, &mut p, &mut nn, &mut t).unwrap();
            m.positions = p.into();
            m.normals = nn.into();
            m.tangents = t.into();
            m.morph_targets.clear();
            let reference = deform(&m, &palette, &[], method);
            let palette64: Vec<DMat4> = palette.iter().map(Mat4::as_dmat4).collect();
            let lbs = skin_mesh(&palette64, &m, false);
            for v in 0..n {
                assert!(
                    (fast.positions[v] - reference.positions[v]).length() < 1e-5,
                    "{weights:?} {method:?} {v}"
                );
                assert!((fast.normals[v] - reference.normals[v]).length() < 1e-5);
                assert!((fast.tangents[v] - reference.tangents[v]).length() < 1e-5);
                if method == Skinning::Linear {
                    assert!((fast.positions[v] - lbs.positions[v]).length() < 1e-5);
                }
            }
        }
    }
    // Through the frame: weights set on the frame reach the skinned vertices.
    frame.morph_weights[0] = vec![1.0, 0.0, 0.0, 0.0];
    frame.skin(&rig, false).unwrap();
    let moved = frame.skinned[0]
        .positions
        .iter()
        .zip(deform(&model.meshes[0], &palette, &[], Skinning::Linear).positions)
        .filter(|(a, b)| (**a - *b).length() > 1e-4)
        .count();
    assert!(moved >= n / 8, "{moved} of {n} vertices moved");
}

/// A one-bone model with a rigid quad at the bone, two morph targets, and two clips whose
/// weight channels ramp differently.
fn morph_clip_model() -> sinew::Model {
    use sinew::morph::MorphChannel;
    let mut m = sinew::Model::default();
    m.skeleton.names = vec!["root".into()];
    m.skeleton.parents = vec![None];
    m.skeleton.rest = vec![sinew::Transform::IDENTITY];
    let quad = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
    m.meshes.push(Mesh {
        name: "quad".into(),
        node: Some(0),
        positions: quad.clone().into(),
        indices: vec![0, 1, 2, 0, 2, 3].into(),
        morph_targets: vec![
            MorphTarget {
                positions: vec![Vec3::Z; 4].into(),
                ..Default::default()
            },
            MorphTarget {
                positions: vec![Vec3::X; 4].into(),
                ..Default::default()
            },
        ],
        morph_weights: vec![0.25, 0.0],
        ..Default::default()
    });
    let ramp = |a: [f32; 2], b: [f32; 2]| MorphChannel {
        node: 0,
        targets: 2,
        interpolation: sinew::Interpolation::Linear,
        times: vec![0.0, 1.0],
        values: vec![a[0], a[1], b[0], b[1]],
    };
    for (name, morph) in [
        ("up", vec![ramp([0.0, 0.0], [1.0, 0.5])]),
        ("still", vec![]),
    ] {
        m.clips.push(sinew::Clip {
            frame_rate: None,
            name: name.into(),
            tracks: vec![sinew::Track {
                translation: sinew::Channel::linear(vec![0.0, 1.0], vec![Vec3::ZERO; 2]),
                ..Default::default()
            }],
            morph,
        });
    }
    m.validate().unwrap();
    m
}

#[test]
fn a_mixer_blends_morph_weights_by_layer_weight() {
    let m = morph_clip_model();
    let rig = sinew::Rig::build(&m).unwrap();
    let mut frame = sinew::Character::new(&rig);
    // One layer: the clip's own weights, as Character::pose samples them.
    let mut mixer = sinew::Mixer::new(&rig);
    mixer.play(&rig, 0, sinew::LoopMode::Clamp).unwrap();
    mixer.update(&rig, 0.5, &mut frame.locals).unwrap();
    frame.morph_weights_from_mixer(&rig, &mixer).unwrap();
    assert_eq!(frame.morph_weights[0], vec![0.5, 0.25]);
    let mut posed = sinew::Character::new(&rig);
    posed.pose(&rig, Some(0), 0.5).unwrap();
    assert_eq!(posed.morph_weights, frame.morph_weights);
    // Half-way through a cross-fade to a clip without channels: halfway to the defaults.
    mixer
        .cross_fade(&rig, 1, sinew::fade::CrossFade::new(1.0).linear())
        .unwrap();
    mixer.update(&rig, 0.5, &mut frame.locals).unwrap();
    frame.morph_weights_from_mixer(&rig, &mixer).unwrap();
    let l = mixer.layers();
    let (w0, w1) = (l[0].weight, l[1].weight);
    let t = l[0].player.time();
    let expect = [(w0 * t + w1 * 0.25) / (w0 + w1), (w0 * 0.5 * t) / (w0 + w1)];
    for (a, b) in frame.morph_weights[0].iter().zip(expect) {
        assert!(
            (a - b).abs() < 1e-6,
            "{:?} vs {expect:?}",
            frame.morph_weights[0]
        );
    }
    assert!(w0 > 0.0 && w1 > 0.0);
    // The morphed quad through Character::skin: the rigid path applies the weights.
    frame.pose_from_locals(&rig).unwrap();
    frame.skin(&rig, false).unwrap();
    let w = &frame.morph_weights[0];
    assert!((frame.skinned[0].positions[0] - Vec3::new(w[1], 0.0, w[0])).length() < 1e-6);
}
