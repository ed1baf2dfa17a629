//! Pictures for the GPU tests: the CPU-skinned meshes rasterised as a mask, and a render in
//! the facing-debug colours read back as covered / front / back pixels.

#![allow(dead_code)]

use glam::{Mat4, Vec3};
use sinew::{Character, Model};
use sinew_render::{Camera, RenderOptions, Renderer, Textures, bounds_over_clip};

/// CPU mask: every triangle of the CPU-skinned meshes projected with `view_proj` and
/// rasterised at pixel centres (both windings: a silhouette ignores facing).
pub fn cpu_mask(m: &Model, frame: &Character, view_proj: Mat4, w: u32, h: u32) -> Vec<bool> {
    let mut mask = vec![false; (w * h) as usize];
    add_cpu_mask(m, frame, Mat4::IDENTITY, view_proj, w, h, &mut mask);
    mask
}

/// Adds the CPU mask of `frame` placed by `world` to `mask`.
pub fn add_cpu_mask(
    m: &Model,
    frame: &Character,
    world: Mat4,
    view_proj: Mat4,
    w: u32,
    h: u32,
    mask: &mut [bool],
) {
    for (mesh, s) in m.meshes.iter().zip(&frame.skinned) {
        let to_model = world * mesh.node.map_or(Mat4::IDENTITY, |n| frame.to_root[n]);
        let px: Vec<Vec3> = s
            .positions
            .iter()
            .map(|p| {
                let c = view_proj * to_model.transform_point3(*p).extend(1.0);
                let ndc = c.truncate() / c.w;
                Vec3::new(
                    (ndc.x * 0.5 + 0.5) * w as f32,
                    (0.5 - ndc.y * 0.5) * h as f32,
                    c.w,
                )
            })
            .collect();
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [px[t[0] as usize], px[t[1] as usize], px[t[2] as usize]];
            if a.z <= 0.0 || b.z <= 0.0 || c.z <= 0.0 {
                continue;
            }
            let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            if area.abs() < 1e-12 {
                continue;
            }
            let (x0, x1) = (
                a.x.min(b.x).min(c.x).floor().max(0.0) as u32,
                (a.x.max(b.x).max(c.x).ceil() as u32).min(w),
            );
            let (y0, y1) = (
                a.y.min(b.y).min(c.y).floor().max(0.0) as u32,
                (a.y.max(b.y).max(c.y).ceil() as u32).min(h),
            );
            for y in y0..y1 {
                for x in x0..x1 {
                    let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
                    let e = |p: Vec3, q: Vec3| (q.x - p.x) * (fy - p.y) - (q.y - p.y) * (fx - p.x);
                    let (e0, e1, e2) = (e(a, b), e(b, c), e(c, a));
                    if (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0)
                        || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0)
                    {
                        mask[(y * w + x) as usize] = true;
                    }
                }
            }
        }
    }
}

pub struct Shot {
    pub covered: Vec<bool>,
    pub green: usize,
    pub red: usize,
}

pub fn shoot(
    r: &mut Renderer,
    m: &Model,
    frame: &Character,
    camera: &Camera,
    w: u32,
    h: u32,
    flip: bool,
) -> Shot {
    let mut model = m.clone();
    if flip {
        // Deliberately wrong: the other handedness, so the other winding counts as front.
        model.handedness = if m.handedness == sinew::Handedness::Left {
            sinew::Handedness::Right
        } else {
            sinew::Handedness::Left
        };
    }
    let gpu = r.upload(&model, &Textures::new()).unwrap();
    let opts = RenderOptions {
        width: w,
        height: h,
        skeleton: false,
        ground: false,
        facing_debug: true,
        wireframe: false,
        ..Default::default()
    };
    let bounds = bounds_over_clip(m, None);
    let img = r
        .render(&gpu, &model, frame, camera, bounds, &opts)
        .unwrap();
    let mut s = Shot {
        covered: vec![false; (w * h) as usize],
        green: 0,
        red: 0,
    };
    for (i, p) in img.pixels().enumerate() {
        let [rr, g, _, _] = p.0;
        if g > 140 {
            s.covered[i] = true;
            s.green += 1;
        } else if rr > 140 {
            s.covered[i] = true;
            s.red += 1;
        }
    }
    s
}
