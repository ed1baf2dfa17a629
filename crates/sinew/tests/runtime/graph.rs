//! The animation graph against independent references: blend-space weights against direct
//! f64 computations (linear, barycentric by Cramer's rule, polar), the Delaunay property
//! checked by circumcircles, transitions against a hand-computed timeline, inertialization
//! against the outgoing clip's own continuation and the incoming clip's f64 samples, phase
//! sync by foot contacts.

use glam::{DVec2, Vec2, Vec3};
use sinew::fade::Ramp;
use sinew::graph::inertia::Decay;
use sinew::graph::space::SpaceWeights;
use sinew::graph::*;
use sinew::{Model, Rig, Transform};
use sinew_offline::demo;
use sinew_offline::triangulate::delaunay;
use sinew_reference::pose::to_root;
use sinew_reference::sample::pose_at;

fn clip(model: &Model, name: &str) -> usize {
    model.find_clip(name).unwrap()
}

fn clip_state(name: &str, animation: usize, looping: bool) -> State {
    State {
        name: name.into(),
        motion: Motion::Clip { animation },
        speed: 1.0,
        looping,
    }
}

fn param(name: &str, kind: ParamKind) -> Param {
    Param {
        name: name.into(),
        kind,
        default: 0.0,
    }
}

fn transition(from: Source, to: usize, conditions: Vec<Condition>) -> Transition {
    Transition {
        from,
        to,
        conditions,
        exit_time: None,
        duration: 0.0,
        blend: TransitionBlend::CrossFade(Ramp::Smooth),
        sync: false,
        priority: 0,
        interruptible: false,
    }
}

fn one_layer(params: Vec<Param>, states: Vec<State>, transitions: Vec<Transition>) -> GraphParts {
    GraphParts {
        params,
        layers: vec![GraphLayer {
            name: "base".into(),
            mode: LayerMode::Normal,
            weight: 1.0,
            mask: None,
            entry: 0,
            states,
            transitions,
        }],
    }
}

fn space(kind: SpaceKind, points: &[(usize, Vec2)]) -> BlendSpace {
    BlendSpace {
        kind,
        points: points
            .iter()
            .map(|&(animation, at)| BlendPoint {
                animation,
                at,
                speed: 1.0,
            })
            .collect(),
    }
}

/// Largest difference between two poses: translation and scale components, and twice the
/// largest quaternion component difference (about the angle between them, in radians; the
/// sign of `q` chosen nearest).
fn pose_diff(a: &[Transform], b: &[Transform]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let (p, q) = (glam::Vec4::from(x.rotation), glam::Vec4::from(y.rotation));
            let angle = 2.0 * (p - q).abs().max_element().min((p + q).abs().max_element());
            (x.translation - y.translation)
                .abs()
                .max_element()
                .max((x.scale - y.scale).abs().max_element())
                .max(angle)
        })
        .fold(0.0, f32::max)
}

/// A small deterministic generator (no shared state between tests).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn linear_space_weights_are_exact_at_points_and_linear_between() {
    let s = space(
        SpaceKind::Linear { param: 0 },
        &[
            (0, Vec2::new(0.0, 0.0)),
            (1, Vec2::new(1.4, 0.0)),
            (2, Vec2::new(3.5, 0.0)),
        ],
    );
    let w = SpaceWeights::new(&s, "test").unwrap();
    for (i, x) in [0.0f32, 1.4, 3.5].into_iter().enumerate() {
        let got = w.weights(Vec2::new(x, 0.0));
        assert_eq!(
            (got.n, got.point[0] as usize, got.weight[0]),
            (1, i, 1.0),
            "at {x}"
        );
    }
    // Outside: clamped to the end points.
    assert_eq!(w.weights(Vec2::new(-3.0, 0.0)).of(0), 1.0);
    assert_eq!(w.weights(Vec2::new(9.0, 0.0)).of(2), 1.0);
    for k in 1..100 {
        let x = 3.5 * k as f64 / 100.0;
        let got = w.weights(Vec2::new(x as f32, 0.0));
        let (i, a, b) = if x < 1.4 {
            (0, 0.0, 1.4)
        } else {
            (1, 1.4, 3.5)
        };
        let s = (x - a) / (b - a);
        assert!((got.of(i) as f64 - (1.0 - s)).abs() < 1e-5, "x = {x}");
        assert!((got.of(i + 1) as f64 - s).abs() < 1e-5, "x = {x}");
        let sum: f32 = got.iter().map(|e| e.1).sum();
        assert!((sum - 1.0).abs() < 1e-6 && got.iter().all(|e| e.1 > 0.0));
    }
}

/// Barycentric coordinates of `p` in triangle `t` by Cramer's rule, in f64.
fn cramer(a: DVec2, b: DVec2, c: DVec2, p: DVec2) -> [f64; 3] {
    // p = a + v (b - a) + w (c - a)
    let (e1, e2, d) = (b - a, c - a, p - a);
    let det = e1.x * e2.y - e2.x * e1.y;
    let v = (d.x * e2.y - e2.x * d.y) / det;
    let w = (e1.x * d.y - d.x * e1.y) / det;
    [1.0 - v - w, v, w]
}

#[test]
fn triangulated_weights_are_barycentric_and_delaunay() {
    let mut rng = Lcg(7);
    for case in 0..20 {
        let n = 4 + case % 9;
        let pts: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.next() as f32 * 4.0 - 2.0, rng.next() as f32 * 4.0))
            .collect();
        let tris = delaunay(&pts).unwrap();
        let d: Vec<DVec2> = pts.iter().map(|p| p.as_dvec2()).collect();
        // Delaunay: no point strictly inside a triangle's circumcircle.
        for t in &tris {
            let [a, b, c] = t.map(|i| d[i as usize]);
            let (bb, cc) = (b - a, c - a);
            let den = 2.0 * (bb.x * cc.y - bb.y * cc.x);
            let ux = (cc.y * bb.length_squared() - bb.y * cc.length_squared()) / den;
            let uy = (bb.x * cc.length_squared() - cc.x * bb.length_squared()) / den;
            let centre = a + DVec2::new(ux, uy);
            let r = (a - centre).length();
            for (i, p) in d.iter().enumerate() {
                assert!(
                    (*p - centre).length() > r * (1.0 - 1e-9),
                    "case {case}: point {i} inside {t:?}"
                );
            }
        }
        // The triangles tile the convex hull: their areas sum to its area.
        let area: f64 = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| d[i as usize]);
                0.5 * (b - a).perp_dot(c - a)
            })
            .sum();
        assert!(
            (area - hull_area(&d)).abs() < 1e-9 * hull_area(&d).max(1.0),
            "case {case}"
        );
        let s = space(
            SpaceKind::Triangles {
                params: [0, 1],
                triangles: tris.clone(),
            },
            &pts.iter()
                .enumerate()
                .map(|(i, &p)| (i, p))
                .collect::<Vec<_>>(),
        );
        let w = SpaceWeights::new(&s, "test").unwrap();
        for (i, p) in pts.iter().enumerate() {
            let got = w.weights(*p);
            assert_eq!(
                (got.n, got.point[0] as usize, got.weight[0]),
                (1, i, 1.0),
                "case {case}: at point {i}"
            );
        }
        for _ in 0..200 {
            let p = DVec2::new(rng.next() * 6.0 - 3.0, rng.next() * 6.0 - 1.0);
            let got = w.weights(p.as_vec2());
            let sum: f32 = got.iter().map(|e| e.1).sum();
            assert!(
                (sum - 1.0).abs() < 1e-5 && got.iter().all(|e| e.1 > 0.0),
                "case {case}"
            );
            // Inside a triangle: its barycentric coordinates.
            if let Some((t, bc)) = tris.iter().find_map(|t| {
                let [a, b, c] = t.map(|i| d[i as usize]);
                let bc = cramer(a, b, c, p);
                bc.iter().all(|x| *x > 1e-4).then_some((t, bc))
            }) {
                for k in 0..3 {
                    let got_k = got.of(t[k] as usize) as f64;
                    assert!(
                        (got_k - bc[k]).abs() < 1e-4,
                        "case {case}: {p} in {t:?}: {got_k} vs {}",
                        bc[k]
                    );
                }
            }
        }
    }
}

/// Area of the convex hull (Andrew's monotone chain).
fn hull_area(p: &[DVec2]) -> f64 {
    let mut pts = p.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut hull: Vec<DVec2> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && (hull[hull.len() - 1] - hull[hull.len() - 2]).perp_dot(q - hull[hull.len() - 2])
                    <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    let n = hull.len();
    (0..n)
        .map(|i| hull[i].perp_dot(hull[(i + 1) % n]))
        .sum::<f64>()
        * 0.5
}

#[test]
fn directional_weights_never_mix_opposite_directions() {
    // Centre, forward and back at two radii, left and right.
    let pts = [
        Vec2::ZERO,
        Vec2::new(0.0, 1.5),
        Vec2::new(0.0, 4.0),
        Vec2::new(0.0, -1.5),
        Vec2::new(-1.5, 0.0),
        Vec2::new(1.5, 0.0),
    ];
    let s = space(
        SpaceKind::Directional { params: [0, 1] },
        &pts.iter()
            .enumerate()
            .map(|(i, &p)| (i, p))
            .collect::<Vec<_>>(),
    );
    let w = SpaceWeights::new(&s, "test").unwrap();
    for (i, p) in pts.iter().enumerate() {
        let got = w.weights(*p);
        assert_eq!((got.n, got.point[0] as usize), (1, i), "at point {i}");
    }
    let forward = |g: &space::Weights| g.of(1) + g.of(2);
    for k in 0..360 {
        let a = (k as f32).to_radians();
        for r in [0.3f32, 1.0, 1.5, 2.5, 6.0] {
            let g = w.weights(Vec2::new(a.cos(), a.sin()) * r);
            let sum: f32 = g.iter().map(|e| e.1).sum();
            assert!((sum - 1.0).abs() < 1e-5 && g.iter().all(|e| e.1 > 0.0));
            assert!(
                !(forward(&g) > 0.0 && g.of(3) > 0.0),
                "forward and back mixed at {k}°, r {r}"
            );
            assert!(
                !(g.of(4) > 0.0 && g.of(5) > 0.0),
                "left and right mixed at {k}°, r {r}"
            );
        }
    }
    // Between forward and right at radius 1.5 and 45°: half each (linear in angle).
    let g = w.weights(Vec2::new(1.0, 1.0).normalize() * 1.5);
    assert!(
        (g.of(1) - 0.5).abs() < 1e-5 && (g.of(5) - 0.5).abs() < 1e-5,
        "{g:?}"
    );
    // Forward at radius 2.75: halfway from walk (1.5) to run (4).
    let g = w.weights(Vec2::new(0.0, 2.75));
    assert!(
        (g.of(1) - 0.5).abs() < 1e-5 && (g.of(2) - 0.5).abs() < 1e-5,
        "{g:?}"
    );
}

/// A graph with a 2D space of idle, walk, run and the strafes (the demo's own layout).
fn locomotion(model: &Model) -> GraphParts {
    let pts = [
        (clip(model, "idle"), Vec2::new(0.0, 0.0)),
        (clip(model, "walk"), Vec2::new(0.0, 1.4)),
        (clip(model, "run"), Vec2::new(0.0, 3.5)),
        (clip(model, "strafe_r"), Vec2::new(-1.2, 0.0)),
        (clip(model, "strafe_l"), Vec2::new(1.2, 0.0)),
    ];
    let at: Vec<Vec2> = pts.iter().map(|p| p.1).collect();
    let tris = delaunay(&at).unwrap();
    let move_state = State {
        name: "move".into(),
        motion: Motion::Space(space(
            SpaceKind::Triangles {
                params: [1, 0],
                triangles: tris,
            },
            &pts,
        )),
        speed: 1.0,
        looping: true,
    };
    one_layer(
        vec![
            param("speed", ParamKind::Float),
            param("strafe", ParamKind::Float),
        ],
        vec![move_state],
        vec![],
    )
}

#[test]
fn at_a_sample_point_the_pose_is_that_clip() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let graph = Graph::new(locomotion(&model), &rig).unwrap();
    let mut inst = GraphInstance::new(&graph, &rig);
    inst.set_float(&graph, "speed", 1.4).unwrap();
    let walk = &model.clips[clip(&model, "walk")];
    let mut out = model.skeleton.rest.clone();
    let dt = 1.0 / 60.0;
    for k in 1..=90 {
        inst.update(&graph, &rig, dt, &mut out).unwrap();
        // Walk is 1 s long: at its own point it plays at its own rate.
        let t = (k as f64 * dt as f64).rem_euclid(1.0) as f32;
        let want = pose_at(walk, &model.skeleton.rest, t);
        assert!(
            pose_diff(&out, &want) < 2e-4,
            "frame {k}: {}",
            pose_diff(&out, &want)
        );
        assert_eq!(inst.blend_weights(0).n, 1);
    }
}

#[test]
fn blended_clips_share_one_phase_at_the_blended_rate() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let graph = Graph::new(locomotion(&model), &rig).unwrap();
    let mut inst = GraphInstance::new(&graph, &rig);
    // Halfway between walk (1 s) and run (0.7 s): the cycle lasts 0.85 s.
    inst.set_float(&graph, "speed", 2.45).unwrap();
    let mut out = model.skeleton.rest.clone();
    let dt = 1.0 / 60.0f32;
    inst.update(&graph, &rig, dt, &mut out).unwrap();
    let w = inst.blend_weights(0);
    let (walk, run) = (clip(&model, "walk"), clip(&model, "run"));
    assert!(
        (w.of(1) - 0.5).abs() < 1e-5 && (w.of(2) - 0.5).abs() < 1e-5,
        "{w:?}"
    );
    for k in 2..=120 {
        inst.update(&graph, &rig, dt, &mut out).unwrap();
        let phase = (k as f64 * dt as f64 / 0.85).rem_euclid(1.0);
        let got = inst.active_states(0).next().unwrap().2 as f64;
        let d = (got - phase).abs();
        assert!(d.min(1.0 - d) < 1e-5, "frame {k}: phase {got} vs {phase}");
        // The pose: both clips at that phase, blended half and half (rest fills nothing).
        let a = pose_at(
            &model.clips[walk],
            &model.skeleton.rest,
            (phase * 1.0) as f32,
        );
        let b = pose_at(
            &model.clips[run],
            &model.skeleton.rest,
            (phase * 0.7) as f32,
        );
        for ((o, x), y) in out.iter().zip(&a).zip(&b) {
            let t = (x.translation + y.translation) * 0.5;
            assert!((o.translation - t).abs().max_element() < 1e-4, "frame {k}");
        }
    }
}

/// Height of `bone` in model space.
fn height(model: &Model, locals: &[Transform], bone: usize) -> f64 {
    to_root(&model.skeleton.parents, locals)[bone].w_axis.y
}

/// The normalised phase (0..1, steps of 1/n) where `bone` is lowest over one cycle.
fn foot_down(model: &Model, sample: impl Fn(f64) -> Vec<Transform>, bone: usize, n: usize) -> f64 {
    (0..n)
        .map(|i| i as f64 / n as f64)
        .min_by(|a, b| {
            height(model, &sample(*a), bone).total_cmp(&height(model, &sample(*b), bone))
        })
        .unwrap()
}

#[test]
fn a_walk_run_blend_keeps_the_feet_in_phase() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let graph = Graph::new(locomotion(&model), &rig).unwrap();
    let rest = &model.skeleton.rest;
    let (walk, run) = (
        &model.clips[clip(&model, "walk")],
        &model.clips[clip(&model, "run")],
    );
    let frame = 1.0 / 120.0f32;
    for foot in ["foot_l", "foot_r"] {
        let b = model.skeleton.find(foot).unwrap();
        let n = 240;
        let walk_down = foot_down(&model, |x| pose_at(walk, rest, (x * 1.0) as f32), b, n);
        let run_down = foot_down(&model, |x| pose_at(run, rest, (x * 0.7) as f32), b, n);
        // The blend played through the graph: its lowest frame over a cycle.
        let mut inst = GraphInstance::new(&graph, &rig);
        inst.set_float(&graph, "speed", 2.45).unwrap();
        let mut out = rest.clone();
        let mut frames = Vec::new();
        for _ in 0..((0.85 / frame) as usize + 2) {
            inst.update(&graph, &rig, frame, &mut out).unwrap();
            frames.push((
                inst.active_states(0).next().unwrap().2 as f64,
                height(&model, &out, b),
            ));
        }
        let blend_down = frames.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap().0;
        // One frame of the blend is frame / 0.85 of a cycle.
        let one = frame as f64 / 0.85 + 1.0 / n as f64;
        let near = |a: f64, b: f64| {
            let d = (a - b).abs();
            d.min(1.0 - d)
        };
        let (lo, hi) = (walk_down.min(run_down), walk_down.max(run_down));
        let inside = near(blend_down, lo).min(near(blend_down, hi)) <= one
            || (lo <= blend_down && blend_down <= hi);
        assert!(
            inside,
            "{foot}: blend down at {blend_down}, walk {walk_down}, run {run_down}"
        );
        assert!(
            near(walk_down, run_down) < 0.05,
            "{foot}: the clips' contacts differ"
        );
    }
}

/// States: walk (loops), wave (once, 2 s), idle (loops). Transitions (tried by priority):
/// walk → wave on trigger `hi`; walk → idle when speed > 1 (priority 5);
/// idle → walk when speed < 1; wave → walk at exit time 1.
fn timeline_graph(model: &Model) -> GraphParts {
    let states = vec![
        clip_state("walk", clip(model, "walk"), true),
        clip_state("wave", clip(model, "wave"), false),
        clip_state("idle", clip(model, "idle"), true),
    ];
    let speed = |op, value| Condition::Compare {
        param: 0,
        op,
        value,
    };
    let mut to_idle = transition(Source::State(0), 2, vec![speed(Compare::Greater, 1.0)]);
    to_idle.priority = 5;
    let mut back = transition(Source::State(1), 0, vec![]);
    back.exit_time = Some(1.0);
    one_layer(
        vec![
            param("speed", ParamKind::Float),
            param("hi", ParamKind::Trigger),
        ],
        states,
        vec![
            transition(Source::State(0), 1, vec![Condition::Trigger { param: 1 }]),
            to_idle,
            transition(Source::State(2), 0, vec![speed(Compare::Less, 1.0)]),
            back,
        ],
    )
}

#[test]
fn transitions_follow_priorities_triggers_and_exit_times() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let g = Graph::new(timeline_graph(&model), &rig).unwrap();
    // Sorted by priority: the idle transition is tried first.
    assert_eq!(g.layers()[0].transitions[0].to, 2);
    let mut inst = GraphInstance::new(&g, &rig);
    let mut out = model.skeleton.rest.clone();
    let dt = 0.125f32;
    let step = |inst: &mut GraphInstance, out: &mut Vec<Transform>| {
        inst.update(&g, &rig, dt, out).unwrap();
        inst.current_state(0)
    };
    assert_eq!(step(&mut inst, &mut out), 0);
    // Both hold: the higher priority wins, and the trigger it does not test stays set.
    inst.set_float(&g, "speed", 2.0).unwrap();
    inst.trigger(&g, "hi").unwrap();
    assert_eq!(step(&mut inst, &mut out), 2);
    assert_eq!(inst.values()[1], 1.0, "the trigger was not consumed");
    inst.set_float(&g, "speed", 0.0).unwrap();
    assert_eq!(step(&mut inst, &mut out), 0, "idle -> walk when speed < 1");
    // Now walk -> wave takes the trigger, once.
    assert_eq!(step(&mut inst, &mut out), 1);
    assert_eq!(inst.values()[1], 0.0, "the trigger was consumed");
    let entered = inst
        .events()
        .iter()
        .any(|e| e.kind == GraphEventKind::StateEntered { state: 1 });
    assert!(entered, "{:?}", inst.events());
    // The wave (2 s, once) reaches exit time 1 after 2 s, 16 updates: its entering update
    // played the first, 14 more stay in it and the 16th goes back.
    for k in 0..14 {
        assert_eq!(
            step(&mut inst, &mut out),
            1,
            "update {k} after entering the wave"
        );
    }
    assert_eq!(step(&mut inst, &mut out), 0);
    // The trigger was consumed: walk stays walk.
    assert_eq!(step(&mut inst, &mut out), 0);
}

#[test]
fn a_running_transition_is_interrupted_only_when_it_allows_it() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    for interruptible in [false, true] {
        let mut parts = timeline_graph(&model);
        for t in &mut parts.layers[0].transitions {
            t.duration = 1.0;
            t.interruptible = interruptible;
        }
        let g = Graph::new(parts, &rig).unwrap();
        let mut inst = GraphInstance::new(&g, &rig);
        let mut out = model.skeleton.rest.clone();
        let dt = 0.125;
        inst.set_float(&g, "speed", 2.0).unwrap();
        inst.update(&g, &rig, dt, &mut out).unwrap();
        assert_eq!(inst.current_state(0), 2);
        assert_eq!(inst.transition(0).map(|t| t.progress()), Some(0.125));
        // idle -> walk holds now, while walk -> idle still blends.
        inst.set_float(&g, "speed", 0.0).unwrap();
        inst.update(&g, &rig, dt, &mut out).unwrap();
        let expect = if interruptible { 0 } else { 2 };
        assert_eq!(
            inst.current_state(0),
            expect,
            "interruptible: {interruptible}"
        );
        if interruptible {
            // Three states blend: walk fading out, idle fading out, walk fading in.
            let weights: Vec<f32> = inst.active_states(0).map(|s| s.1).collect();
            assert_eq!(weights.len(), 3, "{weights:?}");
        } else {
            // The blend ends at its 8th update, and the held condition is taken then.
            for _ in 0..5 {
                inst.update(&g, &rig, dt, &mut out).unwrap();
            }
            assert_eq!(inst.current_state(0), 2);
            inst.update(&g, &rig, dt, &mut out).unwrap();
            assert_eq!(inst.current_state(0), 0);
        }
    }
}

#[test]
fn decays_start_at_the_offset_and_its_rate_and_end_at_rest_without_overshoot() {
    let mut rng = Lcg(11);
    for _ in 0..500 {
        let x0 = (rng.next() * 2.0 + 1e-3) as f32;
        let v0 = ((rng.next() - 0.5) * 20.0) as f32;
        let blend = (rng.next() * 0.5 + 0.05) as f32;
        let d = Decay::new(x0, v0, blend);
        assert!((d.at(0.0) - x0).abs() < 1e-5 * x0.max(1.0));
        let h = 1e-3 * d.end();
        let rate = (d.at(h) - d.at(0.0)) / h;
        assert!(
            (rate - v0).abs() < 0.02 * (v0.abs() + x0 / d.end()),
            "rate {rate} vs {v0}"
        );
        assert!(d.end() <= blend + 1e-6);
        assert_eq!(d.at(d.end()), 0.0);
        assert_eq!(d.at(blend + 1.0), 0.0);
        // Never past the target; never beyond what the initial rate can carry it to.
        let bound = x0 + v0.max(0.0) * blend;
        for k in 0..=200 {
            let x = d.at(d.end() * k as f32 / 200.0);
            assert!(
                x >= -1e-4 * x0 && x <= bound * 1.0001,
                "x({k}) = {x}, x0 {x0}, v0 {v0}"
            );
        }
        // Smooth arrival: the rate near the end is small.
        let e = d.end();
        let late = (d.at(e) - d.at(e * 0.999)) / (e * 0.001);
        assert!(late.abs() < 0.05 * (v0.abs() + x0 / e));
    }
}

/// walk → run, inertialized over `blend` seconds on trigger `go`.
fn inertial_graph(model: &Model, blend: f32) -> GraphParts {
    let mut t = transition(Source::State(0), 1, vec![Condition::Trigger { param: 0 }]);
    t.blend = TransitionBlend::Inertialize;
    t.duration = blend;
    one_layer(
        vec![param("go", ParamKind::Trigger)],
        vec![
            clip_state("walk", clip(model, "walk"), true),
            clip_state("run", clip(model, "run"), true),
        ],
        vec![t],
    )
}

/// Plays the walk for `n` steps of `dt`, switches to the run (inertialized over 0.3 s) and
/// returns the instance, the last two outputs before the switch, the output at it, and the
/// walk's own pose one step after the last.
fn switch(
    model: &Model,
    rig: &Rig,
    g: &Graph,
    dt: f32,
    n: usize,
) -> (GraphInstance, [Vec<Transform>; 3], Vec<Transform>) {
    let rest = &model.skeleton.rest;
    let walk = &model.clips[clip(model, "walk")];
    let mut inst = GraphInstance::new(g, rig);
    let mut out = rest.clone();
    let mut before = rest.clone();
    for _ in 0..n {
        before.clone_from(&out);
        inst.update(g, rig, dt, &mut out).unwrap();
    }
    let last = out.clone();
    inst.trigger(g, "go").unwrap();
    inst.update(g, rig, dt, &mut out).unwrap();
    assert_eq!(inst.current_state(0), 1);
    assert_eq!(
        inst.active_states(0).count(),
        1,
        "only the incoming state plays"
    );
    let walk_next = pose_at(walk, rest, (n + 1) as f32 * dt);
    (inst, [before, last, out], walk_next)
}

/// Largest difference between the velocities (translation, and rotation as rotation
/// vectors per second) of the steps `a → b` and `c → d`, each `dt` long.
fn velocity_diff(
    a: &[Transform],
    b: &[Transform],
    c: &[Transform],
    d: &[Transform],
    dt: f32,
) -> f32 {
    (0..a.len())
        .map(|j| {
            let v1 = (b[j].translation - a[j].translation) / dt;
            let v2 = (d[j].translation - c[j].translation) / dt;
            let w1 = (b[j].rotation * a[j].rotation.conjugate()).to_scaled_axis() / dt;
            let w2 = (d[j].rotation * c[j].rotation.conjugate()).to_scaled_axis() / dt;
            (v1 - v2).length().max((w1 - w2).length())
        })
        .fold(0.0, f32::max)
}

#[test]
fn inertialization_is_continuous_at_the_switch_and_exact_after_it() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    // Synced: the run starts at the walk's phase, between two of its keys (the clips are
    // linear between keys at 30 Hz, so their velocities jump at keys).
    let mut parts = inertial_graph(&model, 0.3);
    parts.layers[0].transitions[0].sync = true;
    let g = Graph::new(parts, &rig).unwrap();
    let rest = &model.skeleton.rest;
    let (walk, run) = (
        &model.clips[clip(&model, "walk")],
        &model.clips[clip(&model, "run")],
    );
    // At the switch the output continues the walk: its gap to the walk's own next frame
    // shrinks with the square of the step (position and velocity continuous), while a cut
    // would jump by the whole walk-to-run difference. The switch is at 0.45 s into the
    // walk, where the walk itself is smooth (its knees and feet have kinks at 0.25 and
    // 0.36 s).
    let mut seams = Vec::new();
    let mut rates = Vec::new();
    for (dt, n) in [(1.0 / 240.0f32, 108), (1.0 / 960.0, 432)] {
        let (_, [_, last, out], walk_next) = switch(&model, &rig, &g, dt, n);
        let cut = pose_diff(
            &walk_next,
            &pose_at(run, rest, 0.7 * (n as f32 * dt) + dt * 0.7),
        );
        let seam = pose_diff(&out, &walk_next);
        assert!(
            cut > 0.5 && seam < 0.02 * cut,
            "dt {dt}: seam {seam}, a cut {cut}"
        );
        let walk_last = pose_at(walk, rest, n as f32 * dt);
        rates.push(velocity_diff(&last, &out, &walk_last, &walk_next, dt));
        seams.push(seam);
    }
    assert!(
        seams[0] / seams[1] > 8.0,
        "the seam shrinks as dt²: {seams:?}"
    );
    assert!(
        rates[0] / rates[1] > 2.5,
        "the velocity gap shrinks as dt: {rates:?}"
    );
    // After the blend time: the run exactly (its f64 samples), at its own rate.
    let dt = 1.0 / 240.0f32;
    let (mut inst, _, _) = switch(&model, &rig, &g, dt, 108);
    let mut out = rest.clone();
    let mut k = 1;
    while (k as f32) * dt < 0.3 + dt {
        inst.update(&g, &rig, dt, &mut out).unwrap();
        k += 1;
    }
    for extra in 0..30 {
        let t = (0.45 * 0.7 + (k + extra) as f64 * dt as f64).rem_euclid(0.7) as f32;
        let want = pose_at(run, rest, t);
        assert!(
            pose_diff(&out, &want) < 2e-4,
            "{extra} frames after the blend: {}",
            pose_diff(&out, &want)
        );
        inst.update(&g, &rig, dt, &mut out).unwrap();
    }
}

#[test]
fn a_cross_fade_blends_both_states_by_the_ramp() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let mut parts = inertial_graph(&model, 0.5);
    parts.layers[0].transitions[0].blend = TransitionBlend::CrossFade(Ramp::Linear);
    let g = Graph::new(parts, &rig).unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    let mut out = model.skeleton.rest.clone();
    let dt = 0.0625;
    inst.update(&g, &rig, dt, &mut out).unwrap();
    inst.trigger(&g, "go").unwrap();
    for k in 1..=10 {
        inst.update(&g, &rig, dt, &mut out).unwrap();
        let x = (k as f32 * dt / 0.5).min(1.0);
        let w: Vec<(usize, f32)> = inst.active_states(0).map(|s| (s.0, s.1)).collect();
        if x < 1.0 {
            assert_eq!(w.len(), 2, "step {k}: {w:?}");
            assert!(
                (w[0].1 - (1.0 - x)).abs() < 1e-5 && (w[1].1 - x).abs() < 1e-5,
                "step {k}: {w:?}"
            );
        } else {
            assert_eq!(w, [(1, 1.0)], "step {k}");
        }
    }
}

#[test]
fn markers_of_blended_clips_are_reported_with_their_weight() {
    let model = demo::build();
    let mut rig = Rig::build(&model).unwrap();
    let walk = clip(&model, "walk");
    rig.set_markers(
        walk,
        vec![sinew::sample::Marker {
            name: "step".into(),
            time: 0.41,
        }],
    )
    .unwrap();
    let g = Graph::new(locomotion(&model), &rig).unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    inst.set_float(&g, "speed", 0.7).unwrap();
    let mut out = model.skeleton.rest.clone();
    let mut seen = Vec::new();
    // Idle (2 s) and walk (1 s) half and half: a 1.5 s cycle; the walk's 0.41 s marker is
    // at phase 0.41, 0.615 s in (update 62), then each 1.5 s.
    for k in 1..=300 {
        inst.update(&g, &rig, 0.01, &mut out).unwrap();
        for e in inst.events() {
            if let GraphEventKind::Marker {
                animation, marker, ..
            } = e.kind
            {
                assert_eq!((animation, marker), (walk, 0));
                assert!((e.weight - 0.5).abs() < 1e-5);
                seen.push(k);
            }
        }
    }
    assert_eq!(seen, [62, 212], "marker updates");
}

#[test]
fn root_motion_goes_through_the_graph() {
    // The walk moved 1.2 forward per loop: at its point the graph moves the same.
    let mut model = demo::build();
    let walk = clip(&model, "walk");
    let track = &mut model.clips[walk].tracks[0].translation;
    let n = track.times.len();
    for (i, v) in track.values.iter_mut().enumerate() {
        v.z += 1.2 * i as f32 / (n - 1) as f32;
    }
    let rig = Rig::build(&model).unwrap();
    let g = Graph::new(locomotion(&model), &rig).unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    inst.root_motion = Some(sinew::root_motion::RootMotion::new(0));
    inst.set_float(&g, "speed", 1.4).unwrap();
    let mut out = model.skeleton.rest.clone();
    for _ in 0..250 {
        inst.update(&g, &rig, 0.01, &mut out).unwrap();
    }
    let moved = inst.world.translation;
    assert!(
        (moved - Vec3::new(0.0, 0.0, 3.0)).length() < 1e-3,
        "{moved}"
    );
    // The hips stay in place.
    assert!((out[0].translation.z - model.skeleton.rest[0].translation.z).abs() < 0.01 + 1e-3);
}

#[test]
fn graph_parts_that_do_not_fit_the_rig_are_refused() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let ok = timeline_graph(&model);
    type Change = Box<dyn Fn(&mut GraphParts)>;
    let cases: Vec<(&str, Change)> = vec![
        (
            "animation",
            Box::new(|p| p.layers[0].states[0].motion = Motion::Clip { animation: 99 }),
        ),
        ("entry", Box::new(|p| p.layers[0].entry = 7)),
        (
            "destination",
            Box::new(|p| p.layers[0].transitions[0].to = 3),
        ),
        (
            "parameter",
            Box::new(|p| {
                p.layers[0].transitions[0].conditions = vec![Condition::Trigger { param: 0 }]
            }),
        ),
        (
            "duration",
            Box::new(|p| p.layers[0].transitions[0].duration = f32::NAN),
        ),
        (
            "additive",
            Box::new(|p| p.layers[0].mode = LayerMode::Additive),
        ),
        (
            "mask",
            Box::new(|p| p.layers[0].mask = Some(vec![1.0; 3].into())),
        ),
        ("params", Box::new(|p| p.params[1].name = "speed".into())),
    ];
    for (what, change) in cases {
        let mut p = ok.clone();
        change(&mut p);
        assert!(Graph::new(p, &rig).is_err(), "{what} accepted");
    }
    assert!(Graph::new(ok, &rig).is_ok());
}

#[test]
fn a_synced_cross_fade_keeps_both_states_at_one_phase() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let mut parts = inertial_graph(&model, 0.5);
    let t = &mut parts.layers[0].transitions[0];
    t.blend = TransitionBlend::CrossFade(Ramp::Smooth);
    t.sync = true;
    let g = Graph::new(parts, &rig).unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    let mut out = model.skeleton.rest.clone();
    let dt = 1.0 / 60.0;
    for _ in 0..20 {
        inst.update(&g, &rig, dt, &mut out).unwrap();
    }
    let walk_phase = inst.active_states(0).next().unwrap().2;
    inst.trigger(&g, "go").unwrap();
    inst.update(&g, &rig, dt, &mut out).unwrap();
    let mut last = walk_phase;
    for k in 0..25 {
        let s: Vec<(usize, f32, f32)> = inst.active_states(0).collect();
        assert_eq!(s.len(), 2, "step {k}");
        assert!((s[0].2 - s[1].2).abs() < 1e-6, "step {k}: phases {s:?}");
        // The shared cycle is between the walk's 1 s and the run's 0.7 s.
        let step = (s[0].2 - last).rem_euclid(1.0);
        assert!(
            step > dt * 0.99 && step < dt / 0.7 * 1.01,
            "step {k}: {step}"
        );
        last = s[0].2;
        inst.update(&g, &rig, dt, &mut out).unwrap();
    }
}

#[test]
fn directions_half_a_turn_apart_are_not_blended() {
    // Forward, left and right, no back: straight back is the nearer side alone, never half
    // of each side.
    let pts = [
        Vec2::new(0.0, 1.0),
        Vec2::new(-1.0, 0.0),
        Vec2::new(1.0, 0.0),
    ];
    let s = space(
        SpaceKind::Directional { params: [0, 1] },
        &pts.iter()
            .enumerate()
            .map(|(i, &p)| (i, p))
            .collect::<Vec<_>>(),
    );
    let w = SpaceWeights::new(&s, "test").unwrap();
    for k in 181..360 {
        let a = (k as f32).to_radians();
        let g = w.weights(Vec2::new(a.cos(), a.sin()));
        assert!(
            !(g.of(1) > 0.0 && g.of(2) > 0.0),
            "left and right mixed at {k}°: {g:?}"
        );
    }
    assert_eq!(w.weights(Vec2::new(-0.2, -1.0)).of(1), 1.0);
}

#[test]
fn tiny_fast_closing_offsets_stay_finite() {
    for (x0, v0) in [(2e-9, -100.0), (1.5e-9, -1e4), (1e-3, -1e9)] {
        let d = Decay::new(x0, v0, 0.3);
        for t in [0.0, 1e-9, 1e-3, 0.5] {
            assert!(d.at(t).is_finite(), "x0 {x0}, v0 {v0}, t {t}");
        }
    }
}

#[test]
fn sampling_again_without_advancing_reports_nothing_twice() {
    let model = demo::build();
    let mut rig = Rig::build(&model).unwrap();
    let walk = clip(&model, "walk");
    rig.set_markers(
        walk,
        vec![sinew::sample::Marker {
            name: "step".into(),
            time: 0.41,
        }],
    )
    .unwrap();
    let g = Graph::new(locomotion(&model), &rig).unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    inst.root_motion = Some(sinew::root_motion::RootMotion::new(0));
    inst.set_float(&g, "speed", 1.4).unwrap();
    let mut out = model.skeleton.rest.clone();
    let mut markers = 0;
    for _ in 0..100 {
        inst.advance(&g, &rig, 0.01).unwrap();
        inst.sample(&g, &rig, &mut out).unwrap();
        let first = out.clone();
        let world = inst.world;
        markers += inst
            .events()
            .iter()
            .filter(|e| matches!(e.kind, GraphEventKind::Marker { .. }))
            .count();
        // A second sample: the same pose, no second step of root motion or markers.
        inst.sample(&g, &rig, &mut out).unwrap();
        assert_eq!(out, first);
        assert_eq!(inst.world, world);
    }
    assert_eq!(markers, 1, "the 0.41 s marker, passed once in 1 s");
}

#[test]
fn an_instance_refuses_another_graph_of_the_same_shape() {
    let model = demo::build();
    let rig = Rig::build(&model).unwrap();
    let (a, b) = (
        Graph::new(locomotion(&model), &rig).unwrap(),
        Graph::new(locomotion(&model), &rig).unwrap(),
    );
    let mut inst = GraphInstance::new(&a, &rig);
    let mut out = model.skeleton.rest.clone();
    assert!(
        inst.update(&a.clone(), &rig, 0.1, &mut out).is_ok(),
        "a clone is the same graph"
    );
    assert!(matches!(
        inst.update(&b, &rig, 0.1, &mut out),
        Err(sinew::JobError::WrongRig { .. })
    ));
}

#[test]
fn a_state_played_once_without_length_ends_at_once() {
    // A one-key pose (no length) played once: its exit time 1 is reached at the first step.
    let mut model = demo::build();
    let mut pose = model.clips[clip(&model, "walk")].clone();
    pose.name = "pose".into();
    for t in &mut pose.tracks {
        for ch in [
            &mut t.translation.times,
            &mut t.rotation.times,
            &mut t.scale.times,
        ] {
            ch.truncate(1);
        }
        t.translation.values.truncate(1);
        t.rotation.values.truncate(1);
        t.scale.values.truncate(1);
    }
    model.clips.push(pose);
    let rig = Rig::build(&model).unwrap();
    let mut back = transition(Source::State(0), 1, vec![]);
    back.exit_time = Some(1.0);
    let parts = one_layer(
        vec![],
        vec![
            clip_state("pose", model.clips.len() - 1, false),
            clip_state("walk", clip(&model, "walk"), true),
        ],
        vec![back],
    );
    let g = Graph::new(parts, &rig).unwrap();
    let mut inst = GraphInstance::new(&g, &rig);
    let mut out = model.skeleton.rest.clone();
    inst.update(&g, &rig, 0.1, &mut out).unwrap();
    assert_eq!(inst.current_state(0), 1);
}
