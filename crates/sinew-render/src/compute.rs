//! Skinning in a compute pass: a model's meshes for many instances per dispatch, each posed
//! by its [`Character`] (linear or dual-quaternion blending, up to 8 influences, morph targets)
//! and placed by its world transform, the same `deform.wgsl` the vertex shader runs. The
//! output stays on the GPU for drawing ([`SkinJob::output`]) or comes back to check the GPU
//! against the CPU ([`ComputeSkinner::read`]).

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use sinew::{Character, Model};
use wgpu::util::DeviceExt;

use crate::gpu::{Gpu, RenderError};
use crate::instances::BlockLayout;
use crate::pipelines::{deform_layout, deform_source};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct InVertex {
    position: [f32; 4],
    normal: [f32; 4],
    tangent: [f32; 4],
    joints: [u32; 4],
    weights: [f32; 4],
    joints1: [u32; 4],
    weights1: [f32; 4],
}

/// One deformed vertex as the compute pass writes it (world space of its instance).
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
    instances: u32,
    pad: [u32; 2],
}

/// The compute skinning pipeline.
pub struct ComputeSkinner {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    deform: wgpu::BindGroupLayout,
    no_morph: wgpu::TextureView,
}

/// One mesh of a [`SkinJob`].
struct MeshJob {
    mesh: usize,
    count: u32,
    output: wgpu::Buffer,
    groups: [wgpu::BindGroup; 2],
}

/// Buffers for deforming a model's meshes for `instances` instances per dispatch.
pub struct SkinJob {
    /// Instances per dispatch.
    pub instances: u32,
    layout: BlockLayout,
    blocks: wgpu::Buffer,
    meshes: Vec<MeshJob>,
    scratch: Vec<Vec4>,
}

impl SkinJob {
    /// The output of mesh `mesh` (a model mesh index): `instances × vertices` [`OutVertex`]s,
    /// instance-major, usable as a vertex buffer; `None` for a mesh without vertices.
    pub fn output(&self, mesh: usize) -> Option<&wgpu::Buffer> {
        self.meshes
            .iter()
            .find(|m| m.mesh == mesh)
            .map(|m| &m.output)
    }

    /// Bytes the pass reads and writes per dispatch (bind-pose vertices once per instance,
    /// the blocks, the output), the floor its time is compared against.
    pub fn bytes_moved(&self) -> u64 {
        let v: u64 = self.meshes.iter().map(|m| m.count as u64).sum();
        let per_vertex = (size_of::<InVertex>() + size_of::<OutVertex>()) as u64;
        v * self.instances as u64 * per_vertex + self.blocks.size()
    }
}

impl ComputeSkinner {
    /// Builds the pipeline.
    pub fn new(gpu: &Gpu) -> Self {
        let device = &gpu.device;
        let src = format!(
            "{}\n{}",
            deform_source(true, 1),
            include_str!("shaders/compute_skin.wgsl")
        );
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("compute skin"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let buffer = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("compute skin"),
            entries: &[
                buffer(0, wgpu::BufferBindingType::Storage { read_only: true }),
                buffer(1, wgpu::BufferBindingType::Storage { read_only: false }),
                buffer(2, wgpu::BufferBindingType::Uniform),
            ],
        });
        let deform = deform_layout(device, true, wgpu::ShaderStages::COMPUTE);
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compute skin"),
            bind_group_layouts: &[Some(&layout), Some(&deform)],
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
        let no_morph = crate::texture::placeholder_rgba32f(device);
        Self {
            pipeline,
            layout,
            deform,
            no_morph,
        }
    }

    /// Uploads `model`'s meshes (every mesh with vertices; rigid ones follow their node) for
    /// `instances` instances per dispatch.
    pub fn prepare(
        &self,
        gpu: &Gpu,
        model: &Model,
        instances: u32,
    ) -> Result<SkinJob, RenderError> {
        let layout = BlockLayout::new(model);
        let blocks = instance_blocks(&gpu.device, &layout, instances)?;
        let mut meshes = Vec::new();
        for (mi, mesh) in model.meshes.iter().enumerate() {
            if mesh.vertex_count() == 0 {
                continue;
            }
            meshes.push(self.prepare_mesh(gpu, &layout, &blocks, instances, mi, mesh)?);
        }
        Ok(SkinJob {
            instances,
            scratch: vec![Vec4::ZERO; (layout.stride * instances) as usize],
            layout,
            blocks,
            meshes,
        })
    }

    /// Mesh `mi`'s job (it has vertices): its bind-pose vertices, its output for `instances`
    /// instances, its constants, and the two bind groups the pass binds for it.
    fn prepare_mesh(
        &self,
        gpu: &Gpu,
        layout: &BlockLayout,
        blocks: &wgpu::Buffer,
        instances: u32,
        mi: usize,
        mesh: &sinew::Mesh,
    ) -> Result<MeshJob, RenderError> {
        let device = &gpu.device;
        let n = mesh.vertex_count();
        let skinned = crate::renderer::gpu_skinned(mesh)?;
        let verts = in_vertices(mesh, skinned);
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
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("deformed"),
            size: out_bytes,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::VERTEX,
            mapped_at_creation: false,
        });
        let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&Params {
                count: n as u32,
                instances,
                pad: [0; 2],
            }),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let (info, morph) = crate::renderer::mesh_constants(
            device,
            &gpu.queue,
            layout,
            mi,
            mesh,
            skinned,
            &self.no_morph,
        )?;
        let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        let g0 = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compute skin"),
            layout: &self.layout,
            entries: &[
                entry(0, vertices.as_entire_binding()),
                entry(1, output.as_entire_binding()),
                entry(2, params.as_entire_binding()),
            ],
        });
        let g1 = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compute deform"),
            layout: &self.deform,
            entries: &[
                entry(0, blocks.as_entire_binding()),
                entry(1, info.as_entire_binding()),
                entry(2, wgpu::BindingResource::TextureView(&morph)),
            ],
        });
        Ok(MeshJob {
            mesh: mi,
            count: n as u32,
            output,
            groups: [g0, g1],
        })
    }

    /// Writes the instances' blocks (`frames[i]` posed `model`, placed by `worlds[i]`; as
    /// many as the job holds) and dispatches the pass for every mesh.
    pub fn dispatch(
        &self,
        gpu: &Gpu,
        job: &mut SkinJob,
        model: &Model,
        frames: &[Character],
        worlds: &[Mat4],
    ) -> Result<(), RenderError> {
        if frames.len() != job.instances as usize || worlds.len() != frames.len() {
            return Err(RenderError::Model(format!(
                "the job skins {} instances: got {} frames and {} world transforms",
                job.instances,
                frames.len(),
                worlds.len()
            )));
        }
        let stride = job.layout.stride as usize;
        for (i, (f, w)) in frames.iter().zip(worlds).enumerate() {
            job.layout
                .write(model, f, *w, &mut job.scratch[i * stride..(i + 1) * stride]);
        }
        gpu.queue
            .write_buffer(&job.blocks, 0, bytemuck::cast_slice(&job.scratch));
        self.encode_and_submit(gpu, job);
        Ok(())
    }

    /// Dispatches the pass again with the blocks already written (for timing).
    pub fn encode_and_submit(&self, gpu: &Gpu, job: &SkinJob) {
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
            for m in &job.meshes {
                pass.set_bind_group(0, &m.groups[0], &[]);
                pass.set_bind_group(1, &m.groups[1], &[]);
                pass.dispatch_workgroups(m.count.div_ceil(64), job.instances, 1);
            }
        }
        gpu.queue.submit([enc.finish()]);
    }

    /// Copies mesh `mesh`'s deformed vertices back (instance-major).
    pub fn read(
        &self,
        gpu: &Gpu,
        job: &SkinJob,
        mesh: usize,
    ) -> Result<Vec<OutVertex>, RenderError> {
        let Some(m) = job.meshes.iter().find(|m| m.mesh == mesh) else {
            return Err(RenderError::Model(format!("mesh {mesh} has no vertices")));
        };
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("deformed readback"),
            size: m.output.size(),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("readback"),
            });
        enc.copy_buffer_to_buffer(&m.output, 0, &readback, 0, m.output.size());
        gpu.queue.submit([enc.finish()]);
        let bytes = gpu.read_buffer(&readback)?;
        Ok(bytemuck::cast_slice::<u8, OutVertex>(&bytes).to_vec())
    }
}

/// The storage buffer of `instances` instances' blocks; an error for no instances or more
/// bytes than a storage binding holds.
fn instance_blocks(
    device: &wgpu::Device,
    layout: &BlockLayout,
    instances: u32,
) -> Result<wgpu::Buffer, RenderError> {
    let block_bytes = layout.stride as u64 * 16 * instances as u64;
    let limits = device.limits();
    if instances == 0 || block_bytes > limits.max_storage_buffer_binding_size {
        return Err(RenderError::Model(format!(
            "{instances} instances need {block_bytes} bytes of palettes (at least one instance, at most {})",
            limits.max_storage_buffer_binding_size
        )));
    }
    Ok(device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instance blocks"),
        size: block_bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    }))
}

/// The bind-pose vertices of `mesh` as the compute pass reads them.
fn in_vertices(mesh: &sinew::Mesh, skinned: bool) -> Vec<InVertex> {
    (0..mesh.vertex_count())
        .map(|v| {
            let (joints, weights, joints1, weights1) =
                crate::renderer::influences(mesh, skinned, v);
            InVertex {
                position: mesh.positions[v].extend(1.0).to_array(),
                normal: mesh
                    .normals
                    .get(v)
                    .map_or([0.0; 4], |x| x.extend(0.0).to_array()),
                tangent: mesh.tangents.get(v).map_or([0.0; 4], |t| t.to_array()),
                joints,
                weights,
                joints1,
                weights1,
            }
        })
        .collect()
}

impl OutVertex {
    /// The position as a `Vec3`.
    pub fn pos(&self) -> Vec3 {
        Vec4::from(self.position).truncate()
    }

    /// The normal as a `Vec3`.
    pub fn nrm(&self) -> Vec3 {
        Vec4::from(self.normal).truncate()
    }
}
