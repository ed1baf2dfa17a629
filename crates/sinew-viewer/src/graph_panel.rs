//! The viewer's animation graph (`sinew view --graph G.json`): the graph drives the character
//! instead of the layer stack, and its panel draws each layer's states and transitions (the
//! current state filled, the states blending shaded by weight, the running transition's
//! progress), with a slider per float parameter, a box per bool and a button per trigger.
//! The keyboard drives a locomotion graph: W/S speed, A/D direction, Space jump.

use std::sync::Arc;

use egui::{Color32, Pos2, Stroke, Vec2};
use sinew::graph::{Graph, GraphEventKind, GraphInstance, Motion, ParamKind, Source, SpaceKind};
use sinew::{JobError, Model, Rig, Transform};

/// Builds the graph for a model and its rig (additive layers add clips to the rig); the
/// message says why not.
pub type GraphBuilder = Arc<dyn Fn(&Model, &mut Rig) -> Result<Graph, String> + Send + Sync>;

/// The graph the viewer drives each model it opens with: its name and its builder.
#[derive(Clone)]
pub struct GraphSource {
    /// Shown in the panel (the file's name).
    pub name: String,
    /// Builds it for a model.
    pub build: GraphBuilder,
}

impl std::fmt::Debug for GraphSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphSource")
            .field("name", &self.name)
            .finish()
    }
}

/// How much a key press moves a parameter.
const SPEED_STEP: f32 = 0.5;
const DIRECTION_STEP: f32 = 0.3;

/// A graph driving the shown character.
pub(super) struct Driven {
    pub name: String,
    pub graph: Graph,
    pub instance: GraphInstance,
    /// Per parameter, the slider's range (floats: the blend spaces' extent along it).
    ranges: Vec<(f32, f32)>,
    /// The latest events, newest last.
    recent: Vec<String>,
}

impl Driven {
    pub fn new(name: String, graph: Graph, rig: &Rig) -> Self {
        let instance = GraphInstance::new(&graph, rig);
        let ranges = slider_ranges(&graph);
        Self {
            name,
            graph,
            instance,
            ranges,
            recent: Vec::new(),
        }
    }

    /// Advances by `dt` into `locals`.
    pub fn update(&mut self, rig: &Rig, dt: f32, locals: &mut [Transform]) -> Result<(), JobError> {
        self.instance.update(&self.graph, rig, dt, locals)?;
        for e in self.instance.events() {
            let states = &self.graph.layers()[e.layer].states;
            let text = match e.kind {
                GraphEventKind::TransitionStarted { from, to, .. } => {
                    format!("{} → {}", states[from].name, states[to].name)
                }
                GraphEventKind::Marker {
                    animation, marker, ..
                } => {
                    let a = &rig.animations()[animation];
                    format!("{}: {}", a.name, a.markers[marker].name)
                }
                _ => continue,
            };
            self.recent.push(text);
        }
        let keep = self.recent.len().saturating_sub(4);
        self.recent.drain(..keep);
        Ok(())
    }

    /// The base layer's current state, by name.
    pub fn state_name(&self) -> String {
        let l = &self.graph.layers()[0];
        l.states[self.instance.current_state(0)].name.clone()
    }

    /// The parameters by name and value.
    pub fn parameters(&self) -> Vec<(String, f32)> {
        (self.graph.params().iter().zip(self.instance.values()))
            .map(|(p, &v)| (p.name.clone(), v))
            .collect()
    }

    /// The first float parameter with one of `names` (as a lowercase name).
    fn float_named(&self, names: &[&str]) -> Option<usize> {
        self.graph.params().iter().position(|p| {
            p.kind == ParamKind::Float && names.contains(&p.name.to_ascii_lowercase().as_str())
        })
    }

    /// W/S speed, A/D direction (or strafe), Space jump (a trigger of that name).
    pub fn keys(&mut self, ctx: &egui::Context) {
        let pressed = |k: egui::Key| ctx.input(|i| i.key_pressed(k));
        use egui::Key;
        let speed = self.float_named(&["speed", "velocity"]);
        let direction = self.float_named(&["direction", "strafe", "turn", "x"]);
        let mut nudge = |p: Option<usize>, by: f32| {
            if let Some(p) = p {
                let (lo, hi) = self.ranges[p];
                let v = (self.instance.values()[p] + by).clamp(lo, hi);
                let _ = self.instance.set(&self.graph, p, v);
            }
        };
        if pressed(Key::W) {
            nudge(speed, SPEED_STEP);
        }
        if pressed(Key::S) {
            nudge(speed, -SPEED_STEP);
        }
        if pressed(Key::D) {
            nudge(direction, DIRECTION_STEP);
        }
        if pressed(Key::A) {
            nudge(direction, -DIRECTION_STEP);
        }
        if pressed(Key::Space) {
            let _ = self.instance.trigger(&self.graph, "jump");
        }
    }

    /// The panel: parameters, then per layer its diagram and what it plays.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Graph");
        ui.label(format!(
            "{} (W/S speed, A/D direction, Space jump)",
            self.name
        ));
        self.parameters_ui(ui);
        for li in 0..self.graph.layers().len() {
            ui.separator();
            self.layer_ui(ui, li);
        }
        if !self.recent.is_empty() {
            ui.separator();
            for r in &self.recent {
                ui.small(r);
            }
        }
    }

    fn parameters_ui(&mut self, ui: &mut egui::Ui) {
        for i in 0..self.graph.params().len() {
            let p = &self.graph.params()[i];
            let (name, kind) = (p.name.clone(), p.kind);
            let v = self.instance.values()[i];
            match kind {
                ParamKind::Float => {
                    let (lo, hi) = self.ranges[i];
                    let mut x = v;
                    if ui
                        .add(egui::Slider::new(&mut x, lo..=hi).text(&name))
                        .changed()
                    {
                        let _ = self.instance.set(&self.graph, i, x);
                    }
                }
                ParamKind::Bool => {
                    let mut b = v != 0.0;
                    if ui.checkbox(&mut b, &name).changed() {
                        let _ = self.instance.set(&self.graph, i, b as u8 as f32);
                    }
                }
                ParamKind::Trigger => {
                    let label = if v != 0.0 {
                        format!("{name} (set)")
                    } else {
                        name
                    };
                    if ui.button(label).clicked() {
                        let _ = self.instance.set(&self.graph, i, 1.0);
                    }
                }
            }
        }
    }

    fn layer_ui(&mut self, ui: &mut egui::Ui, li: usize) {
        let layer = &self.graph.layers()[li];
        ui.label(format!("layer '{}'", layer.name));
        let active: Vec<(usize, f32, f32)> = self.instance.active_states(li).collect();
        let current = self.instance.current_state(li);
        diagram(ui, layer, &active, current);
        let phase = active.last().map_or(0.0, |a| a.2);
        ui.label(format!(
            "{} at {:.0} %",
            layer.states[current].name,
            100.0 * phase
        ));
        if let Some(t) = self.instance.transition(li) {
            let text = format!(
                "{} → {}",
                layer.states[t.from].name, layer.states[t.to].name
            );
            ui.add(egui::ProgressBar::new(t.progress()).text(text));
        }
    }
}

/// Each float parameter's slider range: the extent of the blend-space points along it (a
/// little wider), else −1 to 5; bools and triggers 0 to 1.
fn slider_ranges(graph: &Graph) -> Vec<(f32, f32)> {
    let mut ranges: Vec<Option<(f32, f32)>> = vec![None; graph.params().len()];
    let mut widen = |p: usize, x: f32| {
        let r = ranges[p].get_or_insert((x, x));
        *r = (r.0.min(x), r.1.max(x));
    };
    for s in graph.layers().iter().flat_map(|l| &l.states) {
        let Motion::Space(bs) = &s.motion else {
            continue;
        };
        let params = match &bs.kind {
            SpaceKind::Linear { param } => [*param, usize::MAX],
            SpaceKind::Triangles { params, .. } | SpaceKind::Directional { params } => *params,
        };
        for p in &bs.points {
            widen(params[0], p.at.x);
            if params[1] != usize::MAX {
                widen(params[1], p.at.y);
            }
        }
    }
    (ranges.iter().zip(graph.params()))
        .map(|(r, p)| match (p.kind, r) {
            (ParamKind::Float, Some((lo, hi))) => {
                let pad = 0.1 * (hi - lo).max(1.0);
                (lo.min(p.default) - pad, hi.max(p.default) + pad)
            }
            (ParamKind::Float, None) => (p.default.min(-1.0), p.default.max(5.0)),
            _ => (0.0, 1.0),
        })
        .collect()
}

/// The layer's states on a circle, its transitions as arrows (from "any state" as short
/// arrows into their destination), the current state filled and the blending ones shaded by
/// their weight.
fn diagram(
    ui: &mut egui::Ui,
    layer: &sinew::graph::GraphLayer,
    active: &[(usize, f32, f32)],
    current: usize,
) {
    let n = layer.states.len();
    let size = Vec2::new(ui.available_width().min(220.0), 150.0);
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let centre = rect.center();
    let radius = (size.x.min(size.y) * 0.5 - 22.0).max(10.0);
    let at = |s: usize| {
        let a = std::f32::consts::TAU * s as f32 / n.max(1) as f32 - std::f32::consts::FRAC_PI_2;
        centre + Vec2::new(a.cos(), a.sin()) * radius
    };
    let visuals = ui.visuals();
    let (line, text) = (visuals.weak_text_color(), visuals.text_color());
    let highlight = visuals.selection.bg_fill;
    let arrow = |from: Pos2, to: Pos2, colour: Color32| {
        let d = (to - from).normalized();
        let (a, b) = (from + d * 12.0, to - d * 12.0);
        painter.line_segment([a, b], Stroke::new(1.0, colour));
        let side = Vec2::new(-d.y, d.x) * 3.5;
        painter.line_segment([b, b - d * 7.0 + side], Stroke::new(1.0, colour));
        painter.line_segment([b, b - d * 7.0 - side], Stroke::new(1.0, colour));
    };
    for t in &layer.transitions {
        let to = at(t.to);
        match t.from {
            Source::State(s) => arrow(at(s), to, line),
            Source::Any | Source::Group { .. } => arrow(centre, to, line),
        }
    }
    for s in 0..n {
        let p = at(s);
        let weight = (active.iter().find(|a| a.0 == s)).map_or(0.0, |a| a.1);
        if s == current {
            painter.circle_filled(p, 10.0, highlight);
        } else if weight > 0.0 {
            painter.circle_filled(p, 10.0, highlight.gamma_multiply(weight.clamp(0.2, 1.0)));
        }
        painter.circle_stroke(p, 10.0, Stroke::new(1.0, text));
        let name: String = layer.states[s].name.chars().take(14).collect();
        painter.text(
            p + Vec2::new(0.0, 12.0),
            egui::Align2::CENTER_TOP,
            name,
            egui::FontId::proportional(10.0),
            text,
        );
    }
}
