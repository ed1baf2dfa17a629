//! Fuzzes the glTF/GLB importer: any bytes give a model or an error, never a panic; a model
//! it accepts exports to GLB and imports again.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = sinew_formats::read_gltf("fuzz.glb", data, None) {
        let mut warnings = Vec::new();
        let glb = sinew_formats::write_glb(&model, &mut warnings).expect("an imported model exports");
        sinew_formats::read_gltf("fuzz-exported.glb", &glb, None).expect("the export imports again");
    }
});
