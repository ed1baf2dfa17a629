//! Camera framing, lights and the per-frame scene uniform.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use sinew::{Character, Model, Rig};

/// Model-space bounds of every mesh's skinned vertices over a whole clip (24 samples; the rest
/// pose when `clip` is `None`), as the renderer draws them (mesh nodes applied); of the
/// joints for a model without vertices.
pub fn bounds_over_clip(model: &Model, clip: Option<usize>) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    // A model that cannot be posed gets the default box.
    let Ok(rig) = Rig::build(model) else {
        return finish(lo, hi);
    };
    let mut frame = Character::new(&rig);
    let (start, end) = clip.map_or((0.0, 0.0), |c| model.clips[c].time_range());
    for k in 0..24 {
        let t = start + (end - start) * k as f32 / 23.0;
        if frame.evaluate(&rig, clip, t, false).is_err() {
            continue;
        }
        grow(model, &frame, &mut lo, &mut hi);
    }
    finish(lo, hi)
}

/// Model-space bounds of a frame whose vertices are skinned ([`Character::skin`]), as drawn.
pub fn bounds_of_frame(model: &Model, frame: &Character) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    grow(model, frame, &mut lo, &mut hi);
    finish(lo, hi)
}

fn grow(model: &Model, frame: &Character, lo: &mut Vec3, hi: &mut Vec3) {
    // A model without vertices (a BVH motion) is framed on its joints.
    if model.vertex_count() == 0 {
        for m in &frame.to_root {
            let p = m.w_axis.truncate();
            *lo = lo.min(p);
            *hi = hi.max(p);
        }
    }
    for (mesh, s) in model.meshes.iter().zip(&frame.skinned) {
        let to_model = mesh.node.map_or(Mat4::IDENTITY, |n| frame.to_root[n]);
        for p in &s.positions {
            let p = to_model.transform_point3(*p);
            *lo = lo.min(p);
            *hi = hi.max(p);
        }
    }
}

fn finish(lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
    if lo.x > hi.x {
        return (Vec3::splat(-1.0), Vec3::splat(1.0));
    }
    (lo, hi)
}

/// The way a model's characters face: −Z for M3D (the soldier, as the book's camera sees
/// it), +Z for glTF.
pub fn facing(model: &Model) -> Vec3 {
    match model.handedness {
        sinew::Handedness::Left => Vec3::NEG_Z,
        sinew::Handedness::Right => Vec3::Z,
    }
}

/// Default camera yaw: 20° around the character from its front toward its left (radians).
pub const DEFAULT_YAW: f32 = 20.0 * std::f32::consts::PI / 180.0;
/// Default camera pitch: 12° above the horizon (radians).
pub const DEFAULT_PITCH: f32 = 12.0 * std::f32::consts::PI / 180.0;
/// Default vertical field of view: 35° (radians).
pub const DEFAULT_FOV: f32 = 35.0 * std::f32::consts::PI / 180.0;

/// The direction from a character toward a camera `yaw` radians around it from `front`
/// (the way it faces; positive yaw toward the character's left, `+Y × front`) and `pitch`
/// radians above the horizon. World space, +Y up.
pub fn view_direction(front: Vec3, yaw: f32, pitch: f32) -> Vec3 {
    let f = Vec3::new(front.x, 0.0, front.z)
        .try_normalize()
        .unwrap_or(Vec3::Z);
    let left = Vec3::Y.cross(f);
    let h = f * yaw.cos() + left * yaw.sin();
    (h * pitch.cos() + Vec3::Y * pitch.sin()).normalize()
}

/// A perspective camera (right-handed, +Y up, depth 0..1 as wgpu wants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (world).
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Vertical field of view (radians).
    pub fov_y: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl Camera {
    /// Frames the box `lo..hi` from the side `front` points to (the way the character faces),
    /// slightly from above and its left ([`DEFAULT_YAW`], [`DEFAULT_PITCH`]): [`Camera::fit`].
    pub fn framing(lo: Vec3, hi: Vec3, aspect: f32, front: Vec3) -> Self {
        Self::fit(
            lo,
            hi,
            aspect,
            view_direction(front, DEFAULT_YAW, DEFAULT_PITCH),
            DEFAULT_FOV,
            None,
        )
    }

    /// A camera looking along `-dir` (`dir`: from the target toward the eye) with vertical
    /// field of view `fov_y` (radians), placed so that the box `lo..hi` fills the picture
    /// (its eight corners projected, centred, with a margin of a tenth), or at `distance`
    /// from the box's centre where given.
    pub fn fit(
        lo: Vec3,
        hi: Vec3,
        aspect: f32,
        dir: Vec3,
        fov_y: f32,
        distance: Option<f32>,
    ) -> Self {
        let dir = dir.try_normalize().unwrap_or(Vec3::Z);
        let fwd = -dir;
        let right = fwd.cross(Vec3::Y).try_normalize().unwrap_or(Vec3::X);
        let up = right.cross(fwd);
        let ty = (fov_y * 0.5).tan() * 0.9;
        let tx = ty * aspect.max(1e-3);
        let corners: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let radius = ((hi - lo) * 0.5).length().max(1e-4);
        let mut target = (lo + hi) * 0.5;
        let need = |target: Vec3| {
            corners
                .iter()
                .map(|c| {
                    let q = *c - target;
                    let z = q.dot(dir);
                    (z + q.dot(right).abs() / tx).max(z + q.dot(up).abs() / ty)
                })
                .fold(radius * 0.5, f32::max)
        };
        let mut dist = distance.unwrap_or_else(|| need(target));
        // Centre the projected box: shift the target by the middle of its extent, twice.
        for _ in 0..2 {
            let (mut x0, mut x1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
            for c in &corners {
                let q = *c - target;
                let depth = (dist - q.dot(dir)).max(1e-4 * dist);
                let (x, y) = (q.dot(right) / depth, q.dot(up) / depth);
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
            target += right * (0.5 * (x0 + x1) * dist) + up * (0.5 * (y0 + y1) * dist);
            if distance.is_none() {
                dist = need(target);
            }
        }
        let nearest = corners
            .iter()
            .map(|c| dist - (*c - target).dot(dir))
            .fold(f32::MAX, f32::min);
        Self {
            eye: target + dir * dist,
            target,
            fov_y,
            near: (nearest * 0.5).max(dist * 0.01),
            far: dist + 4.0 * radius,
        }
    }

    /// Orbits by yaw/pitch (radians) around the target and scales the distance.
    pub fn orbit(&self, yaw: f32, pitch: f32, zoom: f32) -> Self {
        let off = self.eye - self.target;
        let dist = off.length() * zoom;
        let cur_pitch = (off.y / off.length()).clamp(-1.0, 1.0).asin();
        let cur_yaw = off.x.atan2(off.z);
        let p = (cur_pitch + pitch).clamp(-1.5, 1.5);
        let y = cur_yaw + yaw;
        let dir = Vec3::new(p.cos() * y.sin(), p.sin(), p.cos() * y.cos());
        Self {
            eye: self.target + dir * dist,
            near: self.near * zoom,
            far: self.far * zoom,
            ..*self
        }
    }

    /// World to clip space (column vectors).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, self.near, self.far)
            * glam::camera::rh::view::look_at_mat4(self.eye, self.target, Vec3::Y)
    }
}

/// The scene uniform shared by the shaders (layout of `Camera` in the WGSL files).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct SceneUniform {
    pub(crate) view_proj: [f32; 16],
    pub(crate) eye: [f32; 4],
    pub(crate) light_dir: [[f32; 4]; 3],
    pub(crate) light_strength: [[f32; 4]; 3],
    pub(crate) ambient: [f32; 4],
    pub(crate) ground: [f32; 4],
    pub(crate) center: [f32; 4],
    pub(crate) shadow: [f32; 16],
    /// Picture width and height in pixels (the bone overlay's widths are in pixels).
    pub(crate) viewport: [f32; 4],
}

/// Matrix projecting points onto the plane y = `h` along direction `l` (l.y < 0).
pub fn planar_shadow(l: Vec3, h: f32) -> Mat4 {
    let (ax, az) = (l.x / l.y, l.z / l.y);
    Mat4::from_cols(
        glam::Vec4::new(1.0, 0.0, 0.0, 0.0),
        glam::Vec4::new(-ax, 0.0, -az, 0.0),
        glam::Vec4::new(0.0, 0.0, 1.0, 0.0),
        glam::Vec4::new(h * ax, h, h * az, 1.0),
    )
}

/// The scene uniform for a camera over bounds `lo..hi`, drawing a `picture` of width ×
/// height pixels: three directional lights placed
/// relative to the view (key from the upper left, fill from the right, rim from behind).
pub fn scene_uniform(
    camera: &Camera,
    picture: (u32, u32),
    lo: Vec3,
    hi: Vec3,
    facing_debug: bool,
) -> SceneUniform {
    let (pw, ph) = (picture.0.max(1) as f32, picture.1.max(1) as f32);
    let aspect = pw / ph;
    let fwd = (camera.target - camera.eye).normalize();
    let right = fwd.cross(Vec3::Y).normalize();
    let up = right.cross(fwd);
    let from = |f: f32, r: f32, u: f32| -(-fwd * f + right * r + up * u).normalize();
    let key = from(0.6, -0.55, 0.9);
    let size = (hi - lo).max_element();
    let ground = lo.y;
    let center = (lo + hi) * 0.5;
    let l4 = |v: Vec3| [v.x, v.y, v.z, 0.0];
    SceneUniform {
        view_proj: camera.view_proj(aspect).to_cols_array(),
        eye: [camera.eye.x, camera.eye.y, camera.eye.z, 1.0],
        light_dir: [l4(key), l4(from(0.4, 0.9, 0.2)), l4(from(-0.8, 0.1, 0.5))],
        light_strength: [
            [0.85, 0.82, 0.78, 0.0],
            [0.32, 0.34, 0.4, 0.0],
            [0.3, 0.3, 0.3, 0.0],
        ],
        ambient: [0.28, 0.29, 0.33, 1.0],
        ground: [
            ground,
            size * 0.002,
            if facing_debug { 1.0 } else { 0.0 },
            size * 1.6,
        ],
        center: [center.x, 0.0, center.z, 0.0],
        shadow: planar_shadow(key, ground).to_cols_array(),
        viewport: [pw, ph, 0.0, 0.0],
    }
}
