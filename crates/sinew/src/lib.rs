//! sinew: a data-oriented skeletal animation runtime.
//!
//! Plain data ([`Skeleton`], [`Clip`], [`Model`]) is kept apart from the jobs that transform
//! slices of it ([`sample`], [`pose`], [`skin`]). Every job takes inputs it does not own and
//! writes into buffers the caller owns, so a frame allocates nothing.
//!
//! Conventions (see the README): glam, f32, **column vectors** (`M * v`). A bone's local
//! (to-parent) transform is `T * R * S`; to-root (model space) is `to_root[parent] * local`;
//! a skinning matrix is `to_root * inverse_bind` (the book's row-vector `offset · toRoot`).
//! Quaternions are (x, y, z, w). Handedness is the file's own and recorded in
//! [`model::Handedness`]; nothing here converts it silently.

pub mod additive;
pub mod animation;
pub mod blend;
pub mod clip;
pub mod crowd;
pub mod demo;
pub mod error;
pub mod fast_skin;
pub mod frame;
pub mod ik;
pub mod mask;
pub mod mesh;
pub mod mixer;
pub mod model;
pub mod player;
pub mod pose;
pub mod rig;
pub mod root_motion;
pub mod sample;
pub mod skeleton;
pub mod skin;
pub mod transform;

pub use clip::{Channel, Clip, Interpolation, Track};
pub use error::JobError;
pub use frame::Frame;
pub use mesh::{Mesh, Shared, Subset};
pub use mixer::Mixer;
pub use model::{Handedness, Image, Material, Model, ModelError, Skin};
pub use player::{LoopMode, Player, Step};
pub use rig::Rig;
pub use skeleton::{Skeleton, SkeletonError};
pub use transform::Transform;

pub use glam;
