//! Retargets motion capture onto a character: reads a BVH file, maps its bones onto the
//! target's by humanoid names, retargets its clip and writes the character with it as GLB.
//!
//! Run: `cargo run -p sinew-formats --example retarget_bvh [SOURCE.bvh] [TARGET] [OUT.glb]`.
//! Without arguments the source is the built-in character's walk written as BVH (in
//! memory) and the target is the built-in character itself, written nowhere.

use sinew_offline::retarget::{BoneMap, retarget};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let source = match args.first() {
        Some(path) => sinew_formats::load(path)?,
        None => {
            let demo = sinew_offline::demo::build();
            let text = sinew_formats::bvh::write_bvh(&demo, 0, None, &mut Vec::new())?;
            sinew_formats::bvh::read_bvh("walk.bvh", &text)?
        }
    };
    let mut target = match args.get(1) {
        Some(path) => sinew_formats::load(path)?,
        None => sinew_offline::demo::build(),
    };

    let map = BoneMap::automatic(&source, &target);
    for (t, s) in &map.pairs {
        println!(
            "{:>14} <- {}",
            target.skeleton.names[*t], source.skeleton.names[*s]
        );
    }
    let clip = retarget(&source, &target, 0, &map, None)?;
    let (start, end) = clip.time_range();
    println!(
        "retargeted {} bones over {start:.2}..{end:.2} s",
        map.pairs.len()
    );
    target.clips = vec![clip];
    if let Some(out) = args.get(2) {
        let saved = sinew_formats::save(&target, out)?;
        println!("wrote {out} ({} notes)", saved.notes.len());
    }
    Ok(())
}
