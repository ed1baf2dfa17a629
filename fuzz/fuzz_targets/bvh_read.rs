//! Fuzzes the BVH reader: any text must give a model or a located error, never a panic; a
//! model it accepts (with a clip) must write and read back with the same skeleton.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(model) = sinew_formats::read_bvh("fuzz.bvh", text) {
        if model.clips.is_empty() {
            return;
        }
        let written = sinew_formats::write_bvh(&model, 0, None, &mut Vec::new()).expect("an accepted motion can be written");
        let back = sinew_formats::read_bvh("fuzz-written.bvh", &written).expect("written text reads back");
        assert_eq!(back.skeleton.parents, model.skeleton.parents);
    }
});
