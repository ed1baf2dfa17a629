//! The checks [`super::Graph::new`] makes once, so that evaluation never indexes out of
//! range or reads a value it cannot use.

use super::def::{Condition, GraphLayer, LayerMode, Motion, ParamKind, Source, State, Transition};
use super::{GraphError, GraphParts, MAX_GRAPH_LAYERS, MAX_STATES};
use crate::rig::Rig;

/// Every part of `parts` against `rig`.
pub(super) fn parts(parts: &GraphParts, rig: &Rig) -> Result<(), GraphError> {
    let n = parts.layers.len();
    if n == 0 || n > MAX_GRAPH_LAYERS {
        return Err(invalid(
            "layers",
            format!("{n} layers: expected 1 to {MAX_GRAPH_LAYERS}"),
        ));
    }
    params(parts)?;
    for (li, layer) in parts.layers.iter().enumerate() {
        let at = format!("layers[{li}] '{}'", layer.name);
        if li == 0 && layer.mode == LayerMode::Additive {
            return Err(invalid(&at, "the first layer must be a normal one".into()));
        }
        self::layer(&at, layer, parts, rig)?;
    }
    Ok(())
}

fn invalid(what: &str, message: String) -> GraphError {
    GraphError::Invalid {
        what: what.to_string(),
        message,
    }
}

fn finite(what: &str, v: f32, min: f32) -> Result<(), GraphError> {
    if v.is_finite() && v >= min {
        Ok(())
    } else {
        Err(invalid(
            what,
            format!("{v}: expected a finite number >= {min}"),
        ))
    }
}

fn params(parts: &GraphParts) -> Result<(), GraphError> {
    for (i, p) in parts.params.iter().enumerate() {
        let at = format!("params[{i}] '{}'", p.name);
        if p.name.is_empty() || parts.params[..i].iter().any(|q| q.name == p.name) {
            return Err(invalid(&at, "names must be non-empty and distinct".into()));
        }
        let ok = match p.kind {
            ParamKind::Float => p.default.is_finite(),
            ParamKind::Bool | ParamKind::Trigger => p.default == 0.0 || p.default == 1.0,
        };
        if !ok {
            return Err(invalid(&at, format!("default {} does not fit", p.default)));
        }
    }
    Ok(())
}

fn layer(at: &str, l: &GraphLayer, parts: &GraphParts, rig: &Rig) -> Result<(), GraphError> {
    finite(&format!("{at}.weight"), l.weight, 0.0)?;
    if let Some(m) = &l.mask
        && (m.len() != rig.bone_count() || m.iter().any(|w| !(w.is_finite() && *w >= 0.0)))
    {
        return Err(invalid(
            &format!("{at}.mask"),
            format!(
                "{} weights: expected {} finite weights >= 0",
                m.len(),
                rig.bone_count()
            ),
        ));
    }
    let n = l.states.len();
    if n == 0 || n > MAX_STATES {
        return Err(invalid(
            at,
            format!("{n} states: expected 1 to {MAX_STATES}"),
        ));
    }
    if l.entry >= n {
        return Err(invalid(at, format!("entry state {} of {n}", l.entry)));
    }
    for (si, s) in l.states.iter().enumerate() {
        state(
            &format!("{at}.states[{si}] '{}'", s.name),
            s,
            l.mode,
            parts,
            rig,
        )?;
    }
    for (ti, t) in l.transitions.iter().enumerate() {
        transition(&format!("{at}.transitions[{ti}]"), t, n, parts)?;
    }
    Ok(())
}

fn animation(at: &str, a: usize, mode: LayerMode, rig: &Rig) -> Result<(), GraphError> {
    let count = rig.animations().len();
    if a >= count {
        return Err(invalid(at, format!("animation {a} of {count}")));
    }
    let additive = mode == LayerMode::Additive;
    if rig.is_additive(a) != additive {
        let (is, layer) = if additive {
            ("not additive", "an additive")
        } else {
            ("additive", "a normal")
        };
        return Err(invalid(
            at,
            format!("animation {a} is {is} but plays in {layer} layer"),
        ));
    }
    Ok(())
}

fn state(
    at: &str,
    s: &State,
    mode: LayerMode,
    parts: &GraphParts,
    rig: &Rig,
) -> Result<(), GraphError> {
    finite(&format!("{at}.speed"), s.speed, 0.0)?;
    match &s.motion {
        Motion::Clip { animation: a } => animation(at, *a, mode, rig),
        Motion::Space(bs) => {
            use super::def::SpaceKind;
            let ps: &[usize] = match &bs.kind {
                SpaceKind::Linear { param } => std::slice::from_ref(param),
                SpaceKind::Triangles { params, .. } | SpaceKind::Directional { params } => params,
            };
            for &p in ps {
                match parts.params.get(p) {
                    Some(x) if x.kind == ParamKind::Float => {}
                    _ => {
                        return Err(invalid(
                            at,
                            format!("blend parameter {p} is not a float parameter"),
                        ));
                    }
                }
            }
            for (pi, p) in bs.points.iter().enumerate() {
                let pat = format!("{at}.points[{pi}]");
                animation(&pat, p.animation, mode, rig)?;
                if !(p.speed.is_finite() && p.speed > 0.0) {
                    return Err(invalid(&pat, format!("speed {}: expected > 0", p.speed)));
                }
            }
            Ok(())
        }
    }
}

fn transition(
    at: &str,
    t: &Transition,
    states: usize,
    parts: &GraphParts,
) -> Result<(), GraphError> {
    let ok = match t.from {
        Source::Any => true,
        Source::State(s) => s < states,
        Source::Group { first, end } => first < end && end <= states,
    };
    if !ok || t.to >= states {
        return Err(invalid(
            at,
            format!("source or destination out of range ({states} states)"),
        ));
    }
    finite(&format!("{at}.duration"), t.duration, 0.0)?;
    if t.duration > super::inertia::MAX_TIME {
        return Err(invalid(
            &format!("{at}.duration"),
            format!("{} s: at most {} s", t.duration, super::inertia::MAX_TIME),
        ));
    }
    if let Some(e) = t.exit_time {
        finite(&format!("{at}.exit_time"), e, 0.0)?;
    }
    for (ci, c) in t.conditions.iter().enumerate() {
        let want = match c {
            Condition::Compare { value, .. } => {
                finite(&format!("{at}.conditions[{ci}]"), *value, f32::MIN)?;
                ParamKind::Float
            }
            Condition::Bool { .. } => ParamKind::Bool,
            Condition::Trigger { .. } => ParamKind::Trigger,
        };
        match parts.params.get(c.param()) {
            Some(p) if p.kind == want => {}
            _ => {
                return Err(invalid(
                    &format!("{at}.conditions[{ci}]"),
                    format!("parameter {} is not a {want:?} parameter", c.param()),
                ));
            }
        }
    }
    Ok(())
}
