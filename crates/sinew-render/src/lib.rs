//! wgpu renderer for sinew: GPU skinning (vertex shader and compute pass), the book's
//! lighting with normal maps, a ground plane with a planar shadow, a bone overlay, and
//! headless rendering to images.
//!
//! Coordinates: the renderer is right-handed, +Y up (glam's `camera::rh`, depth 0..1). glTF
//! models are drawn as they are, counter-clockwise front faces. M3D models
//! ([`sinew::Handedness::Left`]) are drawn from their raw numbers with clockwise front faces,
//! which is the picture the book's z-mirroring world matrix gives in Direct3D (see
//! `sinew_formats::convert`). The renderer never parses files: textures come in as bytes.

#![warn(missing_docs)]

pub mod compute;
pub mod gpu;
pub mod instances;
mod pipelines;
pub mod renderer;
pub mod scene;
mod target;
pub mod texture;

pub use gpu::{Gpu, RenderError};
pub use renderer::{ModelGpu, RenderOptions, Renderer};
pub use scene::{
    Camera, DEFAULT_FOV, DEFAULT_PITCH, DEFAULT_YAW, bounds_of_frame, bounds_over_clip, facing,
    view_direction,
};
pub use texture::{Image, Textures};
/// The wgpu version the renderer is built on (for callers that record their own commands).
pub use wgpu;
