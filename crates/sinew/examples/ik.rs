//! Inverse kinematics on a posed character: two-bone IK puts the left hand on a point, aim
//! IK turns the head toward another.
//!
//! Run: `cargo run -p sinew --example ik`

use glam::Vec3;
use sinew::ik::{AimIk, TwoBoneIk, aim, two_bone};
use sinew::{Character, LoopMode, Mixer, Rig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = sinew_offline::demo::build();
    let rig = Rig::build(&model).unwrap();
    let bone = |name: &str| model.skeleton.find(name).ok_or(format!("no bone {name}"));
    let (shoulder, elbow, hand, head) = (
        bone("upperarm_l")?,
        bone("forearm_l")?,
        bone("hand_l")?,
        bone("head")?,
    );

    let mut mixer = Mixer::new(&rig);
    let mut frame = Character::new(&rig);
    mixer.play(&rig, model.find_clip("walk").ok_or("walk")?, LoopMode::Loop)?;
    mixer.update(&rig, 0.25, &mut frame.locals)?;
    frame.pose_from_locals(&rig)?;

    // The demo faces -Z with its left side toward -X (M3D's convention). The left hand onto a
    // point in front of the chest (model space, metres), the elbow out and down.
    let target = Vec3::new(-0.3, 1.25, -0.25);
    let reach = TwoBoneIk::new(shoulder, elbow, hand, target, Vec3::new(-1.0, -1.0, 0.0));
    let parents = &model.skeleton.parents;
    let reached = two_bone(parents, &reach, &mut frame.locals, &mut frame.to_root)?;
    let at = frame.to_root[hand].w_axis.truncate();
    println!("hand reached {target}: {reached}, now at {at:.4}");

    // The head's forward (-Z) toward a point ahead and up to its right, its +Y kept up.
    let look = AimIk::new(head, -Vec3::Z, Vec3::Y, Vec3::Y, Vec3::new(0.6, 1.9, -2.0));
    aim(parents, &look, &mut frame.locals, &mut frame.to_root)?;
    let forward = frame.to_root[head].transform_vector3(-Vec3::Z).normalize();
    let wanted = (look.target - frame.to_root[head].w_axis.truncate()).normalize();
    println!(
        "head looks along {forward:.3}, toward the target within {:.2}°",
        forward.angle_between(wanted).to_degrees()
    );
    // Palettes (and skinning) from the solved pose.
    frame.pose_from_locals(&rig)?;
    Ok(())
}
