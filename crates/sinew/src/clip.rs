//! Animation clips in their editable ("raw") form: per-bone keyframe channels.

use glam::{Quat, Vec3};
use thiserror::Error;

use crate::morph::{MorphChannel, MorphError};

/// What is wrong with one channel's keys.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum KeyError {
    /// The value count does not fit the key count.
    #[error("{values} values for {keys} keys (expected {expected})")]
    Values {
        /// Values given.
        values: usize,
        /// Keys given.
        keys: usize,
        /// Values needed (three per key for cubic splines).
        expected: usize,
    },
    /// A key time is NaN or infinite.
    #[error("key {key}: time {time} is not finite")]
    TimeNotFinite {
        /// Key index.
        key: usize,
        /// The time.
        time: f32,
    },
    /// A key time is beyond [`MAX_KEY_TIME`].
    #[error("key {key}: time {time} is outside ±{MAX_KEY_TIME} s")]
    TimeOutOfRange {
        /// Key index.
        key: usize,
        /// The time.
        time: f32,
    },
    /// Key times do not strictly increase.
    #[error("key {key}: time {time} is not after the previous key's time {previous}")]
    NotIncreasing {
        /// Key index.
        key: usize,
        /// The time.
        time: f32,
        /// The previous key's time.
        previous: f32,
    },
    /// A value is NaN or infinite.
    #[error("values: not finite")]
    ValueNotFinite,
}

/// What is wrong with a clip, and where.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ClipError {
    /// The clip does not have one track per bone.
    #[error("clip '{clip}' has {tracks} tracks for {bones} bones")]
    TrackCount {
        /// Clip name.
        clip: String,
        /// Tracks in the clip.
        tracks: usize,
        /// Bones in the skeleton.
        bones: usize,
    },
    /// A channel's keys are invalid.
    #[error("clip '{clip}', bone {bone}, {channel}: {problem}")]
    Keys {
        /// Clip name.
        clip: String,
        /// Bone (track) index.
        bone: usize,
        /// `translation`, `rotation` or `scale`.
        channel: &'static str,
        /// What is wrong.
        problem: KeyError,
    },
    /// A morph-weight channel is invalid.
    #[error("clip '{clip}', morph channel {channel}: {problem}")]
    Morph {
        /// Clip name.
        clip: String,
        /// Channel index in [`Clip::morph`].
        channel: usize,
        /// What is wrong.
        problem: MorphError,
    },
}

/// Largest key time magnitude accepted, in seconds (about 11.6 days). Loaders refuse keys
/// beyond it, so a clip's span and any frame count derived from it stay finite and small
/// enough to sample with f32 precision.
pub const MAX_KEY_TIME: f32 = 1.0e6;

/// How values between two keys are found (the glTF sampler modes; M3D is always linear).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Lerp translation and scale, slerp rotation along the shortest arc.
    #[default]
    Linear,
    /// Hold each key's value until the next key.
    Step,
    /// glTF cubic Hermite spline; `values` holds (in-tangent, value, out-tangent) per key.
    CubicSpline,
}

/// Keys of one property of one bone: strictly increasing times (seconds) and values.
///
/// For [`Interpolation::CubicSpline`], `values.len() == 3 * times.len()`; otherwise the two
/// lengths are equal. An empty channel means "not animated": the bone's rest value is used.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Channel<T> {
    /// How to interpolate between keys.
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// Key values (three per key for cubic splines).
    pub values: Vec<T>,
}

impl<T: Copy> Channel<T> {
    /// A linearly interpolated channel.
    pub fn linear(times: Vec<f32>, values: Vec<T>) -> Self {
        Self {
            interpolation: Interpolation::Linear,
            times,
            values,
        }
    }

    /// True when the channel has no keys.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Number of keys.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// The value of key `i` (the middle element for cubic splines).
    pub fn value(&self, i: usize) -> T {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * i + 1],
            _ => self.values[i],
        }
    }

    /// Checks lengths and that times are finite, within [`MAX_KEY_TIME`] and strictly
    /// increasing.
    pub fn validate(&self) -> Result<(), KeyError> {
        let per_key = if self.interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if self.values.len() != per_key * self.times.len() {
            return Err(KeyError::Values {
                values: self.values.len(),
                keys: self.times.len(),
                expected: per_key * self.times.len(),
            });
        }
        validate_times(&self.times)
    }
}

/// Checks that key times are finite, within [`MAX_KEY_TIME`] and strictly increasing.
pub fn validate_times(times: &[f32]) -> Result<(), KeyError> {
    for (key, &time) in times.iter().enumerate() {
        if !time.is_finite() {
            return Err(KeyError::TimeNotFinite { key, time });
        }
        if time.abs() > MAX_KEY_TIME {
            return Err(KeyError::TimeOutOfRange { key, time });
        }
        if key > 0 && time <= times[key - 1] {
            return Err(KeyError::NotIncreasing {
                key,
                time,
                previous: times[key - 1],
            });
        }
    }
    Ok(())
}

/// The animation of one bone: translation, rotation and scale channels (each may be empty).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    /// Translation keys (parent space).
    pub translation: Channel<Vec3>,
    /// Rotation keys, quaternions (x, y, z, w), used as stored (not normalised).
    pub rotation: Channel<Quat>,
    /// Scale keys.
    pub scale: Channel<Vec3>,
}

impl Track {
    /// True when no channel has keys (the bone holds its rest pose).
    pub fn is_empty(&self) -> bool {
        self.translation.is_empty() && self.rotation.is_empty() && self.scale.is_empty()
    }

    /// Earliest and latest key time over the three channels, if any has keys.
    pub fn time_range(&self) -> Option<(f32, f32)> {
        let ranges = [
            (
                self.translation.times.first(),
                self.translation.times.last(),
            ),
            (self.rotation.times.first(), self.rotation.times.last()),
            (self.scale.times.first(), self.scale.times.last()),
        ];
        let mut out: Option<(f32, f32)> = None;
        for (first, last) in ranges {
            if let (Some(&a), Some(&b)) = (first, last) {
                out = Some(match out {
                    None => (a, b),
                    Some((s, e)) => (s.min(a), e.max(b)),
                });
            }
        }
        out
    }

    /// Every key time of the three channels, in no particular order, with repeats.
    pub fn key_times(&self) -> impl Iterator<Item = f32> + '_ {
        self.translation
            .times
            .iter()
            .chain(&self.rotation.times)
            .chain(&self.scale.times)
            .copied()
    }

    /// True when all three channels are linear and share the same key times, as in M3D.
    pub fn is_keyframed_together(&self) -> bool {
        let lin = |i: Interpolation| i == Interpolation::Linear;
        lin(self.translation.interpolation)
            && lin(self.rotation.interpolation)
            && lin(self.scale.interpolation)
            && self.translation.times == self.rotation.times
            && self.translation.times == self.scale.times
    }
}

/// A named animation: one [`Track`] per bone of the skeleton, in bone order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clip {
    /// The clip's name.
    pub name: String,
    /// One track per bone (empty tracks hold the rest pose).
    pub tracks: Vec<Track>,
    /// Animated morph-target weights, per node (see [`crate::morph`]).
    pub morph: Vec<MorphChannel>,
    /// Frames per second of the file the clip came from, where it says (FBX, BVH); `None`
    /// for formats that keep key times only (M3D, glTF). Frame N is at `N / frame_rate`
    /// seconds.
    pub frame_rate: Option<f32>,
}

impl Clip {
    /// Every key time of the bones' channels (of bone `bone` only, where given), sorted,
    /// without repeats.
    pub fn key_times(&self, bone: Option<usize>) -> Vec<f32> {
        let mut t: Vec<f32> = self
            .tracks
            .iter()
            .enumerate()
            .filter(|(b, _)| bone.is_none_or(|x| x == *b))
            .flat_map(|(_, k)| k.key_times())
            .collect();
        t.sort_by(f32::total_cmp);
        t.dedup();
        t
    }

    /// Earliest first key over all bones (the book's `GetClipStartTime`); 0 with no keys.
    pub fn start_time(&self) -> f32 {
        self.time_range().0
    }

    /// Latest last key over all bones (the book's `GetClipEndTime`); 0 with no keys.
    pub fn end_time(&self) -> f32 {
        self.time_range().1
    }

    /// `(start, end)` in seconds; `(0, 0)` when no track has keys.
    pub fn time_range(&self) -> (f32, f32) {
        let mut out: Option<(f32, f32)> = None;
        let morph = self.morph.iter().filter_map(MorphChannel::time_range);
        for r in self
            .tracks
            .iter()
            .filter_map(Track::time_range)
            .chain(morph)
        {
            out = Some(match out {
                None => r,
                Some((s, e)) => (s.min(r.0), e.max(r.1)),
            });
        }
        out.unwrap_or((0.0, 0.0))
    }

    /// `end - start` in seconds.
    pub fn duration(&self) -> f32 {
        let (s, e) = self.time_range();
        e - s
    }

    /// Total number of keys over all channels of all tracks.
    pub fn key_count(&self) -> usize {
        self.tracks
            .iter()
            .map(|t| t.translation.len() + t.rotation.len() + t.scale.len())
            .sum::<usize>()
            + self.morph.iter().map(MorphChannel::len).sum::<usize>()
    }

    /// Checks every channel (lengths, finite and strictly increasing times, finite values).
    pub fn validate(&self, bone_count: usize) -> Result<(), ClipError> {
        if self.tracks.len() != bone_count {
            return Err(ClipError::TrackCount {
                clip: self.name.clone(),
                tracks: self.tracks.len(),
                bones: bone_count,
            });
        }
        for (bone, t) in self.tracks.iter().enumerate() {
            let at = |channel: &'static str| {
                move |problem| ClipError::Keys {
                    clip: self.name.clone(),
                    bone,
                    channel,
                    problem,
                }
            };
            t.translation.validate().map_err(at("translation"))?;
            t.rotation.validate().map_err(at("rotation"))?;
            t.scale.validate().map_err(at("scale"))?;
            let finite = |ok: bool, channel| {
                if ok {
                    Ok(())
                } else {
                    Err(at(channel)(KeyError::ValueNotFinite))
                }
            };
            finite(
                t.translation.values.iter().all(|v| v.is_finite()),
                "translation",
            )?;
            finite(t.rotation.values.iter().all(|v| v.is_finite()), "rotation")?;
            finite(t.scale.values.iter().all(|v| v.is_finite()), "scale")?;
        }
        for (channel, m) in self.morph.iter().enumerate() {
            m.validate(bone_count).map_err(|problem| ClipError::Morph {
                clip: self.name.clone(),
                channel,
                problem,
            })?;
        }
        Ok(())
    }
}
