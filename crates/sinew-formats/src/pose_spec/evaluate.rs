//! Evaluating a resolved spec into a character: sample, blend, IK, palettes.

use sinew::blend::{Layer, blend_layers};
use sinew::ik::{aim, two_bone};
use sinew::{Character, Rig, Transform};

use super::{IkJob, PoseSpec, PoseSpecError, ResolvedLayer};

impl PoseSpec {
    /// Samples every layer, blends them, runs the IK jobs in order and computes the palettes
    /// into `character` (made for `rig`, the rig the spec was resolved with).
    pub fn evaluate(&mut self, rig: &Rig, character: &mut Character) -> Result<(), PoseSpecError> {
        let (normal_poses, additive_poses) = self.poses.split_at_mut(self.layers.len());
        sample_layers(rig, &self.file, "layers", &self.layers, false, normal_poses)?;
        sample_layers(
            rig,
            &self.file,
            "additive",
            &self.additive,
            true,
            additive_poses,
        )?;
        let normal = weighted(&self.layers, normal_poses);
        let additive = weighted(&self.additive, additive_poses);
        let job_error = |path: &str| {
            let file = self.file.clone();
            let path = path.to_string();
            move |source| PoseSpecError::Job { file, path, source }
        };
        let rest = &rig.skeleton().rest;
        blend_layers(
            rest,
            &normal,
            &additive,
            self.threshold,
            &mut character.locals,
        )
        .map_err(job_error("layers"))?;
        character
            .pose_from_locals(rig)
            .map_err(job_error("layers"))?;
        self.ik_reached.clear();
        let parents = &rig.skeleton().parents;
        for (i, job) in self.ik.iter().enumerate() {
            let (locals, to_root) = (&mut character.locals, &mut character.to_root);
            let reached = match job {
                IkJob::TwoBone(j) => two_bone(parents, j, locals, to_root),
                IkJob::Aim(j) => aim(parents, j, locals, to_root),
            }
            .map_err(job_error(&format!("ik[{i}]")))?;
            self.ik_reached.push(reached);
        }
        if !self.ik.is_empty() {
            character.pose_from_locals(rig).map_err(job_error("ik"))?;
        }
        Ok(())
    }
}

/// Samples each layer's animation at its time into `poses` (additive ones over identity).
fn sample_layers(
    rig: &Rig,
    file: &std::path::Path,
    list_name: &str,
    list: &[ResolvedLayer],
    additive: bool,
    poses: &mut [Vec<Transform>],
) -> Result<(), PoseSpecError> {
    let rest: &[Transform] = if additive {
        rig.identity()
    } else {
        &rig.skeleton().rest
    };
    for (i, (layer, pose)) in list.iter().zip(poses).enumerate() {
        let sampled = rig.animation(layer.animation).and_then(|anim| {
            pose.copy_from_slice(rest);
            anim.sample(&mut rig.cursor(), rest, layer.time, pose)
        });
        sampled.map_err(|source| PoseSpecError::Job {
            file: file.to_path_buf(),
            path: format!("{list_name}[{i}]"),
            source,
        })?;
    }
    Ok(())
}

/// Blend layers over sampled poses, with their weights and masks.
fn weighted<'a>(list: &'a [ResolvedLayer], poses: &'a [Vec<Transform>]) -> Vec<Layer<'a>> {
    list.iter()
        .zip(poses)
        .map(|(l, pose)| {
            let layer = Layer::new(pose, l.weight);
            match &l.mask {
                Some(m) => layer.masked(m),
                None => layer,
            }
        })
        .collect()
}
