//! The runtime handle: a rig is built only from a valid model, and every handle made for one
//! rig refuses another with a typed error instead of indexing past its buffers.

use sinew::{Character, JobError, LoopMode, Mixer, Rig, RigError};
use sinew_offline::demo;

#[test]
fn an_invalid_model_is_refused_with_its_reason() {
    let mut m = demo::build();
    // A parent after its child breaks the skeleton's order.
    m.skeleton.parents[1] = Some(5);
    assert!(matches!(Rig::build(&m), Err(RigError::Model(_))));
    // A clip with one track too few for the skeleton.
    let mut m = demo::build();
    m.clips[0].tracks.pop();
    assert!(matches!(Rig::build(&m), Err(RigError::Model(_))));
}

#[test]
fn handles_refuse_another_rig() {
    let m = demo::build();
    let (a, b) = (Rig::build(&m).unwrap(), Rig::build(&m).unwrap());
    assert_ne!(a.id(), b.id());
    let mut frame = Character::new(&a);
    let wrong = Err(JobError::WrongRig { what: "Character" });
    assert_eq!(frame.pose(&b, Some(0), 0.1), wrong);
    assert_eq!(frame.pose_from_locals(&b), wrong);
    assert_eq!(frame.skin(&b, false), wrong);
    assert!(frame.evaluate(&a, Some(0), 0.1, false).is_ok());
    let mut mixer = Mixer::new(&a);
    let wrong = Err(JobError::WrongRig { what: "Mixer" });
    assert_eq!(mixer.play(&b, 0, LoopMode::Loop), wrong);
    let mut locals = m.skeleton.rest.clone();
    assert_eq!(
        mixer.update(&b, 0.1, &mut locals),
        Err(JobError::WrongRig { what: "Mixer" })
    );
    // A clone of a rig is the same rig to its handles.
    let copy = a.clone();
    assert_eq!(copy.id(), a.id());
    mixer.play(&copy, 0, LoopMode::Loop).unwrap();
    mixer.update(&copy, 0.1, &mut locals).unwrap();
    // A default frame belongs to no rig.
    assert_eq!(
        Character::default().pose_from_locals(&a),
        Err(JobError::WrongRig { what: "Character" })
    );
}

#[test]
fn an_additive_clip_must_fit_the_rig() {
    let m = demo::build();
    let mut rig = Rig::build(&m).unwrap();
    let mut short = m.clips[0].clone();
    short.tracks.pop();
    assert!(matches!(
        rig.add_additive(&short),
        Err(RigError::Additive(_))
    ));
    let delta = sinew_offline::additive::make_additive(
        &m.clips[1],
        &m.skeleton.rest,
        sinew_offline::additive::Reference::Start,
    );
    let i = rig.add_additive(&delta).unwrap();
    assert!(rig.is_additive(i) && !rig.is_additive(0));
    assert_eq!(rig.animations().len(), m.clips.len() + 1);
}
