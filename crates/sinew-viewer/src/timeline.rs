//! The timeline under the 3D view: the playhead over the clip, ticks at the key times of
//! the selected bone (or of the whole clip), the loop range, and frame stepping.

use super::keys::STEP;
use super::{Controls, Shown};

/// Key times of `bone` in clip `clip` (every bone's without one), sorted, at most `max`.
fn key_times(model: &sinew::Model, clip: usize, bone: Option<usize>, max: usize) -> Vec<f32> {
    let t = model.clips[clip].key_times(bone);
    if t.len() > max {
        let step = t.len().div_ceil(max);
        return t.into_iter().step_by(step).collect();
    }
    t
}

/// The timeline panel's contents.
pub(super) fn ui(ui: &mut egui::Ui, shown: &mut Shown, c: &mut Controls) {
    let Some(clip) = shown.anim.clip else {
        ui.label("no clip: the rest pose");
        return;
    };
    // Made again only when the clip or the selected bone changes (a clip's keys can run to
    // tens of thousands).
    let key = (clip, c.selected);
    if shown.ticks.as_ref().is_none_or(|(k, _)| *k != key) {
        shown.ticks = Some((key, key_times(&shown.vm.model, clip, c.selected, 2000)));
    }
    // Taken out while the player is borrowed, and put back at the end.
    let (key, ticks) = shown.ticks.take().expect("made above");
    let Some(player) = shown.anim.base_layer().map(|l| &mut l.player) else {
        return;
    };
    let span = (player.start(), player.end().max(player.start() + 1e-3));
    let t = player.time();
    let mut seek = header_row(ui, c, &shown.vm.model, t, span);
    if let Some(s) = strip(ui, c.loop_range, &ticks, t, span) {
        seek = Some(s);
    }
    if let Some(s) = seek {
        player.seek(s.clamp(span.0, span.1));
        c.playing = false;
    }
    shown.ticks = Some((key, ticks));
}

/// The row over the strip: the transport buttons, the time `t` in `(start, end)`, the loop
/// range and what the ticks are of; returns a time to seek to.
fn header_row(
    ui: &mut egui::Ui,
    c: &mut Controls,
    model: &sinew::Model,
    t: f32,
    (start, end): (f32, f32),
) -> Option<f32> {
    let mut seek = None;
    ui.horizontal_wrapped(|ui| {
        seek = transport(ui, c, t, (start, end));
        ui.monospace(format!("{t:7.3} s of {start:.3}..{end:.3}"));
        ui.separator();
        loop_range(ui, c, t, (start, end));
        ui.label(
            egui::RichText::new(match c.selected {
                Some(b) => format!("keys of {}", model.skeleton.names[b]),
                None => "keys of the clip".into(),
            })
            .small(),
        );
    });
    seek
}

/// Start, a frame back, play / pause, a frame on, end; returns a time to seek to.
fn transport(ui: &mut egui::Ui, c: &mut Controls, t: f32, (start, end): (f32, f32)) -> Option<f32> {
    let mut seek = None;
    let b = |ui: &mut egui::Ui, s: &str, tip: &str| ui.button(s).on_hover_text(tip).clicked();
    if b(ui, "|<", "start (Home)") {
        seek = Some(start);
    }
    if b(ui, "<", "a frame back (←)") {
        seek = Some(t - STEP);
    }
    if b(
        ui,
        if c.playing { "pause" } else { "play" },
        "play / pause (Space)",
    ) {
        c.playing = !c.playing;
    }
    if b(ui, ">", "a frame on (→)") {
        seek = Some(t + STEP);
    }
    if b(ui, ">|", "end (End)") {
        seek = Some(end);
    }
    seek
}

/// The loop range's ends in `(start, end)` and "clear", or "from playhead" (at `t`) when
/// none is set.
fn loop_range(ui: &mut egui::Ui, c: &mut Controls, t: f32, (start, end): (f32, f32)) {
    ui.label("loop");
    match &mut c.loop_range {
        Some((a, z)) => {
            ui.add(
                egui::DragValue::new(a)
                    .speed(0.01)
                    .range(start..=end)
                    .suffix(" s"),
            );
            ui.add(
                egui::DragValue::new(z)
                    .speed(0.01)
                    .range(start..=end)
                    .suffix(" s"),
            );
            if *a > *z {
                std::mem::swap(a, z);
            }
            if ui.button("clear").on_hover_text("L").clicked() {
                c.loop_range = None;
            }
        }
        None => {
            if ui
                .button("from playhead")
                .on_hover_text("[ and ]")
                .clicked()
            {
                c.loop_range = Some((t, end));
            }
        }
    }
}

/// The strip over `(start, end)`: the loop band, the key ticks and the playhead at `t`;
/// returns the time a click or drag on it points at.
fn strip(
    ui: &mut egui::Ui,
    loop_range: Option<(f32, f32)>,
    ticks: &[f32],
    t: f32,
    (start, end): (f32, f32),
) -> Option<f32> {
    let (rect, r) = ui.allocate_exact_size(
        egui::vec2(ui.available_width(), 34.0),
        egui::Sense::click_and_drag(),
    );
    let x_of = |time: f32| rect.left() + (time - start) / (end - start) * rect.width();
    let p = ui.painter_at(rect);
    p.rect_filled(rect, 3.0, egui::Color32::from_gray(24));
    if let Some((a, z)) = loop_range {
        let band = egui::Rect::from_x_y_ranges(x_of(a)..=x_of(z), rect.y_range());
        p.rect_filled(
            band,
            0.0,
            egui::Color32::from_rgba_unmultiplied(60, 140, 255, 60),
        );
    }
    let tick = egui::Stroke::new(1.0, egui::Color32::from_gray(170));
    for k in ticks {
        let x = x_of(*k);
        p.line_segment(
            [
                egui::pos2(x, rect.bottom() - 10.0),
                egui::pos2(x, rect.bottom()),
            ],
            tick,
        );
    }
    let x = x_of(t.clamp(start, end));
    p.line_segment(
        [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
        egui::Stroke::new(2.5, egui::Color32::from_rgb(255, 200, 40)),
    );
    if (r.dragged() || r.clicked())
        && let Some(pos) = r.interact_pointer_pos()
    {
        return Some(start + (pos.x - rect.left()) / rect.width() * (end - start));
    }
    None
}

/// Keeps the playhead inside the loop range while it plays (wrapping at its end).
pub(super) fn keep_in_loop(shown: &mut Shown, c: &Controls) {
    let Some((a, z)) = c.loop_range else { return };
    if let Some(p) = shown.anim.base_layer().map(|l| &mut l.player) {
        let t = p.time();
        if z - a > 1e-4 && (t > z || t < a) {
            let len = z - a;
            p.seek(a + (t - a).rem_euclid(len));
        }
    }
}
