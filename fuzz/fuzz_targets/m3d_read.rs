//! Fuzzes the M3D reader: any bytes must give a model or an error, never a panic; a model it
//! accepts must write and read back to the same model.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = sinew_formats::read_m3d("fuzz.m3d", data) {
        let text = sinew_formats::write_m3d(&model).expect("a model the reader accepts can be written");
        let back = sinew_formats::read_m3d("fuzz-written.m3d", text.as_bytes()).expect("written text reads back");
        assert_eq!(back, model);
    }
});
