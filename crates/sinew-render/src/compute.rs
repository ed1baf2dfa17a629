//! Skinning in a compute pass: bind-pose vertices and palettes in, skinned vertices out
//! (for many instances per dispatch, and to check the GPU against the CPU skinning).

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use sinew::Mesh;
use wgpu::util::DeviceExt;

use crate::gpu::{Gpu, RenderError};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct InVertex {
    position: [f32; 4],
    normal: [f32; 4],
    tangent: [f32; 4],
    joints: [u32; 4],
    weights: [f32; 4],
}

/// One skinned vertex as the compute pass writes it (model space of the palette).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct OutVertex {
    /// Position (w = 1).
    pub position: [f32; 4],
    /// Normal (not renormalised, w = 0).
    pub normal: [f32; 4],
    /// Tangent (xyz, handedness w).
    pub tangent: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    count: u32,
    palette_stride: u32,
    instances: u32,
    pad: u32,
}

/// The compute skinning pipeline.
pub struct ComputeSkinner {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// Buffers for skinning one mesh for `instances` palettes per dispatch.
pub struct SkinJob {
    /// Vertices per instance.
    pub count: u32,
    /// Instances per dispatch.
    pub instances: u32,
    /// Joints per palette.
    pub joints: u32,
    palette: wgpu::Buffer,
    output: wgpu::Buffer,
    readback: wgpu::Buffer,
    group: wgpu::BindGroup,
}

impl ComputeSkinner {
    /// Builds the pipeline.
    pub fn new(gpu: &Gpu) -> Self {
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::include_wgsl!("shaders/compute_skin.wgsl"));
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("compute skin"),
            entries: &[
                storage(0, true),
                storage(1, true),
                storage(2, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compute skin"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("compute skin"),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Self { pipeline, layout }
    }

    /// Uploads `mesh` (at most 4 influences, else an error; rigid meshes bind to joint 0) for `instances`
    /// palettes of `joints` matrices.
    pub fn prepare(
        &self,
        gpu: &Gpu,
        mesh: &Mesh,
        joints: usize,
        instances: u32,
    ) -> Result<SkinJob, RenderError> {
        let device = &gpu.device;
        let n = mesh.vertex_count();
        if n == 0 || instances == 0 || joints == 0 {
            return Err(RenderError::Model(format!(
                "mesh '{}': nothing to skin ({n} vertices, {joints} joints, {instances} instances)",
                mesh.name
            )));
        }
        let skinned = crate::renderer::gpu_skinned(mesh)?;
        let verts: Vec<InVertex> = (0..n)
            .map(|v| {
                let (joints, weights) = crate::renderer::influences(mesh, skinned, v);
                InVertex {
                    position: mesh.positions[v].extend(1.0).to_array(),
                    normal: mesh
                        .normals
                        .get(v)
                        .map_or([0.0; 4], |x| x.extend(0.0).to_array()),
                    tangent: mesh.tangents.get(v).map_or([0.0; 4], |t| t.to_array()),
                    joints,
                    weights,
                }
            })
            .collect();
        let out_bytes = (n * instances as usize * size_of::<OutVertex>()) as u64;
        if out_bytes > device.limits().max_storage_buffer_binding_size {
            return Err(RenderError::Model(format!(
                "{instances} instances of {n} vertices need {out_bytes} bytes, more than a storage binding holds"
            )));
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bind pose"),
            contents: bytemuck::cast_slice(&verts),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let palette = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("palettes"),
            size: (joints.max(1) * instances as usize * 64) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skinned"),
            size: out_bytes.max(48),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skinned readback"),
            size: out_bytes.max(48),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let params = Params {
            count: n as u32,
            palette_stride: joints as u32,
            instances,
            pad: 0,
        };
        let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compute skin"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: vertices.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: palette.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: output.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: params.as_entire_binding(),
                },
            ],
        });
        Ok(SkinJob {
            count: n as u32,
            instances,
            joints: joints as u32,
            palette,
            output,
            readback,
            group,
        })
    }

    /// Uploads `palettes` (instances × joints, column vectors) and dispatches the pass.
    pub fn dispatch(&self, gpu: &Gpu, job: &SkinJob, palettes: &[Mat4]) {
        gpu.queue
            .write_buffer(&job.palette, 0, bytemuck::cast_slice(palettes));
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("compute skin"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("compute skin"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &job.group, &[]);
            pass.dispatch_workgroups(job.count.div_ceil(64), job.instances, 1);
        }
        gpu.queue.submit([enc.finish()]);
    }

    /// Copies the skinned vertices back (instance-major).
    pub fn read(&self, gpu: &Gpu, job: &SkinJob) -> Result<Vec<OutVertex>, RenderError> {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("readback"),
            });
        enc.copy_buffer_to_buffer(&job.output, 0, &job.readback, 0, job.output.size());
        gpu.queue.submit([enc.finish()]);
        let bytes = gpu.read_buffer(&job.readback)?;
        let n = (job.count * job.instances) as usize;
        Ok(bytemuck::cast_slice::<u8, OutVertex>(&bytes)[..n].to_vec())
    }
}

impl OutVertex {
    /// The position as a `Vec3`.
    pub fn pos(&self) -> Vec3 {
        Vec4::from(self.position).truncate()
    }
}
