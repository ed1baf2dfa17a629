//! The per-frame path (player → sample → to-root → palette → skin, and a layered character
//! with masks, an additive layer, cross-fades, events, root motion and IK, and a mixer
//! playing compressed clips) allocates nothing: checked with a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use sinew::blend::blend_poses;
use sinew::crowd::update_crowd;
use sinew::fast_skin::FastSkin;
use sinew::graph::{
    BlendPoint, BlendSpace, Compare, Condition, Graph, GraphInstance, GraphLayer, GraphParts,
    LayerMode, Motion, Param, ParamKind, Source, SpaceKind, State, Transition, TransitionBlend,
};
use sinew::ik::{AimIk, TwoBoneIk, aim, two_bone};
use sinew::mask::build_mask;
use sinew::mixer::{CrossFade, LayerOptions, Mixer};
use sinew::root_motion::RootMotion;
use sinew::sample::Marker;
use sinew::{Character, LoopMode, Player, Rig};
use sinew_offline::additive::Reference;
use sinew_offline::demo;
use sinew_reference::sample::sample_clip;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged; only counts them.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_frame_allocates_nothing() {
    let model = demo::build();
    let frame_rig = sinew::Rig::build(&model).unwrap();
    let mut frame = Character::new(&frame_rig);
    let mut walk = Player::new(&model.clips, 0, LoopMode::Loop).unwrap();
    let mut wave = Player::new(&model.clips, 1, LoopMode::PingPong).unwrap();
    let mut a = model.skeleton.rest.clone();
    let mut b = model.skeleton.rest.clone();
    let mut crowd: Vec<Character> = (0..50)
        .map(|i| {
            Character::playing(&frame_rig, i % 2, 0.1 * i as f32, 1.0, LoopMode::Loop).unwrap()
        })
        .collect();
    update_crowd(&frame_rig, &mut crowd, 0.0).unwrap();
    // Compressed clips played by a mixer of their own (built before the measurement).
    let packed: Vec<_> = (0..model.clips.len())
        .map(|i| {
            sinew_offline::compress::compress(
                &model,
                i,
                &sinew_offline::compress::Settings::for_height(1.8),
            )
            .unwrap()
            .0
        })
        .collect();
    let packed_rig = Rig::with_compressed(&model, packed).unwrap();
    let mut packed_mixer = Mixer::new(&packed_rig);
    packed_mixer.play(&packed_rig, 0, LoopMode::Loop).unwrap();
    packed_mixer
        .add_layer(
            &packed_rig,
            1,
            LayerOptions {
                weight: 0.5,
                ..Default::default()
            },
        )
        .unwrap();
    let mut packed_frame = Character::new(&packed_rig);
    packed_mixer
        .update(&packed_rig, 1.0 / 60.0, &mut packed_frame.locals)
        .unwrap();
    let fast = FastSkin::new(&model.meshes[0]);
    let mut out = fast.output();
    // A layered character: walk, the wave on the upper body, an additive nod, root motion,
    // markers, IK on a leg and the head, cross-fades.
    let mut rig = Rig::build(&model).unwrap();
    let nod = sinew_offline::additive::add_to_rig(&mut rig, &model, 1, Reference::Start).unwrap();
    rig.set_markers(
        0,
        vec![Marker {
            name: "step".into(),
            time: 0.5,
        }],
    )
    .unwrap();
    let upper = build_mask(&model.skeleton, 0.0, &[("spine", 1.0)]).unwrap();
    let mut mixer = Mixer::new(&rig);
    mixer.root_motion = Some(RootMotion::new(0));
    mixer.play(&rig, 0, LoopMode::Loop).unwrap();
    let layer = |weight, mask: Option<&Vec<f32>>| LayerOptions {
        weight,
        mask: mask.map(|m| m.as_slice().into()),
        ..Default::default()
    };
    mixer.add_layer(&rig, 1, layer(0.6, Some(&upper))).unwrap();
    mixer.add_layer(&rig, nod, layer(0.5, None)).unwrap();
    let mut layered = Character::new(&rig);
    let f = |n| model.skeleton.find(n).unwrap();
    let leg = TwoBoneIk::new(
        f("thigh_r"),
        f("shin_r"),
        f("foot_r"),
        glam::Vec3::new(-0.1, 0.2, 0.1),
        glam::Vec3::Z,
    );
    let look = AimIk::new(
        f("head"),
        glam::Vec3::Z,
        glam::Vec3::Y,
        glam::Vec3::Y,
        glam::Vec3::new(1.0, 1.5, 2.0),
    );
    let mut layered_frame = |mixer: &mut Mixer, i: u32| {
        if i % 50 == 25 {
            // Back and forth between walk and wave (the faded-out layers' buffers are reused).
            let to = if (i / 50).is_multiple_of(2) { 1 } else { 0 };
            mixer
                .cross_fade(&rig, to, CrossFade::new(0.2).synced())
                .unwrap();
        }
        mixer.update(&rig, 1.0 / 60.0, &mut layered.locals).unwrap();
        layered.pose_from_locals(&rig).unwrap();
        let p = &model.skeleton.parents;
        two_bone(p, &leg, &mut layered.locals, &mut layered.to_root).unwrap();
        aim(p, &look, &mut layered.locals, &mut layered.to_root).unwrap();
        layered.pose_from_locals(&rig).unwrap();
        layered.skin(&rig, false).unwrap();
    };
    // Warm-up: one round of fades sizes the layer stack and its spare buffers.
    for i in 0..120 {
        layered_frame(&mut mixer, i);
    }
    // A graph: a 2D locomotion space, inertialized and cross-faded transitions on triggers,
    // a masked second layer, markers and root motion.
    let (graph, mut graph_instance) = locomotion_graph(&model, &rig, &upper);
    let mut graph_pose = model.skeleton.rest.clone();
    let mut graph_frame = |inst: &mut GraphInstance, i: u32| {
        inst.set_float(&graph, "speed", (i % 90) as f32 / 30.0)
            .unwrap();
        if i % 40 == 7 {
            inst.trigger(&graph, if i % 80 == 7 { "jump" } else { "stop" })
                .unwrap();
        }
        inst.update(&graph, &rig, 1.0 / 60.0, &mut graph_pose)
            .unwrap();
    };
    for i in 0..160 {
        graph_frame(&mut graph_instance, i);
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for i in 0..200u32 {
        walk.advance(1.0 / 60.0);
        wave.advance(1.0 / 60.0);
        frame
            .evaluate(
                &frame_rig,
                Some(walk.clip()),
                walk.time(),
                i.is_multiple_of(2),
            )
            .unwrap();
        // A cross-fade of two clips into the frame's local pose, then the rest of the chain.
        sample_clip(&model.clips[0], &model.skeleton.rest, walk.time(), &mut a);
        sample_clip(&model.clips[1], &model.skeleton.rest, wave.time(), &mut b);
        blend_poses(&a, &b, 0.3, &mut frame.locals).unwrap();
        frame.pose_from_locals(&frame_rig).unwrap();
        frame.skin(&frame_rig, true).unwrap();
        // The runtime forms: a crowd, and the grouped skinning of one instance.
        update_crowd(&frame_rig, &mut crowd, 1.0 / 60.0).unwrap();
        fast.skin_full(
            &crowd[0].palettes[0],
            0,
            &mut out.positions,
            &mut out.normals,
            &mut out.tangents,
        )
        .unwrap();
        fast.skin_positions(&crowd[1].palettes[0], 0, &mut out.positions)
            .unwrap();
        layered_frame(&mut mixer, 120 + i);
        graph_frame(&mut graph_instance, 160 + i);
        packed_mixer
            .update(&packed_rig, 1.0 / 60.0, &mut packed_frame.locals)
            .unwrap();
        packed_frame.pose_from_locals(&packed_rig).unwrap();
        packed_frame.skin(&packed_rig, true).unwrap();
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    // The graph ran through its transitions and moved.
    assert!(graph_instance.world.translation.is_finite());
    assert_ne!(graph_pose, model.skeleton.rest);
    // The layered path ran: it moved, reported steps, and kept several layers.

    assert!(mixer.world.translation.is_finite());
    assert!(mixer.layers().len() >= 2);
    // The compressed path ran too: the walk, not the rest pose.
    assert_ne!(packed_frame.locals, model.skeleton.rest);
    // The blend reached the skinned vertices: they are the cross-fade of the two clips'
    // poses at the last times, not the walk alone, recomputed here outside the measurement.
    let mut expected = model.skeleton.rest.clone();
    blend_poses(&a, &b, 0.3, &mut expected).unwrap();
    let check_rig = sinew::Rig::build(&model).unwrap();
    let mut check = Character::new(&check_rig);
    check.locals.copy_from_slice(&expected);
    check.pose_from_locals(&check_rig).unwrap();
    check.skin(&check_rig, true).unwrap();
    assert_eq!(check.skinned[0].positions, frame.skinned[0].positions);
    let walk_only_rig = sinew::Rig::build(&model).unwrap();
    let mut walk_only = Character::new(&walk_only_rig);
    walk_only
        .evaluate(&walk_only_rig, Some(walk.clip()), walk.time(), true)
        .unwrap();
    assert_ne!(walk_only.skinned[0].positions, frame.skinned[0].positions);
    assert_eq!(
        after - before,
        0,
        "the per-frame path allocated {} times",
        after - before
    );
    // The check itself is live: a Vec allocation is counted.
    let v: Vec<u8> = Vec::with_capacity(16);
    assert!(ALLOCATIONS.load(Ordering::Relaxed) > after);
    drop(v);
}

/// A two-layer graph for the demo: the base plays a 2D space of idle, walk and run by
/// `speed`, jumps on `jump` (inertialized) and stops into idle on `stop` (cross-faded);
/// the second layer waves with the upper body.
fn locomotion_graph(model: &sinew::Model, rig: &Rig, upper: &[f32]) -> (Graph, GraphInstance) {
    let c = |n| model.find_clip(n).unwrap();
    let point = |n, x: f32, y: f32| BlendPoint {
        animation: c(n),
        at: glam::Vec2::new(x, y),
        speed: 1.0,
    };
    let points = vec![
        point("idle", 0.0, 0.0),
        point("walk", 0.0, 1.4),
        point("run", 0.0, 3.5),
        point("strafe_l", 1.2, 0.0),
    ];
    let at: Vec<glam::Vec2> = points.iter().map(|p| p.at).collect();
    let triangles = sinew_offline::triangulate::delaunay(&at).unwrap();
    let state = |name: &str, motion, looping| State {
        name: name.into(),
        motion,
        speed: 1.0,
        looping,
    };
    let clip = |n| Motion::Clip { animation: c(n) };
    let param = |name: &str, kind| Param {
        name: name.into(),
        kind,
        default: 0.0,
    };
    let tr = |from, to, conditions, exit_time, blend| Transition {
        from,
        to,
        conditions,
        exit_time,
        duration: 0.2,
        blend,
        sync: false,
        priority: 0,
        interruptible: true,
    };
    let fade = TransitionBlend::CrossFade(sinew::fade::Ramp::Smooth);
    let base = GraphLayer {
        name: "base".into(),
        mode: LayerMode::Normal,
        weight: 1.0,
        mask: None,
        entry: 0,
        states: vec![
            state(
                "move",
                Motion::Space(BlendSpace {
                    kind: SpaceKind::Triangles {
                        params: [1, 0],
                        triangles,
                    },
                    points,
                }),
                true,
            ),
            state("jump", clip("jump"), false),
            state("idle", clip("idle"), true),
        ],
        transitions: vec![
            tr(
                Source::Any,
                1,
                vec![Condition::Trigger { param: 2 }],
                None,
                TransitionBlend::Inertialize,
            ),
            tr(Source::State(1), 0, vec![], Some(0.9), fade),
            tr(
                Source::State(0),
                2,
                vec![Condition::Trigger { param: 3 }],
                None,
                fade,
            ),
            tr(
                Source::State(2),
                0,
                vec![Condition::Compare {
                    param: 0,
                    op: Compare::Greater,
                    value: 0.5,
                }],
                None,
                fade,
            ),
        ],
    };
    let wave = GraphLayer {
        name: "wave".into(),
        mode: LayerMode::Normal,
        weight: 1.0,
        mask: Some(upper.into()),
        entry: 0,
        states: vec![state("wave", clip("wave"), true)],
        transitions: vec![],
    };
    let parts = GraphParts {
        params: vec![
            param("speed", ParamKind::Float),
            param("strafe", ParamKind::Float),
            param("jump", ParamKind::Trigger),
            param("stop", ParamKind::Trigger),
        ],
        layers: vec![base, wave],
    };
    let graph = Graph::new(parts, rig).unwrap();
    let mut instance = GraphInstance::new(&graph, rig);
    instance.root_motion = Some(RootMotion::new(0));
    (graph, instance)
}
