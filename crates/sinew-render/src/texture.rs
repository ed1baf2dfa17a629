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

/// True when `image` will be uploaded as BC blocks on `device`.
pub fn uses_bc(device: &wgpu::Device, image: &Image) -> bool {
    image.bc.is_some()
        && device
            .features()
            .contains(wgpu::Features::TEXTURE_COMPRESSION_BC)
        && image.width % 4 == 0
        && image.height % 4 == 0
}

/// Uploads an image; `srgb` for colour maps (sampled as linear values in the shader).
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    image: &Image,
    srgb: bool,
    label: &str,
) -> wgpu::TextureView {
    let size = wgpu::Extent3d {
        width: image.width.max(1),
        height: image.height.max(1),
        depth_or_array_layers: 1,
    };
    let format = if srgb {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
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
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        &image.rgba,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * size.width),
            rows_per_image: Some(size.height),
        },
        size,
    );
    tex.create_view(&wgpu::TextureViewDescriptor::default())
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
}
