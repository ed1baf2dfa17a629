//! The pose figures: one clip played to palettes, two normal layers and an additive one,
//! IK on the posed skeleton, and the three steps of a pose alone.

use std::hint::black_box;

use anyhow::Result;
use glam::{Mat4, Vec3};
use sinew::pose::{local_to_model, skinning_matrices};
use sinew::{Character, LoopMode, Model, Rig};

use super::median_ns;

/// The pose figures (ns per call) and what the later measurements skin with.
pub(crate) struct PoseFigures {
    /// One clip: sample, root motion, to-root and palette, advancing one 60 Hz frame.
    pub pose_ns: f64,
    /// Two normal layers and an additive one, sample to palette.
    pub blend2_ns: f64,
    /// A two-bone and an aim job (None without a chain of three bones).
    pub ik_ns: Option<f64>,
    /// Sampling alone.
    pub sample_ns: f64,
    /// To-root alone.
    pub to_root_ns: f64,
    /// The palette alone.
    pub palette_ns: f64,
    /// The palettes of the last pose, per skin.
    pub palettes: Vec<Vec<Mat4>>,
    /// The mixer's heap bytes (for the crowd's memory budget).
    pub mixer_heap_bytes: usize,
}

/// Measures the pose figures of `model` (`skin`: the skin the steps' palette is for).
pub(crate) fn measure(model: &Model, rig: &Rig, skin: usize) -> Result<PoseFigures> {
    // Pose: runtime animation, advancing one 60 Hz frame per call, then to-root and palette.
    let mut inst = Character::playing(rig, 0, 0.0, 1.0, LoopMode::Loop)?;
    let pose_ns = median_ns(|| {
        inst.update(rig, 1.0 / 60.0).unwrap();
        black_box(&inst.palettes);
    });
    let (blend2_ns, layered) = measure_layers(model)?;
    // IK: a two-bone chain ending at the deepest bone and an aim at the same chain's start,
    // each re-running to-root from its first joint (on the last posed skeleton).
    let ik_ns = ik_bench(model, &layered)?;
    let (sample_ns, to_root_ns, palette_ns) = measure_steps(model, rig, skin)?;
    Ok(PoseFigures {
        pose_ns,
        blend2_ns,
        ik_ns,
        sample_ns,
        to_root_ns,
        palette_ns,
        palettes: inst.palettes.clone(),
        mixer_heap_bytes: inst.mixer.heap_bytes(),
    })
}

/// Layers: two normal layers (clip 0 and the second clip, or clip 0 at another phase) and one
/// additive layer (the second clip's delta from its start), sample to palette; the time and
/// the posed character.
fn measure_layers(model: &Model) -> Result<(f64, Character)> {
    let second = 1 % model.clips.len();
    let mut layered_rig = sinew::Rig::build(model)?;
    let delta = sinew_offline::additive::add_to_rig(
        &mut layered_rig,
        model,
        second,
        sinew_offline::additive::Reference::Start,
    )?;
    let mut layered = Character::playing(&layered_rig, 0, 0.0, 1.0, LoopMode::Loop)?;
    let options = |weight| sinew::mixer::LayerOptions {
        weight,
        ..Default::default()
    };
    let l = layered
        .mixer
        .add_layer(&layered_rig, second, options(0.5))?;
    if second == 0
        && let Some(layer) = layered.mixer.layer_mut(l)
    {
        layer
            .player
            .seek(0.5 * (layer.player.start() + layer.player.end()));
    }
    layered.mixer.add_layer(&layered_rig, delta, options(0.7))?;
    let ns = median_ns(|| {
        layered.update(&layered_rig, 1.0 / 60.0).unwrap();
        black_box(&layered.palettes);
    });
    Ok((ns, layered))
}

/// The three steps of a pose, alone (same buffers): sampling, to-root, palette.
fn measure_steps(model: &Model, rig: &Rig, skin: usize) -> Result<(f64, f64, f64)> {
    let anims = rig.animations();
    let mut cursor = anims[0].cursor();
    let (start, end) = model.clips[0].time_range();
    let mut ts = start;
    let mut locals = model.skeleton.rest.clone();
    let sample_ns = median_ns(|| {
        ts += 1.0 / 60.0;
        if ts > end {
            ts = start;
        }
        anims[0]
            .sample(&mut cursor, &model.skeleton.rest, ts, &mut locals)
            .unwrap();
        black_box(&locals);
    });
    let mut mats = vec![Mat4::IDENTITY; model.skeleton.len()];
    let to_root_ns = median_ns(|| {
        local_to_model(
            &model.skeleton.parents,
            black_box(&locals),
            Mat4::IDENTITY,
            &mut mats,
        )
        .unwrap();
        black_box(&mats);
    });
    let sk = &model.skins[skin];
    let mut pal = vec![Mat4::IDENTITY; sk.joints.len()];
    let palette_ns = median_ns(|| {
        skinning_matrices(black_box(&mats), &sk.joints, &sk.inverse_binds, &mut pal).unwrap();
        black_box(&pal);
    });
    Ok((sample_ns, to_root_ns, palette_ns))
}

/// One two-bone and one aim IK job on the pose of `posed`, in ns; `None` without a chain of
/// three bones.
fn ik_bench(model: &sinew::Model, posed: &sinew::Character) -> Result<Option<f64>> {
    use sinew::ik::{AimIk, TwoBoneIk, aim, two_bone};
    let s = &model.skeleton;
    let Some(end) = (0..s.len())
        .filter(|&b| s.depth(b) >= 2)
        .max_by_key(|&b| (s.depth(b), b))
    else {
        return Ok(None);
    };
    let mid = s.parents[end].unwrap_or(0);
    let start = s.parents[mid].unwrap_or(0);
    let (mut locals, mut mats) = (posed.locals.clone(), posed.to_root.clone());
    let p = |b: usize| mats[b].w_axis.truncate();
    let (a, c) = (p(start), p(end));
    // A target a little closer than the end is now, bending toward an arbitrary side.
    let leg = TwoBoneIk::new(start, mid, end, a + (c - a) * 0.8, Vec3::new(0.3, 0.2, 1.0));
    let look = AimIk::new(
        start,
        Vec3::Z,
        Vec3::Y,
        Vec3::Y,
        a + Vec3::new(1.0, 0.5, 2.0),
    );
    let parents = &s.parents;
    two_bone(parents, &leg, &mut locals, &mut mats)?;
    aim(parents, &look, &mut locals, &mut mats)?;
    Ok(Some(median_ns(|| {
        two_bone(parents, black_box(&leg), &mut locals, &mut mats).unwrap();
        aim(parents, black_box(&look), &mut locals, &mut mats).unwrap();
        black_box(&mats);
    })))
}
