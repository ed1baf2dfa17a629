//! Resolving a parsed graph file against a model: parameter, clip, bone and state names to
//! indices, nested machines flattened, 2D blend spaces triangulated, additive layers'
//! delta clips added to the rig, every value range-checked — each error at its JSON path.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::Arc;

use glam::Vec2;
use sinew::fade::Ramp;
use sinew::graph::{
    BlendPoint, BlendSpace, Compare, Condition, GraphLayer, GraphParts, LayerMode, Motion, Param,
    ParamKind, Source, SpaceKind, State, Transition, TransitionBlend,
};
use sinew::mask::build_mask;
use sinew::{Model, Rig};
use sinew_offline::additive::Reference;

use super::json::{
    At, ClipRef, GraphSpec, MaskSpec, ParamSpec, SpaceSpec, StateSpec, TransitionSpec,
};
use super::{GraphFileError, MAX_CONDITIONS, MAX_DEPTH, MAX_PARAMS, MAX_POINTS, MAX_TRANSITIONS};

/// Seconds a transition blends when the file does not say.
pub const DEFAULT_DURATION: f32 = 0.2;

/// What names are resolved against, and the file errors name.
pub(super) struct Resolver<'a> {
    pub file: &'a Path,
    pub model: &'a Model,
    params: Vec<Param>,
    /// Clip index → its additive animation in the rig (made once per clip).
    additive: HashMap<usize, usize>,
}

/// A machine's states flattened into one layer's list.
#[derive(Default)]
struct Flat {
    states: Vec<State>,
    /// Full name (`air/fall`) → state index.
    index: HashMap<String, usize>,
    /// Full name of a nested machine → (first state, end, entry state).
    groups: HashMap<String, (usize, usize, usize)>,
    transitions: Vec<Transition>,
}

/// A machine as the file writes it, at the top of a layer or inside a state.
struct MachineRef<'s> {
    entry: &'s Option<String>,
    states: &'s BTreeMap<String, StateSpec>,
    transitions: &'s [TransitionSpec],
}

impl<'a> Resolver<'a> {
    pub fn new(file: &'a Path, model: &'a Model) -> Self {
        Self {
            file,
            model,
            params: Vec::new(),
            additive: HashMap::new(),
        }
    }

    /// The whole file, or the first thing wrong in it.
    pub fn resolve(
        &mut self,
        spec: &GraphSpec,
        rig: &mut Rig,
    ) -> Result<GraphParts, GraphFileError> {
        self.params(&spec.parameters)?;
        let base = MachineRef {
            entry: &spec.entry,
            states: &spec.states,
            transitions: &spec.transitions,
        };
        let mut layers = vec![self.layer(
            "",
            "base".into(),
            LayerMode::Normal,
            1.0,
            &spec.mask,
            &base,
            rig,
        )?];
        for (i, l) in spec.layers.iter().enumerate() {
            let at = format!("layers[{i}].");
            let mode = match l.mode.as_deref() {
                None | Some("normal") => LayerMode::Normal,
                Some("additive") => LayerMode::Additive,
                Some(m) => {
                    return Err(self.invalid(
                        &format!("{at}mode"),
                        format!("'{m}': expected \"normal\" or \"additive\""),
                    ));
                }
            };
            let name = l.name.clone().unwrap_or_else(|| format!("layer {}", i + 1));
            let weight = self.number(&format!("{at}weight"), l.weight, 0.0)?;
            let m = MachineRef {
                entry: &l.entry,
                states: &l.states,
                transitions: &l.transitions,
            };
            layers.push(self.layer(&at, name, mode, weight, &l.mask, &m, rig)?);
        }
        Ok(GraphParts {
            params: std::mem::take(&mut self.params),
            layers,
        })
    }

    fn invalid(&self, path: &str, message: String) -> GraphFileError {
        GraphFileError::Invalid {
            file: self.file.to_path_buf(),
            path: path.trim_end_matches('.').to_string(),
            message,
        }
    }

    fn number(&self, at: &str, v: f32, min: f32) -> Result<f32, GraphFileError> {
        if v.is_finite() && v >= min {
            Ok(v)
        } else {
            Err(self.invalid(at, format!("{v}: expected a finite number >= {min}")))
        }
    }

    fn params(&mut self, specs: &BTreeMap<String, ParamSpec>) -> Result<(), GraphFileError> {
        if specs.len() > MAX_PARAMS {
            return Err(self.invalid(
                "parameters",
                format!("{} parameters: at most {MAX_PARAMS}", specs.len()),
            ));
        }
        for (name, p) in specs {
            let at = format!("parameters.{name}");
            check_name(name).map_err(|m| self.invalid(&at, m))?;
            let (kind, default) = match p {
                ParamSpec::Kind(k) => (k.as_str(), None),
                ParamSpec::Full(f) => (f.kind.as_str(), f.default.as_ref()),
            };
            let (kind, default) = match (kind, default) {
                ("float", None) => (ParamKind::Float, 0.0),
                ("float", Some(v)) => match v.as_f64() {
                    Some(x) if (x as f32).is_finite() => (ParamKind::Float, x as f32),
                    _ => {
                        return Err(self.invalid(
                            &format!("{at}.default"),
                            format!("{v}: expected a finite number"),
                        ));
                    }
                },
                ("bool", None) => (ParamKind::Bool, 0.0),
                ("bool", Some(v)) => match v.as_bool() {
                    Some(b) => (ParamKind::Bool, b as u8 as f32),
                    None => {
                        return Err(self.invalid(
                            &format!("{at}.default"),
                            format!("{v}: expected true or false"),
                        ));
                    }
                },
                ("trigger", None) => (ParamKind::Trigger, 0.0),
                ("trigger", Some(_)) => {
                    return Err(self.invalid(
                        &format!("{at}.default"),
                        "a trigger has no default (it starts cleared)".into(),
                    ));
                }
                (k, _) => {
                    return Err(self.invalid(
                        &at,
                        format!("type '{k}': expected \"float\", \"bool\" or \"trigger\""),
                    ));
                }
            };
            self.params.push(Param {
                name: name.clone(),
                kind,
                default,
            });
        }
        Ok(())
    }

    fn param(&self, at: &str, name: &str) -> Result<(usize, ParamKind), GraphFileError> {
        self.params
            .iter()
            .position(|p| p.name == name)
            .map(|i| (i, self.params[i].kind))
            .ok_or_else(|| {
                let known: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).collect();
                self.invalid(
                    at,
                    format!("no parameter named '{name}' (parameters: {})", list(&known)),
                )
            })
    }

    #[allow(clippy::too_many_arguments)]
    fn layer(
        &mut self,
        at: &str,
        name: String,
        mode: LayerMode,
        weight: f32,
        mask: &Option<MaskSpec>,
        machine: &MachineRef,
        rig: &mut Rig,
    ) -> Result<GraphLayer, GraphFileError> {
        let mask = match mask {
            None => None,
            Some(m) => {
                let bones: Vec<(&str, f32)> =
                    m.bones.iter().map(|(k, v)| (k.as_str(), *v)).collect();
                let w = build_mask(&self.model.skeleton, m.default, &bones).map_err(|e| {
                    let text = e.to_string();
                    let text = text.strip_prefix("mask: ").unwrap_or(&text).to_string();
                    self.invalid(&format!("{at}mask"), text)
                })?;

                Some(Arc::from(w))
            }
        };
        let mut flat = Flat::default();
        let (_, _, entry) = self.machine(at, "", machine, mode, 0, &mut flat, rig)?;
        Ok(GraphLayer {
            name,
            mode,
            weight,
            mask,
            entry,
            states: flat.states,
            transitions: flat.transitions,
        })
    }

    /// Flattens a machine's states into `flat` (nested machines' states consecutive, named
    /// `scope/name`), then its transitions; returns its (first, end, entry) states.
    #[allow(clippy::too_many_arguments)]
    fn machine(
        &mut self,
        at: &str,
        scope: &str,
        m: &MachineRef,
        mode: LayerMode,
        depth: usize,
        flat: &mut Flat,
        rig: &mut Rig,
    ) -> Result<(usize, usize, usize), GraphFileError> {
        if depth > MAX_DEPTH {
            return Err(self.invalid(at, format!("machines nested deeper than {MAX_DEPTH}")));
        }
        if m.states.is_empty() {
            return Err(self.invalid(
                &format!("{at}states"),
                "no states: a machine needs at least one".into(),
            ));
        }
        let first = flat.states.len();
        let nested_from = flat.transitions.len();
        for (name, s) in m.states {
            let sat = format!("{at}states.{name}");
            check_name(name).map_err(|msg| self.invalid(&sat, msg))?;
            let full = format!("{scope}{name}");
            if flat.states.len() >= sinew::graph::MAX_STATES {
                return Err(self.invalid(
                    &sat,
                    format!("more than {} states in one layer", sinew::graph::MAX_STATES),
                ));
            }
            if let Some(sub) = self.state_machine(&sat, s)? {
                let inner = MachineRef {
                    entry: &sub.entry,
                    states: &sub.states,
                    transitions: &sub.transitions,
                };
                let g = self.machine(
                    &format!("{sat}.machine."),
                    &format!("{full}/"),
                    &inner,
                    mode,
                    depth + 1,
                    flat,
                    rig,
                )?;
                flat.groups.insert(full, g);
                continue;
            }
            let motion = self.motion(&sat, s, mode, rig)?;
            flat.index.insert(full.clone(), flat.states.len());
            flat.states.push(State {
                name: full,
                motion,
                speed: self.number(&format!("{sat}.speed"), s.speed, 0.0)?,
                looping: s.looping,
            });
        }
        let end = flat.states.len();
        let entry = match m.entry {
            Some(e) => self.target(&format!("{at}entry"), scope, e, flat)?,
            None if m.states.len() == 1 => {
                let only = m.states.keys().next().map_or("", |k| k.as_str());
                self.target(&format!("{at}entry"), scope, only, flat)?
            }
            None => {
                let names: Vec<&str> = m.states.keys().map(|k| k.as_str()).collect();
                return Err(self.invalid(
                    &format!("{at}entry"),
                    format!(
                        "missing: the state this machine starts in (states: {})",
                        list(&names)
                    ),
                ));
            }
        };
        if m.transitions.len() > MAX_TRANSITIONS {
            return Err(self.invalid(
                &format!("{at}transitions"),
                format!(
                    "{} transitions: at most {MAX_TRANSITIONS}",
                    m.transitions.len()
                ),
            ));
        }
        for (i, t) in m.transitions.iter().enumerate() {
            let tat = format!("{at}transitions[{i}]");
            let tr = self.transition(&tat, scope, (first, end), t, flat)?;
            flat.transitions.push(tr);
        }
        // This machine's transitions before its nested machines' (tried first at equal
        // priority, as an enclosing machine's are).
        let own = m.transitions.len();
        flat.transitions[nested_from..].rotate_right(own);
        Ok((first, end, entry))
    }

    /// A state's nested machine, after checking it has exactly one of clip, blend space and
    /// machine.
    fn state_machine<'s>(
        &self,
        at: &str,
        s: &'s StateSpec,
    ) -> Result<Option<&'s super::json::MachineSpec>, GraphFileError> {
        let n = s.clip.is_some() as u8 + s.blend_space.is_some() as u8 + s.machine.is_some() as u8;
        if n != 1 {
            return Err(self.invalid(
                at,
                "expected exactly one of \"clip\", \"blend_space\" and \"machine\"".into(),
            ));
        }
        Ok(s.machine.as_deref())
    }

    fn motion(
        &mut self,
        at: &str,
        s: &StateSpec,
        mode: LayerMode,
        rig: &mut Rig,
    ) -> Result<Motion, GraphFileError> {
        if let Some(c) = &s.clip {
            let animation = self.clip(&format!("{at}.clip"), c, mode, rig)?;
            return Ok(Motion::Clip { animation });
        }
        let bs = s.blend_space.as_ref().expect("checked by state_machine");
        Ok(Motion::Space(self.space(
            &format!("{at}.blend_space"),
            bs,
            mode,
            rig,
        )?))
    }

    /// A clip by name or index, as an animation of the rig (its additive form in an additive
    /// layer, made once).
    fn clip(
        &mut self,
        at: &str,
        c: &ClipRef,
        mode: LayerMode,
        rig: &mut Rig,
    ) -> Result<usize, GraphFileError> {
        let clips = &self.model.clips;
        let index = match c {
            ClipRef::Index(i) if *i < clips.len() => *i,
            ClipRef::Index(i) => {
                return Err(
                    self.invalid(at, format!("clip {i} out of range ({} clips)", clips.len()))
                );
            }
            ClipRef::Name(n) => clips.iter().position(|c| &c.name == n).ok_or_else(|| {
                let names: Vec<&str> = clips.iter().map(|c| c.name.as_str()).collect();
                self.invalid(at, format!("no clip named '{n}' (clips: {})", list(&names)))
            })?,
        };
        if mode == LayerMode::Normal {
            return Ok(index);
        }
        if let Some(&a) = self.additive.get(&index) {
            return Ok(a);
        }
        let a = sinew_offline::additive::add_to_rig(rig, self.model, index, Reference::Start)
            .map_err(|source| GraphFileError::Rig {
                file: self.file.to_path_buf(),
                path: at.to_string(),
                source: Box::new(source),
            })?;
        self.additive.insert(index, a);
        Ok(a)
    }

    fn space(
        &mut self,
        at: &str,
        s: &SpaceSpec,
        mode: LayerMode,
        rig: &mut Rig,
    ) -> Result<BlendSpace, GraphFileError> {
        if s.points.is_empty() || s.points.len() > MAX_POINTS {
            return Err(self.invalid(
                &format!("{at}.points"),
                format!("{} points: expected 1 to {MAX_POINTS}", s.points.len()),
            ));
        }
        let two = match s.kind.as_str() {
            "1d" => false,
            "2d" | "directional" => true,
            k => {
                return Err(self.invalid(
                    &format!("{at}.type"),
                    format!("'{k}': expected \"1d\", \"2d\" or \"directional\""),
                ));
            }
        };
        let params = self.space_params(at, s, two)?;
        let mut points = Vec::with_capacity(s.points.len());
        for (i, p) in s.points.iter().enumerate() {
            let pat = format!("{at}.points[{i}]");
            let pos = match (&p.at, two) {
                (At::One(x), false) => Vec2::new(*x, 0.0),
                (At::Two([x, y]), true) => Vec2::new(*x, *y),
                (_, false) => {
                    return Err(self.invalid(
                        &format!("{pat}.at"),
                        "expected a number (a 1D position)".into(),
                    ));
                }
                (_, true) => {
                    return Err(self.invalid(&format!("{pat}.at"), "expected [x, y]".into()));
                }
            };
            if !pos.is_finite() {
                return Err(self.invalid(&format!("{pat}.at"), "expected finite numbers".into()));
            }
            // As close as the runtime counts as one position.
            if let Some(j) = points
                .iter()
                .position(|q: &BlendPoint| q.at.distance(pos) < 1e-5)
            {
                return Err(self.invalid(
                    &format!("{pat}.at"),
                    format!("the same position as points[{j}]"),
                ));
            }
            if !(p.speed.is_finite() && p.speed > 0.0) {
                return Err(self.invalid(
                    &format!("{pat}.speed"),
                    format!("{}: expected a number > 0", p.speed),
                ));
            }
            let animation = self.clip(&format!("{pat}.clip"), &p.clip, mode, rig)?;
            points.push(BlendPoint {
                animation,
                at: pos,
                speed: p.speed,
            });
        }
        let kind = match (s.kind.as_str(), params) {
            ("1d", [p, _]) => {
                points.sort_by(|a, b| a.at.x.total_cmp(&b.at.x));
                SpaceKind::Linear { param: p }
            }
            ("2d", params) => {
                let at_list: Vec<Vec2> = points.iter().map(|p| p.at).collect();
                let triangles = sinew_offline::triangulate::delaunay(&at_list)
                    .map_err(|e| self.invalid(&format!("{at}.points"), e.to_string()))?;
                SpaceKind::Triangles { params, triangles }
            }
            (_, params) => SpaceKind::Directional { params },
        };
        Ok(BlendSpace { kind, points })
    }

    /// The float parameters a space reads (`parameter` for 1D, `parameters` for 2D).
    fn space_params(
        &self,
        at: &str,
        s: &SpaceSpec,
        two: bool,
    ) -> Result<[usize; 2], GraphFileError> {
        let float = |at: &str, name: &str| -> Result<usize, GraphFileError> {
            match self.param(at, name)? {
                (i, ParamKind::Float) => Ok(i),
                (_, k) => Err(self.invalid(
                    at,
                    format!("'{name}' is a {k:?} parameter: blend spaces read float parameters"),
                )),
            }
        };
        match (two, &s.parameter, &s.parameters) {
            (false, Some(p), None) => Ok([float(&format!("{at}.parameter"), p)?, 0]),
            (true, None, Some([x, y])) => Ok([
                float(&format!("{at}.parameters[0]"), x)?,
                float(&format!("{at}.parameters[1]"), y)?,
            ]),
            (false, _, _) => {
                Err(self.invalid(at, "a 1D space takes \"parameter\": \"name\"".into()))
            }
            (true, _, _) => {
                Err(self.invalid(at, "a 2D space takes \"parameters\": [\"x\", \"y\"]".into()))
            }
        }
    }

    /// The state `name` (relative to `scope`) a transition or entry goes to: a state, or a
    /// nested machine's entry.
    fn target(
        &self,
        at: &str,
        scope: &str,
        name: &str,
        flat: &Flat,
    ) -> Result<usize, GraphFileError> {
        let full = format!("{scope}{name}");
        if let Some(&i) = flat.index.get(&full) {
            return Ok(i);
        }
        if let Some(&(_, _, entry)) = flat.groups.get(&full) {
            return Ok(entry);
        }
        Err(self.unknown_state(at, scope, name, flat))
    }

    fn unknown_state(&self, at: &str, scope: &str, name: &str, flat: &Flat) -> GraphFileError {
        let mut names: Vec<&str> = (flat.index.keys().chain(flat.groups.keys()))
            .filter_map(|k| k.strip_prefix(scope))
            .collect();
        names.sort_unstable();
        self.invalid(
            at,
            format!("no state named '{name}' (states: {})", list(&names)),
        )
    }

    fn transition(
        &self,
        at: &str,
        scope: &str,
        (first, end): (usize, usize),
        t: &TransitionSpec,
        flat: &Flat,
    ) -> Result<Transition, GraphFileError> {
        let from = if t.from == "*" {
            if scope.is_empty() {
                Source::Any
            } else {
                Source::Group { first, end }
            }
        } else {
            let full = format!("{scope}{}", t.from);
            match (flat.index.get(&full), flat.groups.get(&full)) {
                (Some(&i), _) => Source::State(i),
                (None, Some(&(f, e, _))) => Source::Group { first: f, end: e },
                _ => return Err(self.unknown_state(&format!("{at}.from"), scope, &t.from, flat)),
            }
        };
        let to = self.target(&format!("{at}.to"), scope, &t.to, flat)?;
        if t.when.len() > MAX_CONDITIONS {
            return Err(self.invalid(
                &format!("{at}.when"),
                format!("{} conditions: at most {MAX_CONDITIONS}", t.when.len()),
            ));
        }
        let conditions = (t.when.iter().enumerate())
            .map(|(i, c)| self.condition(&format!("{at}.when[{i}]"), c))
            .collect::<Result<Vec<_>, _>>()?;
        let exit_time = match t.exit_time {
            Some(e) => Some(self.number(&format!("{at}.exit_time"), e, 0.0)?),
            None => None,
        };
        if conditions.is_empty() && exit_time.is_none() {
            return Err(self.invalid(at, "neither \"when\" nor \"exit_time\": the transition would be taken at once, every time".into()));
        }
        let duration = self.number(
            &format!("{at}.duration"),
            t.duration.unwrap_or(DEFAULT_DURATION),
            0.0,
        )?;
        let longest = sinew::graph::inertia::MAX_TIME;
        if duration > longest {
            return Err(self.invalid(
                &format!("{at}.duration"),
                format!("{duration} s: at most {longest} s"),
            ));
        }
        let ramp = match t.ramp.as_deref() {
            None | Some("smooth") => Ramp::Smooth,
            Some("linear") => Ramp::Linear,
            Some(r) => {
                return Err(self.invalid(
                    &format!("{at}.ramp"),
                    format!("'{r}': expected \"smooth\" or \"linear\""),
                ));
            }
        };
        let blend = match t.blend.as_deref() {
            None | Some("cross_fade") => TransitionBlend::CrossFade(ramp),
            Some("inertialize") if t.ramp.is_none() => TransitionBlend::Inertialize,
            Some("inertialize") => {
                return Err(self.invalid(
                    &format!("{at}.ramp"),
                    "an inertialized transition has no ramp".into(),
                ));
            }
            Some(b) => {
                return Err(self.invalid(
                    &format!("{at}.blend"),
                    format!("'{b}': expected \"cross_fade\" or \"inertialize\""),
                ));
            }
        };
        Ok(Transition {
            from,
            to,
            conditions,
            exit_time,
            duration,
            blend,
            sync: t.sync,
            priority: t.priority,
            interruptible: t.interruptible,
        })
    }

    /// `name` (a bool that must be true, or a trigger), `!name` (a bool that must be false)
    /// or `name OP number` (`<`, `<=`, `>`, `>=`, `==`, `!=`; bools also `== true`).
    fn condition(&self, at: &str, text: &str) -> Result<Condition, GraphFileError> {
        let s = text.trim();
        let ops = [
            ("<=", Compare::LessEq),
            (">=", Compare::GreaterEq),
            ("==", Compare::Equal),
            ("!=", Compare::NotEqual),
            ("<", Compare::Less),
            (">", Compare::Greater),
        ];
        let found = s.char_indices().find_map(|(i, _)| {
            ops.iter()
                .find(|(sym, _)| s[i..].starts_with(sym))
                .map(|&(sym, op)| (i, sym, op))
        });
        let Some((i, sym, op)) = found else {
            let (name, value) = match s.strip_prefix('!') {
                Some(n) => (n.trim(), false),
                None => (s, true),
            };
            return match (self.param(at, name)?, value) {
                ((p, ParamKind::Bool), v) => Ok(Condition::Bool { param: p, value: v }),
                ((p, ParamKind::Trigger), true) => Ok(Condition::Trigger { param: p }),
                ((_, ParamKind::Trigger), false) => Err(self.invalid(
                    at,
                    format!(
                        "'{text}': a trigger is tested by its name alone (it cannot be negated)"
                    ),
                )),
                ((_, k), _) => Err(self.invalid(
                    at,
                    format!(
                        "'{text}': '{name}' is a {k:?} parameter: compare it (\"{name} > 0.5\")"
                    ),
                )),
            };
        };
        let (name, value) = (s[..i].trim(), s[i + sym.len()..].trim());
        match self.param(at, name)? {
            (p, ParamKind::Float) => match value.parse::<f32>() {
                Ok(v) if v.is_finite() => Ok(Condition::Compare {
                    param: p,
                    op,
                    value: v,
                }),
                _ => Err(self.invalid(
                    at,
                    format!("'{text}': expected a finite number after '{sym}', found '{value}'"),
                )),
            },
            (p, ParamKind::Bool) => match (op, value) {
                (Compare::Equal, "true") | (Compare::NotEqual, "false") => Ok(Condition::Bool {
                    param: p,
                    value: true,
                }),
                (Compare::Equal, "false") | (Compare::NotEqual, "true") => Ok(Condition::Bool {
                    param: p,
                    value: false,
                }),
                _ => Err(self.invalid(
                    at,
                    format!("'{text}': a bool is compared with == or != and true or false"),
                )),
            },
            (_, ParamKind::Trigger) => Err(self.invalid(
                at,
                format!("'{text}': a trigger is tested by its name alone"),
            )),
        }
    }
}

/// State and parameter names: non-empty, without `/`, not `*`.
fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() || name == "*" || name.contains('/') || name.len() > 256 {
        Err(format!(
            "'{name}': a name is 1 to 256 characters, not \"*\", without '/'"
        ))
    } else {
        Ok(())
    }
}

/// The first names of a list, for messages.
fn list(names: &[&str]) -> String {
    const SHOWN: usize = 12;
    let mut s = names
        .iter()
        .take(SHOWN)
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(", … {} more", names.len() - SHOWN));
    }
    if s.is_empty() { "none".into() } else { s }
}
