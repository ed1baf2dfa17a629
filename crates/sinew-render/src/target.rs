//! The offscreen render target and its read-back to an RGBA8 image.

use crate::gpu::{Gpu, RenderError};
use crate::renderer::{COLOR, DEPTH};

/// The renderer's own offscreen target: MSAA colour and depth, the resolved image, its
/// gamma-encoded view for UI toolkits, and the read-back buffer.
pub(crate) struct Target {
    pub size: (u32, u32),
    /// The multisampled colour target (`None` without MSAA: draws go to `resolve`).
    pub msaa: Option<wgpu::TextureView>,
    pub depth: wgpu::TextureView,
    pub resolve: wgpu::Texture,
    pub resolve_view: wgpu::TextureView,
    pub encoded_view: wgpu::TextureView,
    /// Where views in another format are unsupported (GL): a UNORM copy of `resolve`.
    pub encoded_copy: Option<wgpu::Texture>,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Target {
    /// A `w` x `h` target with `samples` MSAA samples (1: no MSAA texture) on `gpu`.
    pub fn new(gpu: &Gpu, w: u32, h: u32, samples: u32) -> Self {
        let device = &gpu.device;
        let size = wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        };
        let view_formats = gpu.view_formats();
        let tex = |format, samples, usage, views: &[wgpu::TextureFormat]| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: views,
            })
        };
        let encoded_format = [wgpu::TextureFormat::Rgba8Unorm];
        let msaa = (samples > 1).then(|| {
            tex(COLOR, samples, wgpu::TextureUsages::RENDER_ATTACHMENT, &[])
                .create_view(&Default::default())
        });
        let depth = tex(DEPTH, samples, wgpu::TextureUsages::RENDER_ATTACHMENT, &[])
            .create_view(&Default::default());
        let resolve = tex(
            COLOR,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            if view_formats { &encoded_format } else { &[] },
        );
        let resolve_view = resolve.create_view(&Default::default());
        // The same bytes seen as plain UNORM: gamma-encoded values, as egui expects them.
        // Without view formats (GL) they are copied into a UNORM texture per frame.
        let (encoded_view, encoded_copy) = if view_formats {
            let v = resolve.create_view(&wgpu::TextureViewDescriptor {
                format: Some(wgpu::TextureFormat::Rgba8Unorm),
                ..Default::default()
            });
            (v, None)
        } else {
            let t = tex(
                wgpu::TextureFormat::Rgba8Unorm,
                1,
                wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING,
                &[],
            );
            (t.create_view(&Default::default()), Some(t))
        };
        let padded_row = (4 * w).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: (padded_row * h) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            size: (w, h),
            msaa,
            depth,
            resolve,
            resolve_view,
            encoded_view,
            encoded_copy,
            readback,
            padded_row,
        }
    }

    /// Copies the resolved image back to the CPU.
    pub fn read(&self, gpu: &Gpu) -> Result<image::RgbaImage, RenderError> {
        let (w, h) = self.size;
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("read back"),
            });
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        gpu.queue.submit([enc.finish()]);
        let data = gpu.read_buffer(&self.readback)?;
        let mut img = image::RgbaImage::new(w, h);
        for (y, row) in data
            .chunks_exact(self.padded_row as usize)
            .take(h as usize)
            .enumerate()
        {
            img.as_mut()[y * 4 * w as usize..(y + 1) * 4 * w as usize]
                .copy_from_slice(&row[..4 * w as usize]);
        }
        Ok(img)
    }
}
