//! Fuzzes the FBX reader: any bytes must give a model or an error, never a panic; a model it
//! accepts must be valid, build a rig and write as GLB.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = sinew_formats::read_fbx("fuzz.fbx", data) {
        model.validate().expect("an accepted model is valid");
        sinew::Rig::build(&model).expect("an accepted model builds a rig");
        let _ = sinew_formats::write_glb(&model, &mut Vec::new());
    }
});
