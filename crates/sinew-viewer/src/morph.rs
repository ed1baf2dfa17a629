//! The viewer's morph-target sliders.

use super::{Controls, Shown};

/// A slider per morph target of each mesh that has them; moving one takes the weights
/// from the clips until "play from clips" is ticked again.
pub(super) fn morph_sliders(ui: &mut egui::Ui, shown: &mut Shown, c: &mut Controls) {
    let model = &shown.vm.model;
    if model.meshes.iter().all(|m| m.morph_targets.is_empty()) {
        return;
    }
    ui.separator();
    ui.horizontal(|ui| {
        ui.label("Morph targets");
        let mut play = !c.morph_by_hand;
        if ui.checkbox(&mut play, "play from clips").changed() {
            c.morph_by_hand = !play;
        }
    });
    egui::ScrollArea::vertical()
        .id_salt("morphs")
        .max_height(160.0)
        .show(ui, |ui| {
            let mut seen: Vec<(Vec<String>, usize)> = Vec::new();
            for (mi, mesh) in model.meshes.iter().enumerate() {
                let names: Vec<String> = mesh
                    .morph_targets
                    .iter()
                    .enumerate()
                    .map(|(i, t)| {
                        if t.name.is_empty() {
                            format!("target {i}")
                        } else {
                            t.name.clone()
                        }
                    })
                    .collect();
                if names.is_empty() {
                    continue;
                }
                // Primitives of one glTF mesh share their targets: one set of sliders.
                if let Some(&(_, first)) = seen.iter().find(|s| s.0 == names) {
                    let w = shown.frame.morph_weights[first].clone();
                    shown.frame.morph_weights[mi].copy_from_slice(&w);
                    continue;
                }
                seen.push((names.clone(), mi));
                ui.label(egui::RichText::new(&mesh.name).small());
                for (i, name) in names.iter().enumerate() {
                    let w = &mut shown.frame.morph_weights[mi][i];
                    if ui.add(egui::Slider::new(w, 0.0..=1.0).text(name)).changed() {
                        c.morph_by_hand = true;
                    }
                }
            }
        });
}
