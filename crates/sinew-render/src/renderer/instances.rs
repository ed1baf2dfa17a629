//! Instances of a model on the GPU: the buffer of per-instance blocks, growing it, the
//! bind groups over it, and writing many frames at once.

use glam::Mat4;
use sinew::{Character, Model};

use super::{ModelGpu, Renderer, UNIFORM_PALETTE_JOINTS};
use crate::gpu::RenderError;
use crate::instances::BlockLayout;
use crate::pipelines::UNIFORM_BLOCK_VEC4S;

impl Renderer {
    /// Writes `frames.len()` instances, each posed by its frame and placed by the world
    /// transform beside it (model → world, column vectors; rotation, translation and any
    /// scale), growing the instance buffer as needed; the bone lines follow the first.
    /// Draws then show every instance from one upload of the meshes.
    pub fn update_instances(
        &mut self,
        gpu: &mut ModelGpu,
        model: &Model,
        frames: &[Character],
        worlds: &[Mat4],
    ) -> Result<(), RenderError> {
        if frames.len() != worlds.len() || frames.is_empty() {
            return Err(RenderError::Model(format!(
                "{} frames for {} world transforms (one each, at least one)",
                frames.len(),
                worlds.len()
            )));
        }
        let n = u32::try_from(frames.len())
            .map_err(|_| RenderError::Model("too many instances".into()))?;
        self.reserve_instances(gpu, n)?;
        let per = (gpu.instance_bytes / 16) as usize;
        let stride = gpu.layout.stride as usize;
        let mut block = std::mem::take(&mut self.blocks_scratch);
        block.clear();
        block.resize(per * (frames.len() - 1) + stride, glam::Vec4::ZERO);
        for (i, (f, w)) in frames.iter().zip(worlds).enumerate() {
            gpu.layout
                .write(model, f, *w, &mut block[i * per..i * per + stride]);
        }
        self.gpu
            .queue
            .write_buffer(&gpu.instances, 0, bytemuck::cast_slice(&block));
        self.blocks_scratch = block;
        gpu.count.set(n);
        self.update_lines(gpu, &frames[0]);
        Ok(())
    }

    /// Makes room for `n` instances in `gpu` (a new instance buffer and bind groups when it
    /// grows).
    pub fn reserve_instances(&self, gpu: &mut ModelGpu, n: u32) -> Result<(), RenderError> {
        if n <= gpu.capacity {
            return Ok(());
        }
        let (buffer, step) = self.instance_buffer(&gpu.layout, n)?;
        gpu.instances = buffer;
        gpu.instance_bytes = step;
        gpu.capacity = n;
        for m in gpu.meshes.iter_mut().flatten() {
            m.group = self.deform_group(&gpu.instances, &m.info, &m.morph);
        }
        Ok(())
    }

    /// A buffer for `n` instance blocks of `layout`, and the bytes from one to the next.
    pub(crate) fn instance_buffer(
        &self,
        layout: &BlockLayout,
        n: u32,
    ) -> Result<(wgpu::Buffer, u64), RenderError> {
        let bytes = layout.stride as u64 * 16;
        let (step, size) = if self.storage_palette {
            (bytes, bytes * n as u64)
        } else {
            if layout.stride > UNIFORM_BLOCK_VEC4S {
                return Err(RenderError::Model(format!(
                    "the model's palettes and morph weights take {} vec4s, more than the {UNIFORM_BLOCK_VEC4S} of a uniform instance block (about {UNIFORM_PALETTE_JOINTS} joints) that this adapter's vertex shaders can read",
                    layout.stride
                )));
            }
            let align = self.gpu.device.limits().min_uniform_buffer_offset_alignment as u64;
            let step = bytes.div_ceil(align) * align;
            (
                step,
                step * (n as u64 - 1) + UNIFORM_BLOCK_VEC4S as u64 * 16,
            )
        };
        let max = if self.storage_palette {
            self.gpu.device.limits().max_storage_buffer_binding_size
        } else {
            self.gpu.device.limits().max_buffer_size
        };
        if size > max {
            return Err(RenderError::Model(format!(
                "{n} instances need {size} bytes of palettes, more than the adapter's {max}"
            )));
        }
        let usage = if self.storage_palette {
            wgpu::BufferUsages::STORAGE
        } else {
            wgpu::BufferUsages::UNIFORM
        };
        let buffer = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instance blocks"),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok((buffer, step))
    }

    /// The deform bind group of one mesh over `instances`.
    pub(crate) fn deform_group(
        &self,
        instances: &wgpu::Buffer,
        info: &wgpu::Buffer,
        morph: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        let block = if self.storage_palette {
            instances.as_entire_binding()
        } else {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: instances,
                offset: 0,
                size: wgpu::BufferSize::new(UNIFORM_BLOCK_VEC4S as u64 * 16),
            })
        };
        self.gpu
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("deform"),
                layout: &self.pipes.palette_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: block,
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: info.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(morph),
                    },
                ],
            })
    }
}
