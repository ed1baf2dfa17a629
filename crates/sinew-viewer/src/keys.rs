//! The viewer's keyboard: shortcuts (when no text field has the keyboard) and the help
//! overlay listing them.

use super::{Controls, Shown};

/// A frame step of the arrow keys, in seconds.
pub(super) const STEP: f32 = 1.0 / 30.0;

/// The shortcuts, as the help overlay shows them.
pub(super) const SHORTCUTS: [(&str, &str); 15] = [
    ("Space", "play / pause (with a graph: jump)"),
    (
        "W S  A D",
        "with a graph: speed up / down, direction left / right",
    ),
    ("← →", "step a frame (1/30 s) back / on"),
    ("Home / End", "go to the clip's start / end"),
    ("1 … 9", "play clip 1 … 9"),
    ("[  ]", "loop from / to the playhead"),
    ("L", "clear the loop range"),
    ("F", "frame the selected bone (else the character)"),
    ("R", "reset the view"),
    ("S", "bone overlay on / off (not with a graph)"),
    ("G", "ground on / off"),
    ("B", "light / dark background"),
    ("Esc", "clear the selection"),
    ("click", "pick a bone in the view"),
    ("F1 or H", "this help"),
];

/// Applies the shortcuts pressed this frame.
pub(super) fn handle(ctx: &egui::Context, shown: &mut Shown, c: &mut Controls) {
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    let pressed = |k: egui::Key| ctx.input(|i| i.key_pressed(k));
    use egui::Key;
    // A graph takes W, A, S, D and Space (speed, direction, jump).
    let graph = shown.anim.graph.is_some();
    if let Some(g) = &mut shown.anim.graph {
        g.keys(ctx);
    }
    if pressed(Key::Space) && !graph {
        c.playing = !c.playing;
    }
    if pressed(Key::F1) || pressed(Key::H) {
        c.show_help = !c.show_help;
    }
    let seek = |shown: &mut Shown, c: &mut Controls, f: &dyn Fn(f32, f32, f32) -> f32| {
        if let Some(p) = shown.anim.base_layer().map(|l| &mut l.player) {
            let t = f(p.time(), p.start(), p.end()).clamp(p.start(), p.end());
            p.seek(t);
            c.playing = false;
        }
    };
    if pressed(Key::ArrowRight) {
        seek(shown, c, &|t, _, _| t + STEP);
    }
    if pressed(Key::ArrowLeft) {
        seek(shown, c, &|t, _, _| t - STEP);
    }
    if pressed(Key::Home) {
        seek(shown, c, &|_, s, _| s);
    }
    if pressed(Key::End) {
        seek(shown, c, &|_, _, e| e);
    }
    let numbers = [
        Key::Num1,
        Key::Num2,
        Key::Num3,
        Key::Num4,
        Key::Num5,
        Key::Num6,
        Key::Num7,
        Key::Num8,
        Key::Num9,
    ];
    for (i, k) in numbers.iter().enumerate() {
        if pressed(*k) && i < shown.vm.model.clips.len() {
            shown.anim.choose(i, c.mode);
            shown.reframe();
            c.loop_range = None;
        }
    }
    let now = shown
        .anim
        .base_layer()
        .map(|l| (l.player.time(), l.player.start(), l.player.end()));
    if let Some((t, start, end)) = now {
        if pressed(Key::OpenBracket) {
            let to = c.loop_range.map_or(end, |r| r.1);
            c.loop_range = Some((t, to.max(t)));
        }
        if pressed(Key::CloseBracket) {
            let from = c.loop_range.map_or(start, |r| r.0);
            c.loop_range = Some((from.min(t), t));
        }
    }
    if pressed(Key::L) {
        c.loop_range = None;
    }
    if pressed(Key::F) {
        c.frame_selected = true;
    }
    if pressed(Key::R) {
        c.reset_view();
    }
    if pressed(Key::S) && !graph {
        c.skeleton = !c.skeleton;
    }
    if pressed(Key::G) {
        c.ground = !c.ground;
    }
    if pressed(Key::B) {
        c.light_background = !c.light_background;
    }
    if pressed(Key::Escape) {
        c.selected = None;
    }
}

/// The help overlay, while it is on.
pub(super) fn help(ctx: &egui::Context, c: &mut Controls) {
    if !c.show_help {
        return;
    }
    let mut open = true;
    egui::Window::new("Keys")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .show(ctx, |ui| {
            egui::Grid::new("keys").striped(true).show(ui, |ui| {
                for (k, what) in SHORTCUTS {
                    ui.label(egui::RichText::new(k).strong().monospace());
                    ui.label(what);
                    ui.end_row();
                }
                ui.label(egui::RichText::new("drag").strong().monospace());
                ui.label("left: orbit, right: pan; wheel: zoom");
                ui.end_row();
            });
        });
    c.show_help &= open;
}
