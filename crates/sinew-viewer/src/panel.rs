//! The viewer's left panel: opening models, clips and playback, display toggles, morph
//! sliders, the bone tree and readout, and the stats line.

use std::path::PathBuf;

use sinew::LoopMode;

use super::{Controls, Shown, bones, morph_sliders};

/// Extensions the file dialog offers.
const MODEL_FILES: [&str; 6] = ["m3d", "gltf", "glb", "fbx", "bvh", "snw"];

/// The panel; a model to open goes to `open`.
pub(super) fn left_panel(
    ui: &mut egui::Ui,
    shown: &mut Shown,
    c: &mut Controls,
    has_wire: bool,
    palette_path: &str,
    open: &mut Option<PathBuf>,
) {
    ui.heading("sinew");
    ui.add(
        egui::Label::new(egui::RichText::new(&shown.vm.name).strong())
            .wrap_mode(egui::TextWrapMode::Wrap),
    );
    open_section(ui, c, open);
    status_line(ui, c);
    ui.separator();
    clips_section(ui, shown, c);
    ui.separator();
    display_section(ui, shown, c, has_wire);
    ui.separator();
    bones::tree(ui, &shown.vm.model, &shown.children, c);
    if let Some(b) = c.selected.filter(|b| *b < shown.vm.model.skeleton.len()) {
        ui.separator();
        bones::readout(ui, &shown.vm.model, &shown.frame, b);
    }
    ui.separator();
    stats_section(ui, &shown.vm.model, c, palette_path);
}

/// Opening: the path field (Enter opens), Open, and the native dialog.
fn open_section(ui: &mut egui::Ui, c: &mut Controls, open: &mut Option<PathBuf>) {
    let field = ui.add(
        egui::TextEdit::singleline(&mut c.path)
            .hint_text("model path (.m3d .gltf .glb .bvh .snw)")
            .desired_width(f32::INFINITY),
    );
    if std::mem::take(&mut c.focus_path) {
        field.request_focus();
    }
    let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    ui.horizontal(|ui| {
        if (ui.button("Open").clicked() || entered) && !c.path.trim().is_empty() {
            *open = Some(PathBuf::from(c.path.trim()));
        }
        let browsing = c.dialog.is_some();
        if ui
            .add_enabled(!browsing, egui::Button::new("Browse…"))
            .on_hover_text("the system's file dialog (or drop a file on the window)")
            .clicked()
        {
            browse(c);
        }
    });
}

/// Opens the system's file dialog on a thread of its own; its answer comes through
/// `c.dialog`.
fn browse(c: &mut Controls) {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let picked = rfd::FileDialog::new()
            .add_filter("models", &MODEL_FILES)
            .pick_file();
        let _ = tx.send(picked);
    });
    c.dialog = Some(rx);
}

/// The status line (red for an error).
fn status_line(ui: &mut egui::Ui, c: &Controls) {
    let colour = if c.status_error {
        egui::Color32::from_rgb(255, 120, 110)
    } else {
        egui::Color32::from_gray(190)
    };
    ui.add(
        egui::Label::new(egui::RichText::new(&c.status).small().color(colour))
            .wrap_mode(egui::TextWrapMode::Wrap),
    );
}

/// The clip list (choosing one cross-fades to it), play/pause, the loop mode and speed.
fn clips_section(ui: &mut egui::Ui, shown: &mut Shown, c: &mut Controls) {
    ui.label("Clips (1-9)");
    let clips: Vec<String> = shown
        .vm
        .model
        .clips
        .iter()
        .map(|c| c.name.clone())
        .collect();
    for (i, name) in clips.iter().enumerate() {
        if ui.radio(shown.anim.clip == Some(i), name).clicked() {
            shown.anim.choose(i, c.mode);
            shown.reframe();
            c.loop_range = None;
        }
    }
    if clips.is_empty() {
        ui.label("(no clips: rest pose)");
    }
    ui.horizontal(|ui| {
        if ui
            .button(if c.playing { "Pause" } else { "Play" })
            .on_hover_text("Space")
            .clicked()
        {
            c.playing = !c.playing;
        }
        egui::ComboBox::from_id_salt("loop")
            .selected_text(format!("{:?}", c.mode))
            .show_ui(ui, |ui| {
                for m in [
                    LoopMode::Loop,
                    LoopMode::Clamp,
                    LoopMode::PingPong,
                    LoopMode::Reset,
                ] {
                    ui.selectable_value(&mut c.mode, m, format!("{m:?}"));
                }
            });
    });
    ui.add(egui::Slider::new(&mut c.speed, -2.0..=2.0).text("speed"));
}

/// The display toggles, skinning, the morph sliders, and the view buttons.
fn display_section(ui: &mut egui::Ui, shown: &mut Shown, c: &mut Controls, has_wire: bool) {
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut c.skeleton, "bones (S)");
        ui.add_enabled(has_wire, egui::Checkbox::new(&mut c.wireframe, "wireframe"));
        ui.checkbox(&mut c.ground, "ground (G)");
        ui.checkbox(&mut c.light_background, "light background (B)");
    });
    ui.horizontal(|ui| {
        ui.label("skinning");
        ui.radio_value(&mut c.dual_quaternion, false, "linear");
        ui.radio_value(&mut c.dual_quaternion, true, "dual quat.");
    });
    morph_sliders(ui, shown, c);
    ui.horizontal(|ui| {
        if ui.button("Reset view").on_hover_text("R").clicked() {
            c.reset_view();
        }
        if ui.button("Frame selected").on_hover_text("F").clicked() {
            c.frame_selected = true;
        }
        if ui.button("Keys…").on_hover_text("F1").clicked() {
            c.show_help = !c.show_help;
        }
    });
}

/// The stats line: the model's size, the pose and draw times, and the frame rate.
fn stats_section(ui: &mut egui::Ui, m: &sinew::Model, c: &Controls, palette_path: &str) {
    ui.label(format!(
        "{} vertices · {} bones · {} clips",
        m.vertex_count(),
        m.skeleton.len(),
        m.clips.len()
    ));
    let gpu = match c.gpu_ms {
        Some(ms) => format!("{ms:.2} ms on the GPU, skinning in its vertex shader"),
        None => "GPU time not measurable here (no timestamp queries)".into(),
    };
    ui.label(format!(
        "pose {:.3} ms (CPU) · 3D view {:.2} ms to encode, {gpu} ({palette_path} palettes)",
        c.pose_ms, c.draw_ms
    ));
    ui.label(format!(
        "frame {:.2} ms ({:.0} fps)",
        c.frame_ms,
        1000.0 / c.frame_ms.max(0.01)
    ));
}
