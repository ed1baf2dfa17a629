//! Reading glTF animations: each animation's channels become one [`Clip`] (translation,
//! rotation and scale tracks of the bones, morph-weight channels of the nodes).

use glam::{Quat, Vec3};
use gltf::animation::Property;
use sinew::morph::MorphChannel;
use sinew::{Channel, Clip, Interpolation, Track};

use super::GltfError;
use super::accessor::Buffers;
use super::import::convert_interp;

/// Every animation of `doc` as a clip over `bones` bones (`remap[node]` is a node's bone).
pub(crate) fn read_clips(
    doc: &gltf::Document,
    buf: &Buffers,
    name: &str,
    remap: &[usize],
    bones: usize,
) -> Result<Vec<Clip>, GltfError> {
    let mut clips = Vec::new();
    for anim in doc.animations() {
        let apath = format!("/animations/{}", anim.index());
        let mut tracks = vec![Track::default(); bones];
        let mut morph = Vec::new();
        for ch in anim.channels() {
            let s = ch.sampler();
            let spath = format!("{apath}/samplers/{}", s.index());
            let bone = remap[ch.target().node().index()];
            let times: Vec<f32> = buf
                .floats::<1>(&s.input())?
                .into_iter()
                .map(|x| x[0])
                .collect();
            for i in 1..times.len() {
                if times[i] <= times[i - 1] {
                    return Err(GltfError::new(
                        name,
                        format!("{spath}/input"),
                        format!(
                            "key {i}: time {} is not after {} (key times must increase)",
                            times[i],
                            times[i - 1]
                        ),
                    ));
                }
            }
            let interpolation = convert_interp(s.interpolation());
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            let out = s.output();
            let expect = |len: usize| {
                if len == per_key * times.len() {
                    Ok(())
                } else {
                    Err(GltfError::new(
                        name,
                        format!("{spath}/output"),
                        format!(
                            "{len} values for {} keys (expected {})",
                            times.len(),
                            per_key * times.len()
                        ),
                    ))
                }
            };
            let track = &mut tracks[bone];
            match ch.target().property() {
                Property::Translation | Property::Scale => {
                    let values: Vec<Vec3> =
                        buf.floats::<3>(&out)?.into_iter().map(Vec3::from).collect();
                    expect(values.len())?;
                    let c = Channel {
                        interpolation,
                        times,
                        values,
                    };
                    if ch.target().property() == Property::Translation {
                        track.translation = c
                    } else {
                        track.scale = c
                    }
                }
                Property::Rotation => {
                    let values: Vec<Quat> = buf
                        .floats::<4>(&out)?
                        .into_iter()
                        .map(Quat::from_array)
                        .collect();
                    expect(values.len())?;
                    track.rotation = Channel {
                        interpolation,
                        times,
                        values,
                    };
                }
                Property::MorphTargetWeights => {
                    let node = ch.target().node();
                    let targets = node
                        .mesh()
                        .and_then(|m| m.primitives().next())
                        .map_or(0, |p| p.morph_targets().len());
                    let values: Vec<f32> =
                        buf.floats::<1>(&out)?.into_iter().map(|x| x[0]).collect();
                    if targets == 0 || values.len() != per_key * targets * times.len() {
                        return Err(GltfError::new(
                            name,
                            format!("{spath}/output"),
                            format!(
                                "{} weights for {} keys of node {} with {targets} morph targets (expected {})",
                                values.len(),
                                times.len(),
                                node.index(),
                                per_key * targets * times.len()
                            ),
                        ));
                    }
                    morph.push(MorphChannel {
                        node: bone,
                        targets,
                        interpolation,
                        times,
                        values,
                    });
                }
            }
        }
        let clip_name = anim
            .name()
            .map_or_else(|| format!("animation{}", anim.index()), str::to_string);
        clips.push(Clip {
            morph,
            name: clip_name,
            tracks,
        });
    }

    Ok(clips)
}
