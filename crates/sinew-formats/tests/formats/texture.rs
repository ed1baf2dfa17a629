//! Texture decoding: hand-built DDS files (BC1 blocks and 8-bit RGBA), PNG, and the
//! case-insensitive lookup the soldier's `upBody_norm.dds` needs.

use ddsfile::{AlphaMode, D3D10ResourceDimension, Dds, DxgiFormat, NewDxgiParams};
use sinew_formats::texture::{TextureErrorKind, decode, find};

fn dds(format: DxgiFormat, w: u32, h: u32, data: &[u8]) -> Vec<u8> {
    dds_mips(format, w, h, 1, data)
}

fn dds_mips(format: DxgiFormat, w: u32, h: u32, levels: u32, data: &[u8]) -> Vec<u8> {
    let mut d = Dds::new_dxgi(NewDxgiParams {
        height: h,
        width: w,
        depth: None,
        format,
        mipmap_levels: Some(levels),
        array_layers: None,
        caps2: None,
        is_cubemap: false,
        resource_dimension: D3D10ResourceDimension::Texture2D,
        alpha_mode: AlphaMode::Unknown,
    })
    .unwrap();
    d.data = data.to_vec();
    let mut out = Vec::new();
    d.write(&mut out).unwrap();
    out
}

#[test]
fn bc1_blocks_decode_to_their_endpoint_colours() {
    // Two 4x4 BC1 blocks side by side: colour0 = pure red (565: 0xF800), colour1 = pure blue
    // (0x001F); colour0 > colour1 selects the 4-colour mode. Indices 0 everywhere pick
    // colour0, indices 1 (0b01 per texel = 0x55 per row) pick colour1.
    let mut data = Vec::new();
    data.extend_from_slice(&[0x00, 0xF8, 0x1F, 0x00, 0, 0, 0, 0]);
    data.extend_from_slice(&[0x00, 0xF8, 0x1F, 0x00, 0x55, 0x55, 0x55, 0x55]);
    let img = decode("two.dds", &dds(DxgiFormat::BC1_UNorm, 8, 4, &data)).unwrap();
    assert_eq!((img.width, img.height), (8, 4));
    let px = |x: usize, y: usize| &img.pixels[(y * 8 + x) * 4..][..4];
    for y in 0..4 {
        assert_eq!(px(1, y), [255, 0, 0, 255]);
        assert_eq!(px(6, y), [0, 0, 255, 255]);
    }
}

#[test]
fn bc_mip_levels_in_the_file_are_kept() {
    // 16x8 BC1: levels of 4x2, 2x1, 1x1, 1x1 and 1x1 blocks (16x8, 8x4, 4x2, 2x1, 1x1),
    // each block numbered so that each level's bytes are recognisable.
    let sizes = [8usize, 2, 1, 1, 1];
    let mut data = Vec::new();
    for (level, n) in sizes.iter().enumerate() {
        for k in 0..*n {
            data.extend_from_slice(&[level as u8, k as u8, 0, 0, 0, 0, 0, 0]);
        }
    }
    let file = dds_mips(DxgiFormat::BC1_UNorm, 16, 8, 5, &data);
    let bc = sinew_formats::texture::dds_blocks(&file).unwrap();
    assert_eq!(bc.blocks.len(), 8 * 8);
    assert_eq!(bc.mips.len(), 4);
    for (i, m) in bc.mips.iter().enumerate() {
        assert_eq!(m.len(), 8 * sizes[i + 1], "level {}", i + 1);
        assert_eq!(m[0], i as u8 + 1);
    }
    // A header claiming more levels than the data holds keeps the whole ones only.
    let short = dds_mips(DxgiFormat::BC1_UNorm, 16, 8, 5, &data[..8 * 10]);
    assert_eq!(
        sinew_formats::texture::dds_blocks(&short)
            .unwrap()
            .mips
            .len(),
        1
    );
    // Without mips: none.
    let one = dds(DxgiFormat::BC1_UNorm, 16, 8, &data[..64]);
    assert!(
        sinew_formats::texture::dds_blocks(&one)
            .unwrap()
            .mips
            .is_empty()
    );
}

#[test]
fn rgba_dds_and_png_decode() {
    let raw: Vec<u8> = (0..2 * 2 * 4).map(|i| (i * 17) as u8).collect();
    let img = decode("raw.dds", &dds(DxgiFormat::R8G8B8A8_UNorm, 2, 2, &raw)).unwrap();
    assert_eq!(img.pixels, raw);
    let bgra = decode("bgra.dds", &dds(DxgiFormat::B8G8R8A8_UNorm, 2, 2, &raw)).unwrap();
    assert_eq!(&bgra.pixels[..4], &[raw[2], raw[1], raw[0], raw[3]]);
    let mut png = Vec::new();
    image::RgbaImage::from_raw(2, 2, raw.clone())
        .unwrap()
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    assert_eq!(decode("x.png", &png).unwrap().pixels, raw);
}

#[test]
fn bad_textures_are_errors_not_panics() {
    let short = dds(DxgiFormat::BC1_UNorm, 64, 64, &[0; 16]);
    let e = decode("short.dds", &short).unwrap_err();
    assert_eq!(e.name, "short.dds");
    assert!(matches!(e.kind, TextureErrorKind::Corrupt(_)), "{e}");
    assert!(e.to_string().starts_with("short.dds: "), "{e}");
    assert!(decode("junk.dds", b"DDS \x01\x02").is_err());
    assert!(decode("junk.png", b"\x89PNG\r\n\x1a\nnope").is_err());
}

#[test]
fn lookup_ignores_case() {
    let dir = std::env::temp_dir().join(format!("sinew-tex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("upbody_norm.dds"), b"x").unwrap();
    assert_eq!(
        find("upBody_norm.dds", &[dir.as_path()]),
        Ok(Some(dir.join("upbody_norm.dds")))
    );
    assert_eq!(find("missing.dds", &[dir.as_path()]), Ok(None));
    // Names that leave the folder are not looked up, even when the file exists.
    std::fs::write(dir.with_extension("secret.png"), b"x").unwrap();
    let outside = format!(
        "../{}",
        dir.with_extension("secret.png")
            .file_name()
            .unwrap()
            .to_string_lossy()
    );
    assert!(find(&outside, &[dir.as_path()]).is_err());
    assert!(find("/etc/passwd", &[dir.as_path()]).is_err());
    std::fs::remove_file(dir.with_extension("secret.png")).ok();
    std::fs::remove_dir_all(&dir).ok();
}

/// A DDS header claiming 4 billion mip levels (and one claiming a volume) is answered at once
/// from the first level, never by walking the mip chain.
#[test]
fn hostile_dds_headers_are_answered_at_once() {
    let mut bytes = dds(DxgiFormat::R8G8B8A8_UNorm, 4, 4, &[7; 64]);
    // DDS_HEADER starts after the 4-byte magic: flags at 8, mipMapCount at 28 (file offsets).
    bytes[28..32].copy_from_slice(&u32::MAX.to_le_bytes());
    let flags = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) | 0x20000;
    bytes[8..12].copy_from_slice(&flags.to_le_bytes());
    let t = std::time::Instant::now();
    let img = decode("mips.dds", &bytes).unwrap();
    assert_eq!((img.width, img.height, img.pixels[0]), (4, 4, 7));
    assert!(t.elapsed().as_secs() < 5, "took {:?}", t.elapsed());
    let mut vol = dds(DxgiFormat::R8G8B8A8_UNorm, 4, 4, &[7; 64]);
    // depth at 24, DDSD_DEPTH flag 0x800000
    vol[24..28].copy_from_slice(&4u32.to_le_bytes());
    let flags = u32::from_le_bytes(vol[8..12].try_into().unwrap()) | 0x800000;
    vol[8..12].copy_from_slice(&flags.to_le_bytes());
    let e = decode("volume.dds", &vol).unwrap_err();
    assert!(matches!(e.kind, TextureErrorKind::Unsupported(_)), "{e}");
    assert!(e.to_string().contains("depth 4"), "{e}");
}

/// Sides past MAX_SIDE are refused from the header (no pixel buffer is made).
#[test]
fn oversized_images_are_refused_before_decoding() {
    let side = sinew_formats::texture::MAX_SIDE + 1;
    let mut png = Vec::new();
    image::GrayImage::new(side, 1)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    assert_eq!(
        sinew_formats::texture::dimensions("wide.png", &png),
        Ok((side, 1))
    );
    let e = decode("wide.png", &png).unwrap_err();
    assert!(matches!(e.kind, TextureErrorKind::Limit(_)), "{e}");
    assert!(e.to_string().starts_with("wide.png: "), "{e}");
}
