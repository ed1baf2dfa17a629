//! Offline builders for sinew: they turn editable data (a [`sinew::Model`] and its clips)
//! into what the runtime plays, and are never needed per frame. The runtime crate `sinew`
//! does not depend on this one, so a game that ships prebuilt data links none of it.
//!
//! - [`compress`]: error-bounded clip compression into [`sinew::compressed`] blocks;
//! - [`additive`]: delta clips against a reference pose, for additive layers;
//! - [`retarget`]: motion from one skeleton onto another, with [`humanoid`] naming;
//! - [`surface`]: smooth normals and UV tangents for meshes that have none;
//! - [`demo`]: the built-in procedurally made character.
//!
//! ```
//! use sinew::{Rig, LoopMode, Mixer, Character};
//! use sinew_offline::{additive, compress, demo};
//!
//! let model = demo::build();
//! // Compress every clip within the default tolerance and play them compressed.
//! let settings = compress::Settings::default();
//! let clips = (0..model.clips.len())
//!     .map(|i| compress::compress(&model, i, &settings).map(|(clip, _report)| clip))
//!     .collect::<Result<Vec<_>, _>>()
//!     .unwrap();
//! let mut rig = Rig::with_compressed(&model, clips)?;
//! // An additive wave (its deltas from its own first frame) for a layer on top of a walk.
//! let wave = &model.clips[model.find_clip("wave").unwrap()];
//! let delta = additive::make_additive(wave, &model.skeleton.rest, additive::Reference::Start);
//! let wave_delta = rig.add_additive(&delta)?;
//! let mut mixer = Mixer::new(&rig);
//! let mut frame = Character::new(&rig);
//! mixer.play(&rig, 0, LoopMode::Loop)?;
//! mixer.update(&rig, 1.0 / 60.0, &mut frame.locals)?;
//! assert!(wave_delta >= model.clips.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod additive;
pub mod compress;
pub mod demo;
pub mod humanoid;
pub mod retarget;
pub mod surface;
pub mod triangulate;
