//! The test oracle of sinew, used by tests only (`publish = false`): a straightforward
//! reference chain — [`sample`] (linear key scan, `acos`/`sin` slerp in f64) → [`pose`]
//! (to-root and palettes in f64) → [`skin`] (one vertex at a time in f64) — plus
//! [`dual_quat`] (Kavan's dual-quaternion skinning in f64), [`virtual_error`] (the
//! compression error measure) and [`harness`] (the runner of tests that may be skipped).
//!
//! It reads sinew's plain data ([`sinew::Model`], [`sinew::Clip`], [`sinew::Mesh`],
//! [`sinew::Transform`]) and calls none of sinew's jobs or math helpers, so a mistake in the
//! runtime's arithmetic cannot cancel out against the same mistake here.
//!
//! ```
//! let model = sinew_offline::demo::build();
//! let walk = model.find_clip("walk").unwrap();
//! let r = sinew_reference::chain::evaluate(&model, Some(walk), 0.5, true);
//! assert_eq!(r.to_root.len(), model.skeleton.len());
//! assert_eq!(r.skinned[0].positions.len(), model.meshes[0].vertex_count());
//! ```

#![warn(missing_docs)]

pub mod chain;
pub mod dual_quat;
pub mod harness;
pub mod pose;
pub mod sample;
pub mod skin;
pub mod virtual_error;
