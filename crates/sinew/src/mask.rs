//! Joint masks: per-joint weights for a blend layer, built from bone names.
//!
//! A mask has a default weight and weights for named bones; a named bone's weight applies to
//! its whole subtree, and a deeper named bone overrides its ancestor's weight for its own
//! subtree. "Upper body" is `default 0, {"spine": 1}`; "all but the head" is
//! `default 1, {"neck": 0}`.

use thiserror::Error;

use crate::skeleton::Skeleton;

/// A mask could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MaskError {
    /// A named bone is not in the skeleton.
    #[error("mask: no bone named '{name}' (bones: {known})")]
    UnknownBone {
        /// The name asked for.
        name: String,
        /// The first bone names of the skeleton, for the message.
        known: String,
    },
    /// A weight is negative or not finite.
    #[error("mask: weight {value} for {what} must be finite and >= 0")]
    Weight {
        /// `default` or the bone's name.
        what: String,
        /// The offending weight.
        value: f32,
    },
}

/// Per-joint weights (one per bone, in bone order) from a default and named subtrees.
///
/// Each bone gets the weight of the nearest named bone among itself and its ancestors, or
/// `default` when none is named. A name used twice keeps the last weight.
pub fn build_mask(
    skeleton: &Skeleton,
    default: f32,
    bones: &[(&str, f32)],
) -> Result<Vec<f32>, MaskError> {
    let check = |what: &str, value: f32| {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(MaskError::Weight {
                what: what.to_string(),
                value,
            })
        }
    };
    check("default", default)?;
    let mut named: Vec<Option<f32>> = vec![None; skeleton.len()];
    for (name, w) in bones {
        check(name, *w)?;
        let b = skeleton.find(name).ok_or_else(|| MaskError::UnknownBone {
            name: name.to_string(),
            known: skeleton.name_list(12),
        })?;
        named[b] = Some(*w);
    }
    // Parents come before children, so one pass sees every parent's final weight first.
    let mut out = vec![default; skeleton.len()];
    for b in 0..skeleton.len() {
        out[b] = match (named[b], skeleton.parents[b]) {
            (Some(w), _) => w,
            (None, Some(p)) => out[p],
            (None, None) => default,
        };
    }
    Ok(out)
}
