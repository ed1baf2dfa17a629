//! FBX animation stacks as clips: node transforms baked by ufbx at the file's frame rate
//! (curves sampled, pivots and pre/post rotations folded in), with key reduction that keeps
//! every frame's pose.

use sinew::morph::MorphChannel;
use sinew::{Channel, Clip, Interpolation, Track};

use super::mesh::MorphNode;
use super::nodes::Nodes;
use super::scene::{quat, vec3};
use super::{FbxError, FbxErrorKind};

/// A clip per animation stack (stacks with no animated node are left out, with a note).
pub(super) fn read_clips(
    file: &str,
    scene: &ufbx::Scene,
    nodes: &Nodes,
    morph_nodes: &[MorphNode],
    warnings: &mut Vec<String>,
) -> Result<Vec<Clip>, FbxError> {
    let fps = scene.settings.frames_per_second;
    let rate = if fps.is_finite() && fps > 0.0 {
        fps
    } else {
        30.0
    };
    let mut clips = Vec::with_capacity(scene.anim_stacks.len());
    for stack in scene.anim_stacks.iter() {
        let name = stack.element.name.to_string();
        let baked = bake(file, scene, stack, rate)?;
        let mut clip = clip_of(&name, &baked, scene, nodes, rate);
        clip.morph = morph_channels(&baked, morph_nodes);
        let still = clip
            .tracks
            .iter()
            .all(|t| t.translation.is_empty() && t.rotation.is_empty() && t.scale.is_empty());
        if still && clip.morph.is_empty() {
            warnings.push(format!("animation stack '{name}' moves no node: left out"));
            continue;
        }
        clips.push(clip);
    }
    Ok(clips)
}

/// The stack's node transforms, sampled at `rate` frames per second where curves are not
/// linear, keys kept where removing them would move a frame's pose.
fn bake(
    file: &str,
    scene: &ufbx::Scene,
    stack: &ufbx::AnimStack,
    rate: f64,
) -> Result<ufbx::BakedAnimRoot, FbxError> {
    let opts = ufbx::BakeOpts {
        resample_rate: rate,
        // Files sampled at the frame rate are kept as they are.
        minimum_sample_rate: rate * 0.99,
        key_reduction_enabled: true,
        key_reduction_rotation: true,
        ..Default::default()
    };
    ufbx::bake_anim(scene, &stack.anim, opts).map_err(|e| {
        FbxError::of(
            file,
            format!("animation stack '{}'", stack.element.name),
            FbxErrorKind::Parse(format!("{e:?}").trim().to_string()),
        )
    })
}

/// The baked node tracks as a clip over the skeleton (nodes the stack leaves alone keep
/// empty channels: their rest values).
fn clip_of(
    name: &str,
    baked: &ufbx::BakedAnim,
    scene: &ufbx::Scene,
    nodes: &Nodes,
    rate: f64,
) -> Clip {
    let mut tracks = vec![Track::default(); nodes.skeleton.len()];
    for n in baked.nodes.iter() {
        let Some(node) = scene.nodes.get(n.typed_id as usize) else {
            continue;
        };
        let track = &mut tracks[nodes.bone(node)];
        track.translation = channel(&n.translation_keys, |k| (k.time, vec3(k.value)));
        track.rotation = channel(&n.rotation_keys, |k| (k.time, quat(k.value).normalize()));
        track.scale = channel(&n.scale_keys, |k| (k.time, vec3(k.value)));
    }
    Clip {
        frame_rate: Some(rate as f32),
        name: name.to_string(),
        tracks,
        morph: Vec::new(),
    }
}

/// Linear keys from baked ones (times strictly increasing: equal f32 times merged).
fn channel<K, T: Copy>(keys: &[K], key: impl Fn(&K) -> (f64, T)) -> Channel<T> {
    let (mut times, mut values): (Vec<f32>, Vec<T>) = (Vec::new(), Vec::new());
    for k in keys {
        let (t, v) = key(k);
        let t = t as f32;
        match times.last() {
            Some(&last) if t <= last => {
                // A step baked as two keys at (almost) one time: the later value wins.
                if let Some(l) = values.last_mut() {
                    *l = v;
                }
            }
            _ => {
                times.push(t);
                values.push(v);
            }
        }
    }
    Channel::linear(times, values)
}

/// A weight channel per node with morph targets whose blend channels the stack animates:
/// each channel's `DeformPercent` (0 to 100) at the union of their key times and of the
/// times it crosses an in-between shape's weight, as weights (0 to 1) spread over the
/// channel's shapes (piecewise linear between those times, as the blend is); a target whose
/// channel has no keys keeps its saved weight.
fn morph_channels(baked: &ufbx::BakedAnim, morph_nodes: &[MorphNode]) -> Vec<MorphChannel> {
    let curve = |element: u32| -> Option<Vec<(f32, f32)>> {
        let e = baked.elements.iter().find(|e| e.element_id == element)?;
        let p = e.props.iter().find(|p| p.name == "DeformPercent")?;
        Some(
            p.keys
                .iter()
                .map(|k| (k.time as f32, (k.value.x / 100.0) as f32))
                .collect(),
        )
    };
    let mut out = Vec::new();
    for MorphNode {
        node,
        sources,
        weights: defaults,
    } in morph_nodes
    {
        let curves: Vec<Option<Vec<(f32, f32)>>> =
            sources.iter().map(|s| curve(s.channel)).collect();
        let mut times: Vec<f32> = curves.iter().flatten().flatten().map(|k| k.0).collect();
        for (c, source) in curves.iter().zip(sources) {
            if let Some(keys) = c {
                let inner = &source.full[..source.full.len().saturating_sub(1)];
                crossings(keys, inner, &mut times);
            }
        }
        times.sort_by(f32::total_cmp);
        times.dedup();
        if times.is_empty() {
            continue;
        }
        let mut values = Vec::with_capacity(times.len() * sources.len());
        for &t in &times {
            for ((c, default), source) in curves.iter().zip(defaults).zip(sources) {
                values.push(
                    c.as_deref()
                        .map_or(*default, |keys| source.weight(linear_at(keys, t))),
                );
            }
        }
        out.push(MorphChannel {
            node: *node,
            targets: sources.len(),
            interpolation: Interpolation::Linear,
            times,
            values,
        });
    }
    out
}

/// Adds to `times` each time the piecewise-linear `keys` pass one of the `weights`
/// strictly between two keys.
fn crossings(keys: &[(f32, f32)], weights: &[f32], times: &mut Vec<f32>) {
    for pair in keys.windows(2) {
        let ((t0, w0), (t1, w1)) = (pair[0], pair[1]);
        for &b in weights {
            if (w0 < b && b < w1) || (w1 < b && b < w0) {
                times.push(t0 + (b - w0) / (w1 - w0) * (t1 - t0));
            }
        }
    }
}

/// The piecewise-linear value of `keys` (time, value; times increasing) at `t`, held past
/// the ends.
fn linear_at(keys: &[(f32, f32)], t: f32) -> f32 {
    let i = keys.partition_point(|k| k.0 <= t);
    match (i.checked_sub(1).map(|j| keys[j]), keys.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0),
        (Some(a), _) => a.1,
        (None, Some(b)) => b.1,
        (None, None) => 0.0,
    }
}
