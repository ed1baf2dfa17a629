//! Reading glTF animations: each animation's channels become one [`Clip`] (translation,
//! rotation and scale tracks of the bones, morph-weight channels of the nodes).

use glam::{Quat, Vec3};
use gltf::animation::Property;
use sinew::morph::MorphChannel;
use sinew::{Channel, Clip, Interpolation, Track};

use super::GltfError;
use super::accessor::Buffers;
use super::import::convert_interp;

/// A channel's sampler: where it is (for errors), its key times (checked to increase) and
/// interpolation.
struct Keys<'a> {
    name: &'a str,
    spath: String,
    times: Vec<f32>,
    interpolation: Interpolation,
    /// Values per key: 3 for CUBICSPLINE (in-tangent, value, out-tangent), else 1.
    per_key: usize,
}

impl<'a> Keys<'a> {
    /// The key times and interpolation of sampler `s` of animation `apath`.
    fn read(
        buf: &Buffers,
        name: &'a str,
        apath: &str,
        s: &gltf::animation::Sampler,
    ) -> Result<Self, GltfError> {
        let spath = format!("{apath}/samplers/{}", s.index());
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
        Ok(Self {
            name,
            spath,
            times,
            interpolation,
            per_key,
        })
    }

    /// `len` output values are the ones the keys need.
    fn expect(&self, len: usize) -> Result<(), GltfError> {
        if len == self.per_key * self.times.len() {
            Ok(())
        } else {
            Err(GltfError::new(
                self.name,
                format!("{}/output", self.spath),
                format!(
                    "{len} values for {} keys (expected {})",
                    self.times.len(),
                    self.per_key * self.times.len()
                ),
            ))
        }
    }

    /// The channel of these keys and `values`.
    fn channel<T>(self, values: Vec<T>) -> Channel<T> {
        Channel {
            interpolation: self.interpolation,
            times: self.times,
            values,
        }
    }
}

/// The morph-weight channel `ch` of the node of bone `bone`: a weight per morph target of
/// the node's mesh per key.
fn morph_channel(
    ch: &gltf::animation::Channel,
    buf: &Buffers,
    keys: Keys,
    bone: usize,
) -> Result<MorphChannel, GltfError> {
    let node = ch.target().node();
    let targets = node
        .mesh()
        .and_then(|m| m.primitives().next())
        .map_or(0, |p| p.morph_targets().len());
    let values: Vec<f32> = buf
        .floats::<1>(&ch.sampler().output())?
        .into_iter()
        .map(|x| x[0])
        .collect();
    let Keys {
        name,
        spath,
        times,
        interpolation,
        per_key,
    } = keys;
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
    Ok(MorphChannel {
        node: bone,
        targets,
        interpolation,
        times,
        values,
    })
}

/// Reads channel `ch` of animation `apath` into the track of its node's bone (`remap`), or
/// into `morph` for a morph-weight channel.
fn read_channel(
    ch: &gltf::animation::Channel,
    buf: &Buffers,
    name: &str,
    apath: &str,
    remap: &[usize],
    tracks: &mut [Track],
    morph: &mut Vec<MorphChannel>,
) -> Result<(), GltfError> {
    let bone = remap[ch.target().node().index()];
    let keys = Keys::read(buf, name, apath, &ch.sampler())?;
    let out = ch.sampler().output();
    let track = &mut tracks[bone];
    match ch.target().property() {
        Property::Translation | Property::Scale => {
            let values: Vec<Vec3> = buf.floats::<3>(&out)?.into_iter().map(Vec3::from).collect();
            keys.expect(values.len())?;
            let c = keys.channel(values);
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
            keys.expect(values.len())?;
            track.rotation = keys.channel(values);
        }
        Property::MorphTargetWeights => morph.push(morph_channel(ch, buf, keys, bone)?),
    }
    Ok(())
}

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
            read_channel(&ch, buf, name, &apath, remap, &mut tracks, &mut morph)?;
        }
        let clip_name = anim
            .name()
            .map_or_else(|| format!("animation{}", anim.index()), str::to_string);
        clips.push(Clip {
            frame_rate: None,
            morph,
            name: clip_name,
            tracks,
        });
    }

    Ok(clips)
}
