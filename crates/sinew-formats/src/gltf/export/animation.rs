//! Clips as glTF animations: a sampler and a channel per animated bone channel, and per
//! morph-weight channel.

use serde_json::{Value, json};
use sinew::{Channel, Interpolation, Model};

use super::{Out, interp_name};

/// One animation's samplers and the channels that use them.
#[derive(Default)]
struct Channels {
    samplers: Vec<Value>,
    channels: Vec<Value>,
}

impl Channels {
    /// A sampler of the `input` times and `output` values, and its channel driving `path`
    /// of `node`.
    fn add(&mut self, node: usize, path: &str, input: usize, output: usize, i: Interpolation) {
        self.samplers
            .push(json!({"input": input, "output": output, "interpolation": interp_name(i)}));
        self.channels.push(
            json!({"sampler": self.samplers.len() - 1, "target": {"node": node, "path": path}}),
        );
    }
}

/// A scalar accessor of `c` (key times with min/max when `bounds`, as glTF requires).
fn scalars(o: &mut Out, c: &[f32], bounds: bool) -> usize {
    o.floats(
        &c.iter().map(|x| [*x]).collect::<Vec<_>>(),
        "SCALAR",
        None,
        bounds,
    )
}

/// The translation, rotation and scale channels of bone `b`'s track.
fn track_channels(o: &mut Out, ch: &mut Channels, b: usize, t: &sinew::Track) {
    let v3 = |c: &Channel<glam::Vec3>| c.values.iter().map(|v| v.to_array()).collect::<Vec<_>>();
    if !t.translation.is_empty() {
        let (i, v) = (
            scalars(o, &t.translation.times, true),
            o.floats(&v3(&t.translation), "VEC3", None, false),
        );
        ch.add(b, "translation", i, v, t.translation.interpolation);
    }
    if !t.rotation.is_empty() {
        let q: Vec<[f32; 4]> = t.rotation.values.iter().map(|q| q.to_array()).collect();
        let (i, v) = (
            scalars(o, &t.rotation.times, true),
            o.floats(&q, "VEC4", None, false),
        );
        ch.add(b, "rotation", i, v, t.rotation.interpolation);
    }
    if !t.scale.is_empty() {
        let (i, v) = (
            scalars(o, &t.scale.times, true),
            o.floats(&v3(&t.scale), "VEC3", None, false),
        );
        ch.add(b, "scale", i, v, t.scale.interpolation);
    }
}

/// The model's clips as glTF animations (clips without keys are left out, with a warning).
pub(super) fn animations(model: &Model, o: &mut Out, warnings: &mut Vec<String>) -> Vec<Value> {
    let mut animations = Vec::new();
    for clip in &model.clips {
        let mut ch = Channels::default();
        for (b, t) in clip.tracks.iter().enumerate() {
            track_channels(o, &mut ch, b, t);
        }
        for mc in &clip.morph {
            let input = scalars(o, &mc.times, true);
            let output = scalars(o, &mc.values, false);
            ch.add(mc.node, "weights", input, output, mc.interpolation);
        }
        if ch.channels.is_empty() {
            warnings.push(format!(
                "clip '{}' has no keys: not written (glTF animations need a channel)",
                clip.name
            ));
            continue;
        }
        animations
            .push(json!({"name": clip.name, "samplers": ch.samplers, "channels": ch.channels}));
    }
    animations
}
