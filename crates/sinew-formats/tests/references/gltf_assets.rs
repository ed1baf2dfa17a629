//! glTF assets of `../shared/data/gltf`: three.js's reference for CesiumMan, and for every
//! skinned asset an independent f64 implementation of the glTF spec (node animation,
//! world matrices, joint matrices, skinning) over the `gltf` crate's own accessor readers.

use sinew_reference::harness;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    ("cesium_man_matches_three_js", cesium_man_matches_three_js),
    (
        "every_skinned_asset_matches_an_independent_f64_implementation",
        every_skinned_asset_matches_an_independent_f64_implementation,
    ),
    (
        "joint_and_weight_component_types_skin_identically",
        joint_and_weight_component_types_skin_identically,
    ),
];

use std::path::Path;

use glam::{DMat4, DQuat, DVec3, DVec4};
use gltf::animation::util::ReadOutputs;
use serde_json::Value;
use sinew::{Character, Model};
use sinew_formats::read_gltf_file;

const SKINNED: [&str; 23] = [
    "RiggedSimple/RiggedSimple.glb",
    "RiggedFigure/RiggedFigure.glb",
    "SimpleSkin/glTF/SimpleSkin.gltf",
    "CesiumMan/CesiumMan.glb",
    "BrainStem/BrainStem.glb",
    "Fox/Fox.glb",
    "RecursiveSkeletons/RecursiveSkeletons.glb",
    "RobotExpressive/RobotExpressive.glb",
    "AssetGenerator_Animation_Skin/Animation_Skin_00.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_01.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_02.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_03.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_04.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_05.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_06.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_07.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_08.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_09.gltf",
    "AssetGenerator_Animation_SkinType/Animation_SkinType_00.gltf",
    "AssetGenerator_Animation_SkinType/Animation_SkinType_01.gltf",
    "AssetGenerator_Animation_SkinType/Animation_SkinType_02.gltf",
    "AssetGenerator_Animation_SkinType/Animation_SkinType_03.gltf",
    "InterpolationTest/InterpolationTest.glb",
];

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Size of a model for tolerances: the largest extent of its bind-pose positions.
fn size(m: &Model) -> f32 {
    let mut lo = glam::Vec3::MAX;
    let mut hi = glam::Vec3::MIN;
    for p in m.meshes.iter().flat_map(|m| &m.positions) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).max_element().max(1e-6)
}

fn cesium_man_matches_three_js() -> Outcome {
    let p = harness::shared_file("gltf/CesiumMan/CesiumMan.glb")?;
    let rp = harness::shared_file("gltf/CesiumMan/reference.json")?;
    let r: Value = serde_json::from_slice(&std::fs::read(rp).unwrap()).unwrap();
    let m = read_gltf_file(&p).unwrap();
    let tol = 1e-5 * size(&m) as f64;
    let bone_of_node: Vec<usize> = (0..m.bone_nodes.len())
        .map(|n| m.bone_nodes.iter().position(|x| *x == n).unwrap())
        .collect();
    let f_rig = sinew::Rig::build(&m).unwrap();
    let mut f = Character::new(&f_rig);
    let samples = r["clips"][0]["samples"].as_array().unwrap();
    assert!(samples.len() >= 8);
    for s in samples {
        let t = s["t"].as_f64().unwrap() as f32;
        f.evaluate(&f_rig, Some(0), t, false).unwrap();
        for (node, w) in s["nodeWorld"].as_array().unwrap().iter().enumerate() {
            let ours = f.to_root[bone_of_node[node]].to_cols_array();
            for (a, b) in ours.iter().zip(floats(w)) {
                assert!(
                    (*a as f64 - b).abs() <= 1e-4_f64.max(tol),
                    "t={t} node {node}: {a} vs {b}"
                );
            }
        }
        let si = &s["skinInstances"][0];
        for (j, jm) in si["jointMatrices"].as_array().unwrap().iter().enumerate() {
            for (a, b) in f.palettes[0][j].to_cols_array().iter().zip(floats(jm)) {
                assert!((*a as f64 - b).abs() <= 1e-4, "t={t} joint {j}: {a} vs {b}");
            }
        }
        let pos = floats(&s["meshes"][0]["positions"]);
        let ours = &f.skinned[0].positions;
        assert_eq!(pos.len(), 3 * ours.len());
        let worst = ours
            .iter()
            .enumerate()
            .map(|(v, p)| {
                (0..3)
                    .map(|k| (p[k] as f64 - pos[3 * v + k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        assert!(
            worst <= tol,
            "t={t}: positions off by {worst} (tolerance {tol})"
        );
    }
    Ok(())
}

/// One animation channel: (node, property 0/1/2 = T/R/S, interpolation, times, values).
type ChannelRef = (
    usize,
    u8,
    gltf::animation::Interpolation,
    Vec<f64>,
    Vec<DVec4>,
);

/// One skinned primitive: (node, skin, positions, joints, weights).
type PrimitiveRef = (
    usize,
    Option<usize>,
    Vec<DVec3>,
    Vec<[u16; 4]>,
    Vec<[f64; 4]>,
);

/// glTF spec sampling in f64 from the gltf crate's readers.
struct Reference {
    parents: Vec<Option<usize>>,
    rest: Vec<(DVec3, DQuat, DVec3)>,
    /// Per animation, its channels (values as DVec4).
    channels: Vec<Vec<ChannelRef>>,
    skins: Vec<(Vec<usize>, Vec<DMat4>)>,
    /// Every skinned primitive.
    prims: Vec<PrimitiveRef>,
}

fn reference(path: &Path) -> Reference {
    let (doc, buffers, _) = gltf::import(path).unwrap();
    let get = |b: gltf::Buffer| Some(&buffers[b.index()].0[..]);
    let mut parents = vec![None; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            parents[c.index()] = Some(n.index());
        }
    }
    let rest = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            (
                DVec3::from(t.map(f64::from)),
                DQuat::from_array(r.map(f64::from)),
                DVec3::from(s.map(f64::from)),
            )
        })
        .collect();
    let channels = doc
        .animations()
        .map(|a| {
            a.channels()
                .filter_map(|c| {
                    let rd = c.reader(get);
                    let times: Vec<f64> = rd.read_inputs()?.map(f64::from).collect();
                    let (prop, values): (u8, Vec<DVec4>) = match rd.read_outputs()? {
                        ReadOutputs::Translations(v) => (
                            0,
                            v.map(|x| DVec4::new(x[0] as f64, x[1] as f64, x[2] as f64, 0.0))
                                .collect(),
                        ),
                        ReadOutputs::Rotations(v) => (
                            1,
                            v.into_f32()
                                .map(|x| DVec4::from(x.map(f64::from)))
                                .collect(),
                        ),
                        ReadOutputs::Scales(v) => (
                            2,
                            v.map(|x| DVec4::new(x[0] as f64, x[1] as f64, x[2] as f64, 0.0))
                                .collect(),
                        ),
                        ReadOutputs::MorphTargetWeights(_) => return None,
                    };
                    Some((
                        c.target().node().index(),
                        prop,
                        c.sampler().interpolation(),
                        times,
                        values,
                    ))
                })
                .collect()
        })
        .collect();
    let skins = doc
        .skins()
        .map(|s| {
            let joints: Vec<usize> = s.joints().map(|j| j.index()).collect();
            let ibm = match s.reader(get).read_inverse_bind_matrices() {
                Some(i) => i
                    .map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from))))
                    .collect(),
                None => vec![DMat4::IDENTITY; joints.len()],
            };
            (joints, ibm)
        })
        .collect();
    let mut prims = Vec::new();
    for n in doc.nodes() {
        let Some(mesh) = n.mesh() else { continue };
        for p in mesh.primitives() {
            let rd = p.reader(get);
            let pos: Vec<DVec3> = rd
                .read_positions()
                .unwrap()
                .map(|x| DVec3::from(x.map(f64::from)))
                .collect();
            let (js, ws) = match (rd.read_joints(0), rd.read_weights(0), n.skin()) {
                (Some(j), Some(w), Some(_)) => (
                    j.into_u16().collect(),
                    w.into_f32().map(|x| x.map(f64::from)).collect(),
                ),
                _ => (Vec::new(), Vec::new()),
            };
            prims.push((n.index(), n.skin().map(|s| s.index()), pos, js, ws));
        }
    }
    Reference {
        parents,
        rest,
        channels,
        skins,
        prims,
    }
}

fn sample(
    interp: gltf::animation::Interpolation,
    times: &[f64],
    v: &[DVec4],
    t: f64,
    rot: bool,
) -> DVec4 {
    use gltf::animation::Interpolation::*;
    let cubic = interp == CubicSpline;
    let val = |i: usize| if cubic { v[3 * i + 1] } else { v[i] };
    let n = times.len();
    if t <= times[0] {
        return if cubic && rot {
            val(0).normalize()
        } else {
            val(0)
        };
    }
    if t >= times[n - 1] {
        return if cubic && rot {
            val(n - 1).normalize()
        } else {
            val(n - 1)
        };
    }
    let i = (0..n - 1).rev().find(|&i| times[i] <= t).unwrap();
    let dt = times[i + 1] - times[i];
    let s = (t - times[i]) / dt;
    match interp {
        Step => v[i],
        Linear if rot => {
            let (a, mut b) = (v[i], v[i + 1]);
            let mut c = a.dot(b);
            if c < 0.0 {
                b = -b;
                c = -c;
            }
            if c > 1.0 - 1e-9 {
                return a * (1.0 - s) + b * s;
            }
            // Non-unit keys are slerped as stored, angle from the raw dot product (three.js's
            // slerpFlat and DirectXMath both do this).
            let om = c.min(1.0).acos();
            a * (((1.0 - s) * om).sin() / om.sin()) + b * ((s * om).sin() / om.sin())
        }
        Linear => v[i] + (v[i + 1] - v[i]) * s,
        CubicSpline => {
            let (s2, s3) = (s * s, s * s * s);
            let p = v[3 * i + 1] * (2.0 * s3 - 3.0 * s2 + 1.0)
                + v[3 * i + 2] * dt * (s3 - 2.0 * s2 + s)
                + v[3 * i + 4] * (-2.0 * s3 + 3.0 * s2)
                + v[3 * i + 3] * dt * (s3 - s2);
            if rot { p.normalize() } else { p }
        }
    }
}

fn world(r: &Reference, anim: Option<usize>, t: f64) -> Vec<DMat4> {
    let mut local = r.rest.clone();
    if let Some(a) = anim {
        for (node, prop, interp, times, values) in &r.channels[a] {
            let v = sample(*interp, times, values, t, *prop == 1);
            match prop {
                0 => local[*node].0 = v.truncate(),
                1 => local[*node].1 = DQuat::from_vec4(v),
                _ => local[*node].2 = v.truncate(),
            }
        }
    }
    fn w(
        r: &Reference,
        local: &[(DVec3, DQuat, DVec3)],
        n: usize,
        memo: &mut Vec<Option<DMat4>>,
    ) -> DMat4 {
        if let Some(m) = memo[n] {
            return m;
        }
        let (t, q, s) = local[n];
        let l = DMat4::from_scale_rotation_translation(s, q, t);
        let m = match r.parents[n] {
            Some(p) => w(r, local, p, memo) * l,
            None => l,
        };
        memo[n] = Some(m);
        m
    }
    let mut memo = vec![None; r.parents.len()];
    (0..r.parents.len())
        .map(|n| w(r, &local, n, &mut memo))
        .collect()
}

fn every_skinned_asset_matches_an_independent_f64_implementation() -> Outcome {
    let mut checked = 0;
    for rel in SKINNED {
        let path = harness::shared_file(&format!("gltf/{rel}"))?;
        let m = read_gltf_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let r = reference(&path);
        let tol = 1e-5 * size(&m) as f64;
        let f_rig = sinew::Rig::build(&m).unwrap();
        let mut f = Character::new(&f_rig);
        let anims: Vec<Option<usize>> = if m.clips.is_empty() {
            vec![None]
        } else {
            (0..m.clips.len()).map(Some).collect()
        };
        for anim in anims {
            let end = anim.map_or(0.0, |a| m.clips[a].end_time() as f64);
            for k in 0..=12 {
                // From before the first key to past the end.
                let t = (-0.1 + (end + 0.6) * k as f64 / 12.0) as f32;
                f.evaluate(&f_rig, anim, t, false).unwrap();
                let wm = world(&r, anim, t as f64);
                for (b, node) in m.bone_nodes.iter().enumerate() {
                    let d = (f.to_root[b].as_dmat4() - wm[*node])
                        .to_cols_array()
                        .iter()
                        .fold(0.0f64, |a, x| a.max(x.abs()));
                    let scale = wm[*node]
                        .to_cols_array()
                        .iter()
                        .fold(1.0f64, |a, x| a.max(x.abs()));
                    assert!(
                        d <= 2e-5 * scale,
                        "{rel} anim {anim:?} t={t}: node {node} world off by {d}"
                    );
                }
                for (mi, (node, skin, pos, js, ws)) in r.prims.iter().enumerate() {
                    let ours = &f.skinned[mi];
                    let Some(skin) = skin.filter(|_| !js.is_empty()) else {
                        continue;
                    };
                    let (joints, ibm) = &r.skins[skin];
                    let to_mesh = wm[*node].inverse();
                    let jm: Vec<DMat4> = joints
                        .iter()
                        .zip(ibm)
                        .map(|(j, i)| to_mesh * wm[*j] * *i)
                        .collect();
                    let mut worst = 0.0f64;
                    for v in 0..pos.len() {
                        let sum: f64 = ws[v].iter().sum();
                        let w = if sum > 0.0 {
                            ws[v].map(|x| x / sum)
                        } else {
                            [1.0, 0.0, 0.0, 0.0]
                        };
                        let p: DVec3 = (0..4)
                            .map(|i| jm[js[v][i] as usize].transform_point3(pos[v]) * w[i])
                            .sum();
                        worst = worst.max((ours.positions[v].as_dvec3() - p).abs().max_element());
                    }
                    assert!(
                        worst <= tol,
                        "{rel} anim {anim:?} t={t} primitive {mi}: positions off by {worst} (tolerance {tol})"
                    );
                }
            }
        }
        checked += 1;
    }
    if checked > 0 {
        assert_eq!(checked, SKINNED.len());
    }
    Ok(())
}

fn joint_and_weight_component_types_skin_identically() -> Outcome {
    let base = harness::shared_file("gltf/AssetGenerator_Animation_Skin/Animation_Skin_00.gltf")?;
    let b = read_gltf_file(&base).unwrap();
    let fb_rig = sinew::Rig::build(&b).unwrap();
    let mut fb = Character::new(&fb_rig);
    fb.evaluate(&fb_rig, None, 0.0, false).unwrap();
    for i in 0..4 {
        let p = harness::shared_file(&format!(
            "gltf/AssetGenerator_Animation_SkinType/Animation_SkinType_0{i}.gltf"
        ))?;
        let m = read_gltf_file(&p).unwrap();
        let f_rig = sinew::Rig::build(&m).unwrap();
        let mut f = Character::new(&f_rig);
        f.evaluate(&f_rig, None, 0.0, false).unwrap();
        for (a, c) in f.skinned[0].positions.iter().zip(&fb.skinned[0].positions) {
            assert!(
                (*a - *c).abs().max_element() < 1e-5,
                "SkinType_0{i}: {a} vs {c}"
            );
        }
    }
    Ok(())
}
