//! Texture upload: decoded RGBA8 images to sampled wgpu textures.

/// A decoded image the renderer can upload: RGBA8 rows, top to bottom; optionally also its
/// BC-compressed blocks, uploaded as they are where the adapter samples BC textures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
    /// `(1 | 3 | 5, blocks)`: the BC1/BC3/BC5 blocks of the same image.
    pub bc: Option<(u8, Vec<u8>)>,
}

/// Decoded images by material map name; names that refer to the same image share one
/// decoded copy (and one GPU texture).
pub type Textures = std::collections::HashMap<String, std::sync::Arc<Image>>;

/// True when `image` will be uploaded as BC blocks on `device`.
pub fn uses_bc(device: &wgpu::Device, image: &Image) -> bool {
    image.bc.is_some()
        && device
            .features()
            .contains(wgpu::Features::TEXTURE_COMPRESSION_BC)
        && image.width.is_multiple_of(4)
        && image.height.is_multiple_of(4)
}

/// Uploads an image; `srgb` for colour maps (sampled as linear values in the shader). BC
/// blocks go up as they are where [`uses_bc`] says so, RGBA8 otherwise. An image larger than
/// the device's largest texture, with the wrong number of bytes, or whose allocation the
/// device refuses is an error (the caller falls back to the material colour), never a panic.
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    image: &Image,
    srgb: bool,
    label: &str,
) -> Result<wgpu::TextureView, String> {
    let max = device.limits().max_texture_dimension_2d;
    if image.width == 0 || image.height == 0 || image.width > max || image.height > max {
        return Err(format!(
            "texture '{label}' is {}x{}: this adapter takes 1..={max} pixels a side",
            image.width, image.height
        ));
    }
    let size = wgpu::Extent3d {
        width: image.width,
        height: image.height,
        depth_or_array_layers: 1,
    };
    let (format, bytes, bytes_per_row, rows) = match &image.bc {
        Some((bc, blocks)) if uses_bc(device, image) => {
            let (format, block) = match (bc, srgb) {
                (1, true) => (wgpu::TextureFormat::Bc1RgbaUnormSrgb, 8),
                (1, false) => (wgpu::TextureFormat::Bc1RgbaUnorm, 8),
                (3, true) => (wgpu::TextureFormat::Bc3RgbaUnormSrgb, 16),
                (3, false) => (wgpu::TextureFormat::Bc3RgbaUnorm, 16),
                (5, _) => (wgpu::TextureFormat::Bc5RgUnorm, 16),
                (other, _) => return Err(format!("texture '{label}': BC{other} is not uploaded")),
            };
            (
                format,
                &blocks[..],
                image.width / 4 * block,
                image.height / 4,
            )
        }
        _ if srgb => (
            wgpu::TextureFormat::Rgba8UnormSrgb,
            &image.rgba[..],
            4 * image.width,
            image.height,
        ),
        _ => (
            wgpu::TextureFormat::Rgba8Unorm,
            &image.rgba[..],
            4 * image.width,
            image.height,
        ),
    };
    if bytes.len() as u64 != bytes_per_row as u64 * rows as u64 {
        return Err(format!(
            "texture '{label}': {} bytes for a {}x{} {format:?} image (expected {})",
            bytes.len(),
            image.width,
            image.height,
            bytes_per_row as u64 * rows as u64
        ));
    }
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let invalid = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let refused = pollster::block_on(invalid.pop()).or(pollster::block_on(oom.pop()));
    if let Some(e) = refused {
        return Err(format!(
            "texture '{label}' ({}x{}): the device refused it: {e}",
            image.width, image.height
        ));
    }
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(bytes_per_row),
            rows_per_image: Some(rows),
        },
        size,
    );
    Ok(tex.create_view(&wgpu::TextureViewDescriptor::default()))
}

/// The format `image` is uploaded in on `device` (for tests and diagnostics).
pub fn upload_format(device: &wgpu::Device, image: &Image, srgb: bool) -> &'static str {
    match (&image.bc, uses_bc(device, image), srgb) {
        (Some((bc, _)), true, _) => match bc {
            1 => "BC1",
            3 => "BC3",
            _ => "BC5",
        },
        (_, _, true) => "RGBA8 sRGB",
        _ => "RGBA8",
    }
}

/// A 1x1 texture of one colour.
pub fn solid(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    rgba: [u8; 4],
    srgb: bool,
) -> wgpu::TextureView {
    upload(
        device,
        queue,
        &Image {
            width: 1,
            height: 1,
            rgba: rgba.to_vec(),
            bc: None,
        },
        srgb,
        "solid",
    )
    .expect("every adapter holds a 1x1 RGBA8 texture")
}

/// A 1×1 Rgba32Float texture (zero), bound where a mesh has no morph targets.
pub(crate) fn placeholder_rgba32f(device: &wgpu::Device) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("no morph targets"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}
