//! Texture files: PNG, JPEG and DDS (BC1, BC3, BC5, 8-bit RGBA/BGRA) decoded to RGBA8, and
//! looked up case-insensitively (soldier.m3d says `upBody_norm.dds`, the book's file is
//! `upbody_norm.dds`).

use std::path::{Path, PathBuf};

use ddsfile::{D3DFormat, Dds, DxgiFormat};

/// What kind of texture error.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum TextureErrorKind {
    /// The bytes are not a valid image of their format.
    #[error("{0}")]
    Corrupt(String),
    /// A format or layout sinew does not decode.
    #[error("{0}")]
    Unsupported(String),
    /// Larger than sinew decodes.
    #[error("{0}")]
    Limit(String),
}

/// A texture could not be read: the texture's name and what is wrong.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[error("{name}: {kind}")]
pub struct TextureError {
    /// The texture (file or material map name).
    pub name: String,
    /// What is wrong.
    pub kind: TextureErrorKind,
}

fn corrupt(name: &str, e: impl std::fmt::Display) -> TextureError {
    TextureError {
        name: name.to_string(),
        kind: TextureErrorKind::Corrupt(e.to_string()),
    }
}

/// Largest texture side accepted (a header cannot make the decoder allocate more).
pub const MAX_SIDE: u32 = 16384;

/// A decoded image: RGBA8 rows, top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8 {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub pixels: Vec<u8>,
}

/// A BC-compressed image's first mip level, as stored in a DDS file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BcImage {
    /// 1, 3 or 5 (BC1 = DXT1, BC3 = DXT5, BC5 = two-channel normal maps).
    pub bc: u8,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The 4x4 blocks, row by row (8 bytes each for BC1, 16 for BC3 and BC5).
    pub blocks: Vec<u8>,
    /// The blocks of mip levels 1, 2, … that the file carries after the first (each half
    /// the size of the one before, at least one block), in order; empty without mips.
    pub mips: Vec<Vec<u8>>,
}

/// The compressed blocks of a BC1/BC3/BC5 DDS file (`None` for anything else), for GPUs
/// that sample BC textures directly.
pub fn dds_blocks(bytes: &[u8]) -> Option<BcImage> {
    if !bytes.starts_with(b"DDS ") {
        return None;
    }
    let dds = Dds::read(bytes).ok()?;
    let (w, h) = (dds.get_width(), dds.get_height());
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return None;
    }
    let bc = match (dds.get_dxgi_format(), dds.get_d3d_format()) {
        (
            Some(DxgiFormat::BC1_UNorm | DxgiFormat::BC1_UNorm_sRGB | DxgiFormat::BC1_Typeless),
            _,
        )
        | (_, Some(D3DFormat::DXT1)) => 1,
        (
            Some(DxgiFormat::BC3_UNorm | DxgiFormat::BC3_UNorm_sRGB | DxgiFormat::BC3_Typeless),
            _,
        )
        | (_, Some(D3DFormat::DXT5)) => 3,
        (Some(DxgiFormat::BC5_UNorm | DxgiFormat::BC5_Typeless), _) => 5,
        _ => return None,
    };
    let block = if bc == 1 { 8 } else { 16 };
    let size = |w: u32, h: u32| w.div_ceil(4) as usize * h.div_ceil(4) as usize * block;
    let n = size(w, h);
    let data = first_level(&dds).ok()?;
    if data.len() < n {
        return None;
    }
    // Levels the header claims, no more than the full chain, each checked against the data.
    let full = 32 - w.max(h).leading_zeros();
    let levels = dds.get_num_mipmap_levels().clamp(1, full);
    let mut mips = Vec::new();
    let mut at = n;
    for k in 1..levels {
        let m = size((w >> k).max(1), (h >> k).max(1));
        if data.len() < at + m {
            break;
        }
        mips.push(data[at..at + m].to_vec());
        at += m;
    }
    Some(BcImage {
        bc,
        width: w,
        height: h,
        blocks: data[..n].to_vec(),
        mips,
    })
}

/// The bytes from the first mip level of the first layer on (the level is at the start of
/// the data). `Dds::get_data` walks the header's mip count, which a hostile file sets to
/// 4 billion; only the header's depth is checked here, sizes by the caller.
fn first_level(dds: &Dds) -> Result<&[u8], TextureErrorKind> {
    if dds.get_depth() > 1 {
        return Err(TextureErrorKind::Unsupported(format!(
            "DDS volume texture (depth {}): expected a 2D texture",
            dds.get_depth()
        )));
    }
    Ok(&dds.data)
}

/// Width and height from an image's header, without decoding it (PNG, JPEG, DDS).
pub fn dimensions(name: &str, bytes: &[u8]) -> Result<(u32, u32), TextureError> {
    if bytes.starts_with(b"DDS ") {
        let dds = Dds::read(bytes).map_err(|e| corrupt(name, format!("invalid DDS: {e}")))?;
        return Ok((dds.get_width(), dds.get_height()));
    }
    image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| corrupt(name, e))?
        .into_dimensions()
        .map_err(|e| corrupt(name, e))
}

/// Decodes texture file bytes (the format comes from the bytes; `name` is for messages).
/// Sides past [`MAX_SIDE`] are refused before any pixel is allocated.
pub fn decode(name: &str, bytes: &[u8]) -> Result<Rgba8, TextureError> {
    if bytes.starts_with(b"DDS ") {
        return decode_dds(name, bytes);
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| corrupt(name, e))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    // The decoded RGBA8 image and the decoder's own buffer of the same size.
    limits.max_alloc = Some(2 * 4 * MAX_SIDE as u64 * MAX_SIDE as u64);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| {
        let kind = match e {
            image::ImageError::Limits(_) => TextureErrorKind::Limit(e.to_string()),
            image::ImageError::Unsupported(_) => TextureErrorKind::Unsupported(e.to_string()),
            _ => TextureErrorKind::Corrupt(e.to_string()),
        };
        TextureError {
            name: name.to_string(),
            kind,
        }
    })?;
    let rgba = img.to_rgba8();
    Ok(Rgba8 {
        width: rgba.width(),
        height: rgba.height(),
        pixels: rgba.into_raw(),
    })
}

enum Kind {
    Bc1,
    Bc3,
    Bc5,
    Rgba,
    Bgra,
}

/// The layout of a DDS file's pixels, from its DXGI or D3D format.
fn dds_kind(dds: &Dds) -> Result<Kind, TextureErrorKind> {
    Ok(match (dds.get_dxgi_format(), dds.get_d3d_format()) {
        (
            Some(DxgiFormat::BC1_UNorm | DxgiFormat::BC1_UNorm_sRGB | DxgiFormat::BC1_Typeless),
            _,
        )
        | (_, Some(D3DFormat::DXT1)) => Kind::Bc1,
        (
            Some(DxgiFormat::BC3_UNorm | DxgiFormat::BC3_UNorm_sRGB | DxgiFormat::BC3_Typeless),
            _,
        )
        | (_, Some(D3DFormat::DXT5)) => Kind::Bc3,
        (Some(DxgiFormat::BC5_UNorm | DxgiFormat::BC5_Typeless), _) => Kind::Bc5,
        (Some(DxgiFormat::R8G8B8A8_UNorm | DxgiFormat::R8G8B8A8_UNorm_sRGB), _)
        | (_, Some(D3DFormat::A8B8G8R8)) => Kind::Rgba,
        (Some(DxgiFormat::B8G8R8A8_UNorm | DxgiFormat::B8G8R8A8_UNorm_sRGB), _)
        | (_, Some(D3DFormat::A8R8G8B8 | D3DFormat::X8R8G8B8)) => Kind::Bgra,
        (d, f) => {
            return Err(TextureErrorKind::Unsupported(format!(
                "unsupported DDS format (dxgi {d:?}, d3d {f:?}); expected BC1, BC3, BC5 or 8-bit RGBA"
            )));
        }
    })
}

fn decode_dds(name: &str, bytes: &[u8]) -> Result<Rgba8, TextureError> {
    let err = |kind| TextureError {
        name: name.to_string(),
        kind,
    };
    let dds = Dds::read(bytes).map_err(|e| corrupt(name, format!("invalid DDS: {e}")))?;
    let (w, h) = (dds.get_width(), dds.get_height());
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(err(TextureErrorKind::Limit(format!(
            "DDS size {w}x{h} is outside 1..={MAX_SIDE}"
        ))));
    }
    let kind = dds_kind(&dds).map_err(err)?;
    let data = first_level(&dds).map_err(err)?;
    let (bw, bh) = (w.div_ceil(4) as usize, h.div_ceil(4) as usize);
    let need = match kind {
        Kind::Bc1 => bw * bh * 8,
        Kind::Bc3 | Kind::Bc5 => bw * bh * 16,
        Kind::Rgba | Kind::Bgra => (w * h * 4) as usize,
    };
    if data.len() < need {
        return Err(err(TextureErrorKind::Corrupt(format!(
            "DDS data has {} bytes, the first mip level of {w}x{h} needs {need}",
            data.len()
        ))));
    }
    let (w, h) = (w as usize, h as usize);
    let mut px = vec![0u8; w * h * 4];
    match kind {
        Kind::Rgba | Kind::Bgra => {
            px.copy_from_slice(&data[..need]);
            if matches!(kind, Kind::Bgra) {
                px.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
            }
        }
        _ => decode_blocks(&kind, data, w, h, &mut px),
    }
    Ok(Rgba8 {
        width: w as u32,
        height: h as u32,
        pixels: px,
    })
}

/// Decodes the BC1, BC3 or BC5 blocks of a `w` x `h` image into its RGBA8 pixels `px`.
fn decode_blocks(kind: &Kind, data: &[u8], w: usize, h: usize, px: &mut [u8]) {
    let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
    let block_bytes = if matches!(kind, Kind::Bc1) { 8 } else { 16 };
    let mut block = [0u8; 64];
    for by in 0..bh {
        for bx in 0..bw {
            let src = &data[(by * bw + bx) * block_bytes..][..block_bytes];
            match kind {
                Kind::Bc1 => bcdec_rs::bc1(src, &mut block, 16),
                Kind::Bc3 => bcdec_rs::bc3(src, &mut block, 16),
                _ => bc5_block(src, &mut block),
            }
            for y in 0..4 {
                for x in 0..4 {
                    let (px_x, px_y) = (bx * 4 + x, by * 4 + y);
                    if px_x < w && px_y < h {
                        let d = (px_y * w + px_x) * 4;
                        px[d..d + 4].copy_from_slice(&block[(y * 4 + x) * 4..][..4]);
                    }
                }
            }
        }
    }
}

/// A BC5 block as RGBA8 texels: two channels (x, y of a normal); z rebuilt from them.
fn bc5_block(src: &[u8], block: &mut [u8; 64]) {
    let mut rg = [0u8; 32];
    bcdec_rs::bc5(src, &mut rg, 8, false);
    for i in 0..16 {
        let (x, y) = (
            rg[2 * i] as f32 / 127.5 - 1.0,
            rg[2 * i + 1] as f32 / 127.5 - 1.0,
        );
        let z = (1.0 - x * x - y * y).max(0.0).sqrt();
        block[4 * i..4 * i + 4].copy_from_slice(&[
            rg[2 * i],
            rg[2 * i + 1],
            ((z + 1.0) * 127.5) as u8,
            255,
        ]);
    }
}

/// Finds `name` (a file name, maybe with a relative path) in `dirs`, ignoring case. A name
/// that is absolute or climbs out of a folder with `..` is not looked up there (the error
/// says why); nothing outside `dirs` is read.
pub fn find(name: &str, dirs: &[&Path]) -> Result<Option<PathBuf>, crate::file::Escape> {
    let Some(file) = Path::new(name).file_name() else {
        return Ok(None);
    };
    let file = file.to_string_lossy().to_lowercase();
    for dir in dirs {
        let exact = crate::file::resolve_inside(dir, name)?;
        if exact.is_file() {
            return Ok(Some(exact));
        }
        // The same name in another case, in the folder the name points into.
        let folder = exact.parent().unwrap_or(dir);
        if let Ok(entries) = std::fs::read_dir(folder) {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().to_lowercase() == file && e.path().is_file() {
                    let rel = e.path();
                    let rel = rel
                        .strip_prefix(dir)
                        .unwrap_or(&rel)
                        .to_string_lossy()
                        .into_owned();
                    return Ok(Some(crate::file::resolve_inside(dir, &rel)?));
                }
            }
        }
    }
    Ok(None)
}
