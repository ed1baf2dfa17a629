//! The per-frame path (player → sample → to-root → palette → skin) allocates nothing:
//! checked with a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use sinew::blend::blend_poses;
use sinew::crowd::{Instance, Scratch, update_crowd};
use sinew::fast_skin::FastSkin;
use sinew::sample::sample_clip;
use sinew::{Frame, LoopMode, Player, demo};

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
    let mut frame = Frame::new(&model);
    let frame_rig = sinew::Rig::new(&model);
    let mut walk = Player::new(&model.clips, 0, LoopMode::Loop).unwrap();
    let mut wave = Player::new(&model.clips, 1, LoopMode::PingPong).unwrap();
    let mut a = model.skeleton.rest.clone();
    let mut b = model.skeleton.rest.clone();
    let mut crowd: Vec<Instance> = (0..50)
        .map(|i| {
            Instance::new(
                &model,
                &frame_rig,
                i % 2,
                0.1 * i as f32,
                1.0,
                LoopMode::Loop,
            )
            .unwrap()
        })
        .collect();
    let mut scratch = Scratch::default();
    update_crowd(&model, &frame_rig, &mut crowd, 0.0, &mut scratch).unwrap();
    let fast = FastSkin::new(&model.meshes[0]);
    let mut out = fast.output();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for i in 0..200u32 {
        walk.advance(1.0 / 60.0);
        wave.advance(1.0 / 60.0);
        frame
            .evaluate(
                &model,
                &frame_rig,
                Some(walk.clip()),
                walk.time(),
                i.is_multiple_of(2),
            )
            .unwrap();
        // A cross-fade of two clips into the frame's local pose, then the rest of the chain.
        sample_clip(&model.clips[0], &model.skeleton.rest, walk.time(), &mut a).unwrap();
        sample_clip(&model.clips[1], &model.skeleton.rest, wave.time(), &mut b).unwrap();
        blend_poses(&a, &b, 0.3, &mut frame.locals).unwrap();
        frame.pose_from_locals(&model).unwrap();
        frame.skin(&model, &frame_rig, true).unwrap();
        // The runtime forms: a crowd, and the grouped skinning of one instance.
        update_crowd(&model, &frame_rig, &mut crowd, 1.0 / 60.0, &mut scratch).unwrap();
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
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    // The blend reached the skinned vertices: they are the cross-fade of the two clips'
    // poses at the last times, not the walk alone, recomputed here outside the measurement.
    let mut expected = model.skeleton.rest.clone();
    blend_poses(&a, &b, 0.3, &mut expected).unwrap();
    let mut check = Frame::new(&model);
    let check_rig = sinew::Rig::new(&model);
    check.locals.copy_from_slice(&expected);
    check.pose_from_locals(&model).unwrap();
    check.skin(&model, &check_rig, true).unwrap();
    assert_eq!(check.skinned[0].positions, frame.skinned[0].positions);
    let mut walk_only = Frame::new(&model);
    let walk_only_rig = sinew::Rig::new(&model);
    walk_only
        .evaluate(&model, &walk_only_rig, Some(walk.clip()), walk.time(), true)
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
