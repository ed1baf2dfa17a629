//! The runtime's integration tests, one binary: each module checks one job or type against
//! an independent reference (closed forms, the f64 oracle in `sinew-reference`).

mod animation;
mod blend;
mod closed_form;
mod compress;
#[cfg(feature = "rayon")]
mod crowd;
mod deform;
mod demo;
mod fast_skin;
mod graph;
mod ik;
mod mixer;
mod non_finite;
mod player;
mod retarget;
mod rig;
