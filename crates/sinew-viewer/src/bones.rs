//! The bone tree (with a search), the selected bone's readout, and picking a bone in the
//! 3D view.

use glam::{EulerRot, Mat4, Vec2};
use sinew::{Character, Model};

use super::Controls;
use sinew_render::scene::Camera;

/// The bone tree: the hierarchy (roots open), or the bones whose names contain the search
/// text (any case) as a flat list; clicking one selects it.
pub(super) fn tree(ui: &mut egui::Ui, model: &Model, children: &[Vec<usize>], c: &mut Controls) {
    ui.horizontal(|ui| {
        ui.label("Bones");
        ui.add(
            egui::TextEdit::singleline(&mut c.bone_filter)
                .hint_text("search")
                .desired_width(f32::INFINITY),
        );
    });
    let sk = &model.skeleton;
    egui::ScrollArea::vertical()
        .id_salt("bones")
        .max_height(200.0)
        .show(ui, |ui| {
            let needle = c.bone_filter.trim().to_lowercase();
            if !needle.is_empty() {
                let mut any = false;
                for (b, name) in sk.names.iter().enumerate() {
                    if name.to_lowercase().contains(&needle) {
                        any = true;
                        if ui.selectable_label(c.selected == Some(b), name).clicked() {
                            c.selected = Some(b);
                        }
                    }
                }
                if !any {
                    ui.label(egui::RichText::new("no bone matches").italics());
                }
                return;
            }
            for root in (0..sk.len()).filter(|&b| sk.parents[b].is_none()) {
                node(ui, model, children, root, 0, c);
            }
        });
}

fn node(
    ui: &mut egui::Ui,
    model: &Model,
    children: &[Vec<usize>],
    b: usize,
    depth: usize,
    c: &mut Controls,
) {
    let name = &model.skeleton.names[b];
    let label = if name.is_empty() {
        format!("bone {b}")
    } else {
        name.clone()
    };
    if children[b].is_empty() {
        if ui.selectable_label(c.selected == Some(b), label).clicked() {
            c.selected = Some(b);
        }
        return;
    }
    let id = ui.make_persistent_id(("bone", b));
    egui::collapsing_header::CollapsingState::load_with_default_open(ui.ctx(), id, depth < 2)
        .show_header(ui, |ui| {
            if ui.selectable_label(c.selected == Some(b), label).clicked() {
                c.selected = Some(b);
            }
        })
        .body(|ui| {
            for &k in &children[b] {
                node(ui, model, children, k, depth + 1, c);
            }
        });
}

/// The selected bone's local (to-parent) and model-space transforms in the frame's pose.
pub(super) fn readout(ui: &mut egui::Ui, model: &Model, frame: &Character, b: usize) {
    let sk = &model.skeleton;
    let parent = sk.parents[b].map_or("none (a root)".to_string(), |p| {
        format!("{} [{p}]", sk.names[p])
    });
    ui.label(egui::RichText::new(format!("{} [{b}]", sk.names[b])).strong());
    ui.label(format!("parent: {parent}"));
    let l = frame.locals[b];
    let (_, r, t) = frame.to_root[b].to_scale_rotation_translation();
    let deg = |q: glam::Quat| {
        let (x, y, z) = q.to_euler(EulerRot::XYZ);
        format!(
            "{:.1}° {:.1}° {:.1}°",
            x.to_degrees(),
            y.to_degrees(),
            z.to_degrees()
        )
    };
    let v3 = |v: glam::Vec3| format!("{:.4} {:.4} {:.4}", v.x, v.y, v.z);
    egui::Grid::new("readout").num_columns(2).show(ui, |ui| {
        ui.label("local T");
        ui.monospace(v3(l.translation));
        ui.end_row();
        ui.label("local R");
        ui.monospace(deg(l.rotation)).on_hover_text(format!(
            "quaternion x y z w: {:.5} {:.5} {:.5} {:.5} (Euler angles XYZ)",
            l.rotation.x, l.rotation.y, l.rotation.z, l.rotation.w
        ));
        ui.end_row();
        ui.label("local S");
        ui.monospace(v3(l.scale));
        ui.end_row();
        ui.label("model T");
        ui.monospace(v3(t));
        ui.end_row();
        ui.label("model R");
        ui.monospace(deg(r));
        ui.end_row();
    });
}

/// The drawn bone whose joint lies nearest `at` (pixels from the view's top left, in a
/// view of `size` pixels seen by `camera`), within `radius` pixels.
pub(super) fn pick(
    frame: &Character,
    bones: impl Iterator<Item = usize>,
    camera: &Camera,
    world: Mat4,
    size: Vec2,
    at: Vec2,
    radius: f32,
) -> Option<usize> {
    let vp = camera.view_proj(size.x / size.y.max(1.0)) * world;
    bones
        .filter_map(|b| {
            let c = vp * frame.to_root[b].w_axis;
            if c.w <= 0.0 {
                return None;
            }
            let n = c.truncate() / c.w;
            let p = Vec2::new((n.x * 0.5 + 0.5) * size.x, (0.5 - n.y * 0.5) * size.y);
            let d = p.distance(at);
            (d <= radius).then_some((b, d, n.z))
        })
        // The nearest on screen; of joints on top of each other, the one in front.
        .min_by(|a, b| {
            (a.1, a.2)
                .partial_cmp(&(b.1, b.2))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|x| x.0)
}
