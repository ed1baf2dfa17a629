//! InterpolationTest.glb: STEP, LINEAR and CUBICSPLINE on translation, rotation and scale,
//! checked against the keys themselves (read with the `gltf` crate): STEP holds the previous
//! key, LINEAR passes through the midpoint, CUBICSPLINE passes through every key and follows
//! the Hermite basis between them.

use sinew_reference::harness;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[(
    "step_linear_and_cubic_spline_follow_their_keys",
    step_linear_and_cubic_spline_follow_their_keys,
)];

use gltf::animation::util::ReadOutputs;
use sinew::Character;
use sinew_formats::read_gltf_file;

/// (times, values as 4-vectors: xyz, w for rotations) of the one channel of animation `a`.
fn keys(
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    a: usize,
) -> (usize, Vec<f32>, Vec<[f32; 4]>) {
    let anim = doc.animations().nth(a).unwrap();
    let ch = anim.channels().next().unwrap();
    let r = ch.reader(|b| Some(&buffers[b.index()].0[..]));
    let times: Vec<f32> = r.read_inputs().unwrap().collect();
    let values = match r.read_outputs().unwrap() {
        ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
            v.map(|x| [x[0], x[1], x[2], 0.0]).collect()
        }
        ReadOutputs::Rotations(v) => v.into_f32().collect(),
        ReadOutputs::MorphTargetWeights(_) => unreachable!(),
    };
    (ch.target().node().index(), times, values)
}

fn step_linear_and_cubic_spline_follow_their_keys() -> Outcome {
    let p = harness::shared_file("gltf/InterpolationTest/InterpolationTest.glb")?;
    let m = read_gltf_file(&p).unwrap();
    let (doc, buffers, _) = gltf::import(&p).unwrap();
    let f_rig = sinew::Rig::build(&m).unwrap();
    let mut f = Character::new(&f_rig);
    for (a, clip) in m.clips.iter().enumerate() {
        let (node, times, values) = keys(&doc, &buffers, a);
        let bone = m.bone_nodes.iter().position(|n| *n == node).unwrap();
        let prop = |f: &Character| -> [f32; 4] {
            let l = f.locals[bone];
            if clip.name.contains("Translation") {
                l.translation.extend(0.0).to_array()
            } else if clip.name.contains("Scale") {
                l.scale.extend(0.0).to_array()
            } else {
                l.rotation.to_array()
            }
        };
        let cubic = clip.name.starts_with("CubicSpline");
        let val = |i: usize| if cubic { values[3 * i + 1] } else { values[i] };
        let close = |x: [f32; 4], y: [f32; 4], tol: f32| {
            x.iter().zip(&y).all(|(a, b)| (a - b).abs() <= tol)
        };
        for i in 0..times.len() - 1 {
            // At each key: the key's value.
            f.pose(&f_rig, Some(a), times[i]).unwrap();
            assert!(
                close(prop(&f), val(i), 1e-5),
                "{} key {i}: {:?} vs {:?}",
                clip.name,
                prop(&f),
                val(i)
            );
            let mid = 0.5 * (times[i] + times[i + 1]);
            f.pose(&f_rig, Some(a), mid).unwrap();
            let got = prop(&f);
            if clip.name.starts_with("Step") {
                assert_eq!(got, val(i), "{} holds key {i}", clip.name);
            } else if clip.name.starts_with("Linear") && !clip.name.contains("Rotation") {
                let e: [f32; 4] = std::array::from_fn(|k| 0.5 * (val(i)[k] + val(i + 1)[k]));
                assert!(close(got, e, 1e-5), "{}: {got:?} vs {e:?}", clip.name);
            } else if cubic {
                // Hermite at s = 1/2: (v0 + v1)/2 + dt/8 (out0 - in1).
                let dt = times[i + 1] - times[i];
                let mut e: [f32; 4] = std::array::from_fn(|k| {
                    0.5 * (val(i)[k] + val(i + 1)[k])
                        + dt / 8.0 * (values[3 * i + 2][k] - values[3 * i + 3][k])
                });
                if clip.name.contains("Rotation") {
                    let l = e.iter().map(|x| x * x).sum::<f32>().sqrt();
                    e = e.map(|x| x / l);
                }
                assert!(close(got, e, 1e-5), "{}: {got:?} vs {e:?}", clip.name);
            }
        }
        // Past the end: the last key.
        f.pose(&f_rig, Some(a), times[times.len() - 1] + 1.0)
            .unwrap();
        assert!(
            close(prop(&f), val(times.len() - 1), 1e-6),
            "{} after the end",
            clip.name
        );
    }
    Ok(())
}
