//! Fuzzes texture decoding (DDS headers and blocks, PNG, JPEG): any bytes give an image or an
//! error, never a panic, a hang or an allocation past the side limit; a decoded image has
//! exactly width * height * 4 bytes, and its header size agrees with the decode.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sinew_formats::texture::{MAX_SIDE, dds_blocks, decode, dimensions};

fuzz_target!(|data: &[u8]| {
    let dims = dimensions("fuzz", data);
    if let Ok(img) = decode("fuzz", data) {
        assert!(img.width <= MAX_SIDE && img.height <= MAX_SIDE);
        assert_eq!(img.pixels.len(), img.width as usize * img.height as usize * 4);
        assert_eq!(dims, Ok((img.width, img.height)));
    }
    if let Some(bc) = dds_blocks(data) {
        let block = if bc.bc == 1 { 8 } else { 16 };
        assert_eq!(
            bc.blocks.len(),
            bc.width.div_ceil(4) as usize * bc.height.div_ceil(4) as usize * block
        );
    }
});
