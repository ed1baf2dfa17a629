//! `sinew render`'s camera: yaw and pitch around the character's front, fitted to a box;
//! a sheet's directions turn it 360/N degrees each and share one distance.

use glam::Vec3;
use sinew_render::Camera;

use super::{Args, DEFAULT_PITCH_DEGREES};

/// How the camera is aimed for each direction.
pub struct Framing {
    yaw: f32,
    pitch: f32,
    directions: u32,
    fov: f32,
    aspect: f32,
    front: Vec3,
    /// `--distance`, or a sheet's shared distance (else fitted per frame).
    pub distance: Option<f32>,
}

impl Framing {
    /// The framing `a` asks for, of a model facing `front`; a crowd is seen from higher up.
    pub fn new(a: &Args, (w, h): (u32, u32), front: Vec3, crowd: bool) -> Self {
        let pitch = if crowd && a.pitch == DEFAULT_PITCH_DEGREES {
            // A crowd's box is wide and flat: seen from higher up.
            a.pitch + 11.5
        } else {
            a.pitch
        };
        Framing {
            yaw: a.yaw,
            pitch,
            directions: a.directions,
            fov: a.fov,
            aspect: w as f32 / h as f32,
            front,
            distance: a.distance,
        }
    }

    /// The camera yaw of direction `d`, in degrees.
    pub fn yaw_of(&self, d: u32) -> f32 {
        self.yaw + 360.0 * d as f32 / self.directions as f32
    }

    /// The camera of direction `d` fitted to `bounds`, at `distance` when given.
    pub fn camera(&self, bounds: (Vec3, Vec3), d: u32, distance: Option<f32>) -> Camera {
        let dir = sinew_render::view_direction(
            self.front,
            self.yaw_of(d).to_radians(),
            self.pitch.clamp(-89.0, 89.0).to_radians(),
        );
        Camera::fit(
            bounds.0,
            bounds.1,
            self.aspect,
            dir,
            self.fov.to_radians(),
            distance,
        )
    }

    /// All directions of a sheet share one distance (the farthest fit of `bounds`), so
    /// that every cell has the same scale.
    pub fn share_distance(&mut self, bounds: (Vec3, Vec3)) {
        if self.distance.is_some() || self.directions <= 1 {
            return;
        }
        let farthest = (0..self.directions)
            .map(|d| {
                let c = self.camera(bounds, d, None);
                (c.eye - c.target).length()
            })
            .fold(0.0, f32::max);
        self.distance = Some(farthest);
    }
}
