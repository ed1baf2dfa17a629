//! Resolving a parsed spec against a model: clip and bone names to indices, masks built,
//! additive delta clips added to the rig, every value range-checked.

use std::path::Path;

use glam::Vec3;
use sinew::blend::DEFAULT_THRESHOLD;
use sinew::ik::{AimIk, TwoBoneIk};
use sinew::mask::build_mask;
use sinew::{Model, Rig};
use sinew_offline::additive::Reference;

use super::json::{ClipRef, IkSpec, LayerSpec, MaskSpec, RefSpec, Spec};
use super::{IkJob, MAX_SPEC_LAYERS, MAX_WEIGHT_SUM, PoseSpec, PoseSpecError, ResolvedLayer};

/// What names are resolved against, and the file errors name.
pub(super) struct Resolver<'a> {
    pub file: &'a Path,
    pub model: &'a Model,
}

impl Resolver<'_> {
    /// The whole spec, or the first thing wrong in it.
    pub fn resolve(&self, spec: &Spec, rig: &mut Rig) -> Result<PoseSpec, PoseSpecError> {
        self.check_counts(spec)?;
        let threshold = spec.threshold.unwrap_or(DEFAULT_THRESHOLD);
        if !(threshold.is_finite() && threshold > 0.0) {
            return Err(self.invalid("threshold", format!("{threshold}: expected a number > 0")));
        }
        let layers = (spec.layers.iter().enumerate())
            .map(|(i, l)| self.normal_layer(&format!("layers[{i}]"), l))
            .collect::<Result<Vec<_>, _>>()?;
        let additive = (spec.additive.iter().enumerate())
            .map(|(i, l)| self.additive_layer(&format!("additive[{i}]"), l, rig))
            .collect::<Result<Vec<_>, _>>()?;
        self.check_weights("layers", &layers, false)?;
        self.check_weights("additive", &additive, true)?;
        let ik = (spec.ik.iter().enumerate())
            .map(|(i, j)| self.ik_job(&format!("ik[{i}]"), j))
            .collect::<Result<Vec<_>, _>>()?;
        let poses = vec![self.model.skeleton.rest.clone(); layers.len() + additive.len()];
        Ok(PoseSpec {
            threshold,
            layers,
            additive,
            ik,
            poses,
            ik_reached: Vec::new(),
            file: self.file.to_path_buf(),
        })
    }

    fn invalid(&self, path: &str, message: String) -> PoseSpecError {
        PoseSpecError::Invalid {
            file: self.file.to_path_buf(),
            path: path.to_string(),
            message,
        }
    }

    /// At most [`MAX_SPEC_LAYERS`] layers and as many IK jobs.
    fn check_counts(&self, spec: &Spec) -> Result<(), PoseSpecError> {
        let layers = spec.layers.len() + spec.additive.len();
        if layers > MAX_SPEC_LAYERS || spec.ik.len() > MAX_SPEC_LAYERS {
            return Err(self.invalid(
                "layers",
                format!(
                    "{layers} layers and {} IK jobs: at most {MAX_SPEC_LAYERS} layers (normal and additive) and {MAX_SPEC_LAYERS} IK jobs",
                    spec.ik.len()
                ),
            ));
        }
        Ok(())
    }

    fn normal_layer(&self, at: &str, l: &LayerSpec) -> Result<ResolvedLayer, PoseSpecError> {
        if l.reference.is_some() {
            return Err(self.invalid(
                &format!("{at}.reference"),
                "only additive layers have one".into(),
            ));
        }
        self.layer(at, l, self.clip(at, &l.clip)?)
    }

    /// An additive layer: its clip made additive against its reference and added to `rig`.
    fn additive_layer(
        &self,
        at: &str,
        l: &LayerSpec,
        rig: &mut Rig,
    ) -> Result<ResolvedLayer, PoseSpecError> {
        let reference = match &l.reference {
            None => Reference::Start,
            Some(RefSpec::Time(t)) => Reference::Time(self.finite(&format!("{at}.reference"), *t)?),
            Some(RefSpec::Named(n)) if n == "rest" => Reference::Rest,
            Some(RefSpec::Named(n)) => {
                return Err(self.invalid(
                    &format!("{at}.reference"),
                    format!("expected a clip time or \"rest\", found \"{n}\""),
                ));
            }
        };
        let clip = self.clip(at, &l.clip)?;
        let animation = sinew_offline::additive::add_to_rig(rig, self.model, clip, reference)
            .map_err(|source| PoseSpecError::Rig {
                file: self.file.to_path_buf(),
                path: at.to_string(),
                source: Box::new(source),
            })?;
        self.layer(at, l, animation)
    }

    /// The time, weight and mask every layer has.
    fn layer(
        &self,
        at: &str,
        l: &LayerSpec,
        animation: usize,
    ) -> Result<ResolvedLayer, PoseSpecError> {
        Ok(ResolvedLayer {
            animation,
            time: self.finite(&format!("{at}.time"), l.time)?,
            weight: self.finite(&format!("{at}.weight"), l.weight)?,
            mask: self.mask(at, &l.mask)?,
        })
    }

    /// Normal layers' weights are ≥ 0, and each list's weights (times its largest mask
    /// weight) sum to at most [`MAX_WEIGHT_SUM`], so that blending stays finite.
    fn check_weights(
        &self,
        at: &str,
        layers: &[ResolvedLayer],
        additive: bool,
    ) -> Result<(), PoseSpecError> {
        let mut sum = 0.0f64;
        for (i, l) in layers.iter().enumerate() {
            if !additive && l.weight < 0.0 {
                return Err(self.invalid(
                    &format!("{at}[{i}].weight"),
                    format!("{}: a normal layer's weight is >= 0", l.weight),
                ));
            }
            let mask = l
                .mask
                .as_ref()
                .map_or(1.0, |m| m.iter().fold(0.0f32, |a, &b| a.max(b)));
            sum += (l.weight.abs() as f64) * mask as f64;
        }
        if sum > MAX_WEIGHT_SUM {
            return Err(self.invalid(
                at,
                format!(
                    "the weights (times their masks) sum to {sum:e}: at most {MAX_WEIGHT_SUM:e}"
                ),
            ));
        }
        Ok(())
    }

    fn clip(&self, at: &str, c: &ClipRef) -> Result<usize, PoseSpecError> {
        let clips = &self.model.clips;
        let found = match c {
            ClipRef::Index(i) => (*i < clips.len()).then_some(*i),
            ClipRef::Name(n) => self.model.find_clip(n),
        };
        found.ok_or_else(|| {
            let names: Vec<_> = clips.iter().map(|c| c.name.as_str()).collect();
            let asked = match c {
                ClipRef::Index(i) => i.to_string(),
                ClipRef::Name(n) => format!("'{n}'"),
            };
            self.invalid(
                &format!("{at}.clip"),
                format!("no clip {asked} (clips: {})", names.join(", ")),
            )
        })
    }

    fn mask(&self, at: &str, m: &Option<MaskSpec>) -> Result<Option<Vec<f32>>, PoseSpecError> {
        let Some(m) = m else { return Ok(None) };
        let bones: Vec<(&str, f32)> = m.bones.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        build_mask(&self.model.skeleton, m.default, &bones)
            .map(Some)
            .map_err(|e| self.invalid(&format!("{at}.mask"), e.to_string()))
    }

    fn finite(&self, at: &str, v: f32) -> Result<f32, PoseSpecError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.invalid(at, "expected a finite number".into()))
        }
    }

    fn bone(&self, at: &str, name: &str) -> Result<usize, PoseSpecError> {
        let skeleton = &self.model.skeleton;
        skeleton.find(name).ok_or_else(|| {
            self.invalid(
                at,
                format!("no bone named '{name}' (bones: {})", skeleton.name_list(12)),
            )
        })
    }

    fn weight(&self, at: &str, weight: f32) -> Result<f32, PoseSpecError> {
        if (0.0..=1.0).contains(&weight) {
            Ok(weight)
        } else {
            Err(self.invalid(
                &format!("{at}.weight"),
                format!("{weight}, expected 0 to 1"),
            ))
        }
    }

    fn ik_job(&self, at: &str, job: &IkSpec) -> Result<IkJob, PoseSpecError> {
        Ok(match job {
            IkSpec::TwoBone {
                start,
                mid,
                end,
                target,
                pole,
                weight,
                soften,
            } => {
                let mut job = TwoBoneIk::new(
                    self.bone(&format!("{at}.start"), start)?,
                    self.bone(&format!("{at}.mid"), mid)?,
                    self.bone(&format!("{at}.end"), end)?,
                    Vec3::from(*target),
                    Vec3::from(*pole),
                );
                job.weight = self.weight(at, *weight)?;
                if !(*soften > 0.0 && *soften <= 1.0) {
                    return Err(self.invalid(
                        &format!("{at}.soften"),
                        format!("{soften}, expected above 0, at most 1"),
                    ));
                }
                job.soften = *soften;
                IkJob::TwoBone(job)
            }
            IkSpec::Aim {
                joint,
                forward,
                up,
                pole,
                target,
                offset,
                weight,
            } => {
                let mut job = AimIk::new(
                    self.bone(&format!("{at}.joint"), joint)?,
                    Vec3::from(*forward),
                    Vec3::from(*up),
                    Vec3::from(*pole),
                    Vec3::from(*target),
                );
                job.weight = self.weight(at, *weight)?;
                job.offset = Vec3::from(*offset);
                IkJob::Aim(job)
            }
        })
    }
}
