//! The viewer's animation state and its "Layers" panel: a [`Mixer`] over the model's
//! [`Rig`], clips chosen by cross-fading (duration, sync), layers with weight, mask bone and
//! an additive toggle, and root motion that walks the character across the ground.

use std::collections::HashMap;
use std::sync::Arc;

use glam::Vec3;
use sinew::mask::build_mask;
use sinew::mixer::{CrossFade, LayerOptions, Mixer};
use sinew::root_motion::{Motion, RootMotion, default_bone};
use sinew::{JobError, LoopMode, Model, Rig, Transform};
use sinew_offline::additive::Reference;

/// Animation state of the shown model.
pub(super) struct Animator {
    pub mixer: Mixer,
    pub rig: Rig,
    /// Additive animation made for each clip (on first use).
    additive_of: HashMap<usize, usize>,
    /// Masks by the bone whose subtree they keep, shared between layers.
    masks: HashMap<usize, Arc<[f32]>>,
    /// Clip of the base layer (what the clip list shows selected).
    pub clip: Option<usize>,
    pub fade_seconds: f32,
    pub fade_sync: bool,
    pub root_motion: bool,
    /// The latest events, newest last (shown in the panel).
    recent: Vec<String>,
    /// The clip the "cross-fade" button fades to.
    fade_to: usize,
    /// A cross-fade asked for in the panel, for the viewer to start with its loop mode.
    pub pending_fade: Option<usize>,
    /// An animation graph driving the character instead of the layers.
    pub graph: Option<super::graph_panel::Driven>,
}

impl Animator {
    pub fn new(model: &Model, mode: LoopMode) -> Result<Self, sinew::RigError> {
        let rig = Rig::build(model)?;
        let mut mixer = Mixer::new(&rig);
        let clip = (!model.clips.is_empty()).then_some(0);
        if let Some(c) = clip {
            // The rig has this clip: playing it cannot fail.
            mixer.play(&rig, c, mode).ok();
        }
        Ok(Self {
            mixer,
            rig,
            additive_of: HashMap::new(),
            masks: HashMap::new(),
            clip,
            fade_seconds: 0.25,
            fade_sync: false,
            root_motion: false,
            recent: Vec::new(),
            fade_to: 0,
            pending_fade: None,
            graph: None,
        })
    }

    /// Chooses the base clip: a cross-fade over `fade_seconds`, or a switch at 0.
    pub fn choose(&mut self, clip: usize, mode: LoopMode) {
        let fade = CrossFade {
            mode,
            ..CrossFade::new(self.fade_seconds)
        };
        let fade = if self.fade_sync { fade.synced() } else { fade };
        let ok = if self.fade_seconds > 0.0 {
            self.mixer.cross_fade(&self.rig, clip, fade).is_ok()
        } else {
            self.mixer.play(&self.rig, clip, mode).is_ok()
        };
        if ok {
            self.clip = Some(clip);
        }
    }

    /// Advances by `dt` (0 while paused) into `locals`, then moves the roots by the
    /// accumulated root motion (so the character walks in model space).
    pub fn update(
        &mut self,
        model: &Model,
        dt: f32,
        speed: f32,
        mode: LoopMode,
        locals: &mut [Transform],
    ) -> Result<(), JobError> {
        if let Some(g) = &mut self.graph {
            return g.update(&self.rig, dt * speed, locals);
        }
        for i in 0..self.mixer.layers().len() {
            if let Some(l) = self.mixer.layer_mut(i) {
                l.player.speed = speed;
                l.player.mode = mode;
            }
        }
        self.mixer.update(&self.rig, dt, locals)?;
        for e in self.mixer.events() {
            let anim = &self.rig.animations()[e.animation];
            let what = match e.kind {
                sinew::mixer::EventKind::Marker(m) => anim.markers[m].name.clone(),
                sinew::mixer::EventKind::Looped => "looped".into(),
                sinew::mixer::EventKind::Finished => "finished".into(),
            };
            self.recent.push(format!("{}: {what}", anim.name));
        }
        let keep = self.recent.len().saturating_sub(4);
        self.recent.drain(..keep);
        if self.root_motion {
            let w = self.mixer.world;
            for (b, parent) in model.skeleton.parents.iter().enumerate() {
                if parent.is_none() {
                    let l = &mut locals[b];
                    l.translation = w.rotation * l.translation + w.translation;
                    l.rotation = w.rotation * l.rotation;
                }
            }
        }
        Ok(())
    }

    /// The first normal (not additive) layer: what the time scrubber moves.
    pub fn base_layer(&mut self) -> Option<&mut sinew::mixer::MixLayer> {
        let i = self.mixer.layers().iter().position(|l| !l.is_additive())?;
        self.mixer.layer_mut(i)
    }

    /// Where root motion has taken the character (model space).
    pub fn offset(&self) -> Vec3 {
        if self.root_motion {
            self.mixer.world.translation
        } else {
            Vec3::ZERO
        }
    }

    fn mask(&mut self, model: &Model, bone: usize) -> Option<Arc<[f32]>> {
        if let Some(m) = self.masks.get(&bone) {
            return Some(m.clone());
        }
        let name = model.skeleton.names.get(bone)?;
        let m: Arc<[f32]> = build_mask(&model.skeleton, 0.0, &[(name, 1.0)])
            .ok()?
            .into();
        self.masks.insert(bone, m.clone());
        Some(m)
    }

    fn additive(&mut self, model: &Model, clip: usize) -> Option<usize> {
        if let Some(a) = self.additive_of.get(&clip) {
            return Some(*a);
        }
        let a = sinew_offline::additive::add_to_rig(&mut self.rig, model, clip, Reference::Start)
            .ok()?;
        self.additive_of.insert(clip, a);
        Some(a)
    }

    /// The clip an animation index plays (additive animations map back to their clip).
    fn clip_of(&self, animation: usize) -> usize {
        self.additive_of
            .iter()
            .find(|(_, a)| **a == animation)
            .map_or(animation, |(c, _)| *c)
    }

    /// Bounds of the base clip played in place (root motion taken out), over one loop, for
    /// framing a character that walks across the ground.
    pub fn bounds_in_place(&self, model: &Model) -> (Vec3, Vec3) {
        let (Some(clip), Some(rm)) = (self.clip, self.mixer.root_motion) else {
            return sinew_render::scene::bounds_over_clip(model, self.clip);
        };
        let mut mixer = Mixer::new(&self.rig);
        mixer.root_motion = Some(rm);
        let mut frame = sinew::Character::new(&self.rig);
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        if mixer.play(&self.rig, clip, LoopMode::Loop).is_err() {
            return sinew_render::scene::bounds_over_clip(model, self.clip);
        }
        let len = model.clips[clip].duration().max(1e-3);
        for _ in 0..24 {
            let posed = mixer
                .update(&self.rig, len / 24.0, &mut frame.locals)
                .and_then(|()| frame.pose_from_locals(&self.rig))
                .and_then(|()| frame.skin(&self.rig, false));
            if posed.is_ok() {
                let (a, b) = sinew_render::scene::bounds_of_frame(model, &frame);
                (lo, hi) = (lo.min(a), hi.max(b));
            }
        }
        if lo.x > hi.x {
            (Vec3::splat(-1.0), Vec3::splat(1.0))
        } else {
            (lo, hi)
        }
    }

    /// The "Layers" panel; returns true when the framing should be redone (root motion was
    /// switched).
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &Model) -> bool {
        ui.heading("Layers");
        ui.horizontal(|ui| {
            ui.label("fade");
            ui.add(
                egui::DragValue::new(&mut self.fade_seconds)
                    .range(0.0..=5.0)
                    .speed(0.01)
                    .suffix(" s"),
            );
            ui.checkbox(&mut self.fade_sync, "sync");
        });
        if model.clips.is_empty() {
            ui.label("(no clips)");
            return false;
        }
        let names: Vec<&str> = model.clips.iter().map(|c| c.name.as_str()).collect();
        self.cross_fade_row(ui, &names);
        let mut remove = None;
        for i in 0..self.mixer.layers().len() {
            if self.layer_ui(ui, model, &names, i) {
                remove = Some(i);
            }
        }
        if let Some(i) = remove {
            self.mixer.remove_layer(i);
        }
        ui.separator();
        if ui.button("+ layer").clicked() {
            let clip = self.clip.unwrap_or(0);
            let options = LayerOptions {
                weight: 0.5,
                ..Default::default()
            };
            self.mixer.add_layer(&self.rig, clip, options).ok();
        }
        ui.separator();
        let reframe = self.root_motion_ui(ui, model);
        if !self.recent.is_empty() {
            ui.separator();
            ui.label("events");
            for e in &self.recent {
                ui.label(egui::RichText::new(e).small());
            }
        }
        reframe
    }

    /// The "cross-fade to" button and the clip it fades to (`names`: the clips').
    fn cross_fade_row(&mut self, ui: &mut egui::Ui, names: &[&str]) {
        ui.horizontal(|ui| {
            if ui.button("cross-fade to").clicked() {
                self.pending_fade = Some(self.fade_to);
            }
            egui::ComboBox::from_id_salt("fade to")
                .width(100.0)
                .selected_text(names.get(self.fade_to).copied().unwrap_or("?"))
                .show_ui(ui, |ui| {
                    for (c, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut self.fade_to, c, *n);
                    }
                });
        });
        ui.label(
            egui::RichText::new("(choosing a clip on the left fades the same way; 0 s: at once)")
                .small(),
        );
    }

    /// Layer `i`'s rows, and its edits applied to the mixer; returns true when its
    /// "remove" was clicked.
    fn layer_ui(&mut self, ui: &mut egui::Ui, model: &Model, names: &[&str], i: usize) -> bool {
        let l = &self.mixer.layers()[i];
        let was = LayerEdit {
            clip: self.clip_of(l.player.clip()),
            mask: l.mask.as_ref().and_then(|m| {
                self.masks
                    .iter()
                    .find(|(_, x)| Arc::ptr_eq(x, m))
                    .map(|(b, _)| *b)
            }),
            weight: l.weight,
            additive: l.is_additive(),
        };
        let fading = l.is_fading();
        ui.separator();
        let mut now = was;
        let remove = layer_rows(ui, i, names, &model.skeleton.names, fading, &mut now);
        self.apply_layer_edit(model, i, was, now, fading);
        remove
    }

    /// Sets layer `i` as its rows left it (`was`: as they found it): its animation (made
    /// additive on demand), and its weight (unless fading) and mask.
    fn apply_layer_edit(
        &mut self,
        model: &Model,
        i: usize,
        was: LayerEdit,
        now: LayerEdit,
        fading: bool,
    ) {
        if now.clip != was.clip || now.additive != was.additive {
            let target = if now.additive {
                self.additive(model, now.clip)
            } else {
                Some(now.clip)
            };
            if let Some(a) = target {
                self.mixer.set_animation(&self.rig, i, a).ok();
                if i == 0 && !now.additive {
                    self.clip = Some(now.clip);
                }
            }
        }
        let mask = now.mask.and_then(|b| self.mask(model, b));
        if let Some(l) = self.mixer.layer_mut(i) {
            if !fading {
                l.weight = now.weight;
            }
            if now.mask != was.mask {
                l.mask = mask;
            }
        }
    }

    /// The root-motion toggle and how far it has walked; returns true when it was switched.
    fn root_motion_ui(&mut self, ui: &mut egui::Ui, model: &Model) -> bool {
        let was = self.root_motion;
        ui.checkbox(&mut self.root_motion, "root motion (walk across)");
        if self.root_motion != was {
            self.mixer.world = Motion::IDENTITY;
            self.mixer.root_motion = self
                .root_motion
                .then(|| RootMotion::new(default_bone(model, self.clip.unwrap_or(0))));
        }
        if self.root_motion {
            let t = self.mixer.world.translation;
            ui.label(format!("travelled ({:.2}, {:.2}, {:.2})", t.x, t.y, t.z));
        }
        self.root_motion != was
    }
}

/// A layer's settings as its rows show and edit them.
#[derive(Clone, Copy)]
struct LayerEdit {
    /// The clip it plays (an additive layer's clip, not its additive animation).
    clip: usize,
    /// The bone whose subtree its mask keeps (none: the whole body).
    mask: Option<usize>,
    weight: f32,
    additive: bool,
}

/// Layer `i`'s rows: its clip and "remove", its weight (held while it fades), its mask bone
/// (of `bones`) and the additive toggle; returns true when "remove" was clicked.
fn layer_rows(
    ui: &mut egui::Ui,
    i: usize,
    names: &[&str],
    bones: &[String],
    fading: bool,
    edit: &mut LayerEdit,
) -> bool {
    let mut remove = false;
    ui.horizontal(|ui| {
        egui::ComboBox::from_id_salt(("layer clip", i))
            .width(110.0)
            .selected_text(names.get(edit.clip).copied().unwrap_or("?"))
            .show_ui(ui, |ui| {
                for (c, n) in names.iter().enumerate() {
                    ui.selectable_value(&mut edit.clip, c, *n);
                }
            });
        if ui
            .small_button("remove")
            .on_hover_text("remove the layer")
            .clicked()
        {
            remove = true;
        }
    });
    ui.add_enabled(
        !fading,
        egui::Slider::new(&mut edit.weight, 0.0..=1.0).text(if fading {
            "fading"
        } else {
            "weight"
        }),
    );
    ui.horizontal(|ui| {
        egui::ComboBox::from_id_salt(("layer mask", i))
            .width(110.0)
            .selected_text(edit.mask.map_or("whole body", |b| bones[b].as_str()))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut edit.mask, None, "whole body");
                for (b, n) in bones.iter().enumerate() {
                    ui.selectable_value(&mut edit.mask, Some(b), n.as_str());
                }
            });
        ui.checkbox(&mut edit.additive, "additive");
    });
    remove
}
