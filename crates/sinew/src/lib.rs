//! sinew: a data-oriented skeletal animation runtime.
//!
//! Plain data ([`Skeleton`], [`Clip`], [`Model`]) is kept apart from the jobs that transform
//! slices of it. Every job takes inputs it does not own and writes into buffers the caller
//! owns, so a frame allocates nothing.
//!
//! Conventions (see the README): glam, f32, **column vectors** (`M * v`). A bone's local
//! (to-parent) transform is `T * R * S`; to-root (model space) is `to_root[parent] * local`;
//! a skinning matrix is `to_root * inverse_bind` (the book's row-vector `offset · toRoot`).
//! Quaternions are (x, y, z, w). Handedness is the file's own and recorded in
//! [`model::Handedness`]; nothing here converts it silently.
//!
//! This crate is the **runtime**: what a game links to play prebuilt data. The offline
//! builders (compression, additive clips, retargeting, the demo character) are in
//! `sinew-offline`, which depends on this crate and never the other way round; the tests'
//! oracle is `sinew-reference`, which shares no arithmetic with it.
//!
//! # The modules, as ozz-animation groups them
//! - data: [`skeleton`], [`clip`] (editable keys, interpolated by [`interpolate`]),
//!   [`mesh`], [`model`], [`morph`] (targets and weight channels);
//! - runtime forms, built once per model: [`rig`] (a [`sample::Animation`] per clip, or a
//!   [`compressed`] block, and a [`fast_skin::FastSkin`] per skinned mesh);
//! - runtime jobs over slices: sampling with cursors ([`sample`]), [`blend`] (normal and
//!   additive layers, masks from [`mask`]), [`ik`] (two-bone, aim), [`pose`] (to-root,
//!   partial to-root, palettes), skinning ([`fast_skin`]; [`deform`]: morphs, then linear or
//!   [`dual_quat`] blending; the buffers and weight rule in [`skin`]), [`root_motion`];
//! - per-character state: [`player`], [`mixer`] (layer stack, cross-fades in [`fade`],
//!   root motion) and its [`events`], [`graph`] (animation graphs: state machines, blend
//!   spaces, inertialization, driven by parameters), [`character`] (one character: its mixer and
//!   buffers, the one type for a single character, a CPU crowd and GPU instances), [`crowd`].
//!
//! # Play a character
//! Load a model (here the built-in one; `sinew_formats::load` for files), build its rig
//! once, and give each character a [`Character`] (its [`Mixer`] and buffers):
//! ```
//! use sinew::{Character, LoopMode, Rig};
//! use sinew_offline::demo;
//!
//! let model = demo::build();
//! let rig = Rig::build(&model)?;
//! let mut hero = Character::new(&rig);
//! hero.mixer.play(&rig, model.find_clip("walk").unwrap(), LoopMode::Loop)?;
//! for _ in 0..60 {
//!     // Per frame: advance and blend the layers, to-root and palettes, then skinning.
//!     hero.update(&rig, 1.0 / 60.0)?;
//!     hero.skin(&rig, true)?;
//! }
//! // Skinned vertices, in the mesh's own order (its index buffer draws them as is).
//! assert_eq!(hero.skinned[0].positions.len(), model.meshes[0].vertex_count());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Cross-fade, layer and aim
//! ```
//! use sinew::ik::{AimIk, aim};
//! use sinew::mask::build_mask;
//! use sinew::mixer::{CrossFade, LayerOptions};
//! use sinew::{Character, LoopMode, Rig};
//! use sinew_offline::demo;
//!
//! let model = demo::build();
//! let rig = Rig::build(&model)?;
//! let (walk, wave) = (model.find_clip("walk").unwrap(), model.find_clip("wave").unwrap());
//! let mut hero = Character::new(&rig);
//! hero.mixer.play(&rig, walk, LoopMode::Loop)?;
//! // Walk → wave (your run) over 0.3 s, keeping the phase of the feet.
//! hero.mixer.cross_fade(&rig, wave, CrossFade::new(0.3).synced())?;
//! // And the wave's upper body on top at half weight, whatever the legs do.
//! let upper = build_mask(&model.skeleton, 0.0, &[("spine", 1.0)]).unwrap();
//! let options = LayerOptions { weight: 0.5, mask: Some(upper.into()), ..Default::default() };
//! hero.mixer.add_layer(&rig, wave, options)?;
//! let head = model.skeleton.find("head").unwrap();
//! let look = AimIk::new(head, glam::Vec3::Z, glam::Vec3::Y, glam::Vec3::Y, glam::vec3(1.0, 1.6, 2.0));
//! for _ in 0..30 {
//!     hero.update(&rig, 1.0 / 60.0)?;
//!     aim(&model.skeleton.parents, &look, &mut hero.locals, &mut hero.to_root)?;
//!     hero.pose_from_locals(&rig)?; // palettes from the aimed pose
//! }
//! assert_eq!(hero.mixer.layers().len(), 2); // the walk faded out
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Compress the clips and play them compressed
//! ```
//! use sinew_offline::compress::{Settings, compress};
//! use sinew::{Character, LoopMode, Mixer, Rig};
//! use sinew_offline::demo;
//!
//! let model = demo::build();
//! // 0.01 cm measured 3 cm from every joint, through the whole chain (the demo is in metres).
//! let settings = Settings::default();
//! let mut clips = Vec::new();
//! for i in 0..model.clips.len() {
//!     let (clip, report) = compress(&model, i, &settings).unwrap();
//!     assert!(report.virtual_error.max <= settings.tolerance);
//!     assert!(report.compressed_bytes * 4 < report.raw_bytes);
//!     clips.push(clip);
//! }
//! // The same players, mixer and frame, sampling the compressed blocks.
//! let rig = Rig::with_compressed(&model, clips)?;
//! let mut mixer = Mixer::new(&rig);
//! let mut frame = Character::new(&rig);
//! mixer.play(&rig, 0, LoopMode::Loop)?;
//! mixer.update(&rig, 1.0 / 60.0, &mut frame.locals)?;
//! frame.pose_from_locals(&rig)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Skin 100 characters per frame
//! ```
//! use sinew::crowd::update_crowd;
//! use sinew::{Character, LoopMode, Rig};
//! use sinew_offline::demo;
//!
//! let model = demo::build();
//! let rig = Rig::build(&model)?;
//! let mut crowd = (0..100)
//!     .map(|i| Character::playing(&rig, i % 2, 0.01 * i as f32, 1.0, LoopMode::Loop))
//!     .collect::<Result<Vec<_>, _>>()?;
//! let skin = rig.fast_skin(0).unwrap();
//! let mut vertices: Vec<_> = (0..crowd.len()).map(|_| skin.output()).collect();
//! // One frame: every palette (`update_crowd_parallel` does it on rayon's pool with the
//! // `rayon` feature), then every character's vertices.
//! update_crowd(&rig, &mut crowd, 1.0 / 60.0)?;
//! for (instance, out) in crowd.iter().zip(&mut vertices) {
//!     skin.skin_mesh_order(&instance.palettes[0], out)?;
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod blend;
pub mod character;
pub mod clip;
pub mod compressed;
pub mod crowd;
pub mod deform;
pub mod dual_quat;
pub mod error;
pub mod events;
pub mod fade;
pub mod fast_skin;
pub mod graph;
pub mod ik;
pub mod interpolate;
pub mod mask;
pub mod mesh;
pub mod mixer;
pub mod model;
pub mod morph;
pub mod player;
pub mod pose;
pub mod rig;
pub mod root_motion;
pub mod sample;
pub mod skeleton;
pub mod skin;
pub mod transform;

pub use character::Character;
pub use clip::{Channel, Clip, ClipError, Interpolation, KeyError, Track};
pub use deform::Skinning;
pub use error::JobError;
pub use mesh::{Mesh, MeshError, Shared, Subset};
pub use mixer::Mixer;
pub use model::{
    Asset, DecodedImage, Handedness, Image, Material, Model, ModelError, Skin, SkinError, Textures,
};
pub use player::{LoopMode, Player, Step};
pub use rig::{Rig, RigError, RigId};
pub use skeleton::{Skeleton, SkeletonError};
pub use transform::Transform;

pub use glam;
