//! The 3D view in the middle of the window: its picture, orbiting, panning and zooming
//! with the mouse, and picking a bone with a click.

use glam::Vec3;
use sinew_render::scene::Camera;

use super::{Controls, Shown, bones};

/// The view's panel: the 3D view as an image filling it. Writes the size (pixels) the
/// next frame draws it at, and where it was drawn (points).
pub(super) fn ui(
    ui: &mut egui::Ui,
    tex: egui::TextureId,
    shown: &Shown,
    c: &mut Controls,
    camera: &Camera,
    new_size: &mut (u32, u32),
    view_rect: &mut egui::Rect,
) {
    let avail = ui.available_size();
    let ppp = ui.ctx().pixels_per_point();
    *new_size = (
        ((avail.x * ppp) as u32).clamp(16, 4096),
        ((avail.y * ppp) as u32).clamp(16, 4096),
    );
    let r = ui.add(egui::Image::new((tex, avail)).sense(egui::Sense::click_and_drag()));
    *view_rect = r.rect;
    orbit_pan_zoom(ui, &r, shown, c);
    if r.clicked()
        && let Some(pos) = r.interact_pointer_pos()
    {
        let at = (pos - r.rect.min) * ppp;
        let size = glam::Vec2::new(new_size.0 as f32, new_size.1 as f32);
        pick(shown, c, camera, size, glam::Vec2::new(at.x, at.y), ppp);
    }
}

/// Left-drag orbits, right-drag pans, the wheel zooms (within the shown model's limits).
fn orbit_pan_zoom(ui: &egui::Ui, r: &egui::Response, shown: &Shown, c: &mut Controls) {
    if r.dragged_by(egui::PointerButton::Primary) {
        c.yaw -= r.drag_delta().x * 0.01;
        c.pitch += r.drag_delta().y * 0.01;
    }
    if r.dragged_by(egui::PointerButton::Secondary) {
        let size = (shown.bounds.1 - shown.bounds.0).length();
        c.pan += Vec3::new(-r.drag_delta().x, r.drag_delta().y, 0.0) * size * 0.002;
    }
    if r.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        c.zoom = (c.zoom * (1.0 - scroll * 0.002)).clamp(shown.min_zoom, 8.0);
    }
}

/// Selects the bone nearest a click at `at` (pixels in a view of `size`), or none.
fn pick(
    shown: &Shown,
    c: &mut Controls,
    camera: &Camera,
    size: glam::Vec2,
    at: glam::Vec2,
    ppp: f32,
) {
    c.selected = bones::pick(
        &shown.frame,
        shown.gpu.overlay_bones(),
        camera,
        glam::Mat4::IDENTITY,
        size,
        at,
        14.0 * ppp,
    );
    if let Some(b) = c.selected {
        c.status = format!("picked {}", shown.vm.model.skeleton.names[b]);
        c.status_error = false;
    }
}
