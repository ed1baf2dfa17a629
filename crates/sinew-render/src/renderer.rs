//! The renderer: pipelines, a model's GPU resources, and drawing a posed frame to an image.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use sinew::{Frame, Model};

use crate::gpu::{Gpu, RenderError};
use crate::pipelines::Pipelines;
use crate::scene::{Camera, SceneUniform, scene_uniform};
use crate::target::Target;

mod upload;
use crate::texture;
pub(crate) use upload::{gpu_skinned, influences};

pub(crate) const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub(crate) const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
/// MSAA samples wanted; fewer where the adapter cannot render them ([`Gpu::sample_count`]).
const SAMPLES: u32 = 4;
/// Joints a uniform-buffer palette holds (used where vertex shaders cannot read storage).
pub const UNIFORM_PALETTE_JOINTS: usize = 256;

/// One vertex as the skinning vertex shader reads it (80 bytes).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuVertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    tangent: [f32; 4],
    joints: [u32; 4],
    weights: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct MaterialUniform {
    diffuse: [f32; 4],
    fresnel_r0: [f32; 4],
    flags: [f32; 4],
    model: [f32; 16],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct LineVertex {
    position: [f32; 3],
    color: [f32; 4],
}

/// What to draw and how big.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Draw the bone overlay.
    pub skeleton: bool,
    /// Draw the ground plane and the shadow.
    pub ground: bool,
    /// Colour each pixel by whether its surface faces the eye (green) or not (red); for tests.
    pub facing_debug: bool,
    /// Draw triangle edges only (where the adapter supports line polygon mode).
    pub wireframe: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 800,
            height: 800,
            wireframe: false,
            skeleton: false,
            ground: true,
            facing_debug: false,
        }
    }
}

/// One mesh on the GPU (`None` in [`ModelGpu::meshes`] for a mesh with nothing to draw).
struct MeshGpu {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    palette: wgpu::Buffer,
    palette_group: wgpu::BindGroup,
    palette_len: usize,
    /// (first index, index count, material bind group)
    draws: Vec<(u32, u32, wgpu::BindGroup)>,
}

/// A model's meshes, materials and palettes on the GPU.
pub struct ModelGpu {
    meshes: Vec<Option<MeshGpu>>,
    front_ccw: bool,
    lines: wgpu::Buffer,
    line_capacity: usize,
    /// Bones drawn by the overlay and the bone each connects to.
    bone_links: Vec<(usize, Option<usize>)>,
    size: f32,
    /// What the upload left out (textures the adapter refused, empty meshes), for the caller
    /// to report.
    pub warnings: Vec<String>,
}

/// Pipelines and shared resources; draws [`ModelGpu`]s posed by a [`Frame`].
pub struct Renderer {
    /// The device in use.
    pub gpu: Gpu,
    pipes: Pipelines,
    scene: wgpu::Buffer,
    scene_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    white: wgpu::TextureView,
    flat_normal: wgpu::TextureView,
    storage_palette: bool,
    samples: u32,
    target: Option<Target>,
    lines_scratch: Vec<LineVertex>,
}

pub(crate) fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4, 4 => Uint32x4, 5 => Float32x4];
    wgpu::VertexBufferLayout {
        array_stride: size_of::<GpuVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRS,
    }
}

impl Renderer {
    /// A renderer on a headless device.
    pub fn headless() -> Result<Self, RenderError> {
        Self::new(Gpu::headless()?)
    }

    /// A renderer on `gpu`.
    pub fn new(gpu: Gpu) -> Result<Self, RenderError> {
        let storage = gpu.vertex_storage();
        Self::with_palette(gpu, storage)
    }

    /// A renderer on `gpu` that keeps palettes in uniform buffers (at most
    /// [`UNIFORM_PALETTE_JOINTS`] joints), the path for adapters whose vertex shaders cannot
    /// read storage buffers.
    pub fn with_uniform_palette(gpu: Gpu) -> Result<Self, RenderError> {
        Self::with_palette(gpu, false)
    }

    fn with_palette(gpu: Gpu, storage_palette: bool) -> Result<Self, RenderError> {
        let samples = gpu.sample_count(SAMPLES, &[COLOR, DEPTH]);
        let device = &gpu.device;
        let pipes = Pipelines::new(device, storage_palette, samples);
        let scene = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene"),
            size: size_of::<SceneUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let scene_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &pipes.scene_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: scene.as_entire_binding(),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let white = texture::solid(device, &gpu.queue, [255; 4], true);
        let flat_normal = texture::solid(device, &gpu.queue, [128, 128, 255, 255], false);
        Ok(Self {
            pipes,
            scene,
            scene_group,
            sampler,
            white,
            flat_normal,
            storage_palette,
            samples,
            target: None,
            lines_scratch: Vec::new(),
            gpu,
        })
    }

    /// True when the wireframe view is available.
    pub fn has_wireframe(&self) -> bool {
        self.pipes.wire.is_some()
    }

    /// True when palettes are read from storage buffers in the vertex shader.
    pub fn uses_storage_palette(&self) -> bool {
        self.storage_palette
    }

    fn target(&mut self, w: u32, h: u32) -> &Target {
        if self.target.as_ref().is_none_or(|t| t.size != (w, h)) {
            self.target = Some(Target::new(&self.gpu, w, h, self.samples));
        }
        self.target.as_ref().expect("set above")
    }

    /// Writes the palettes and bone lines of `frame` (posed `model`) into `gpu`'s buffers.
    pub fn update(&mut self, gpu: &ModelGpu, model: &Model, frame: &Frame) {
        let queue = &self.gpu.queue;
        for (mesh, mg) in model.meshes.iter().zip(&gpu.meshes) {
            let Some(mg) = mg else { continue };
            match mesh.skin.filter(|_| mesh.is_skinned()) {
                // Model-space skinning matrices (jointWorld * IBM): the mesh node's own
                // transform does not apply to a skinned mesh.
                Some(s) => queue.write_buffer(
                    &mg.palette,
                    0,
                    bytemuck::cast_slice(&frame.palettes[s][..mg.palette_len]),
                ),
                None => {
                    let m = mesh.node.map_or(Mat4::IDENTITY, |n| frame.model[n]);
                    queue.write_buffer(&mg.palette, 0, bytemuck::bytes_of(&m));
                }
            }
        }
        let s = gpu.size * 0.012;
        // Reused between frames: no allocation once it has grown to the model's size.
        let mut v = std::mem::take(&mut self.lines_scratch);
        v.clear();
        for &(b, p) in &gpu.bone_links {
            let at = frame.model[b].w_axis.truncate();
            if let Some(p) = p {
                let from = frame.model[p].w_axis.truncate();
                v.push(LineVertex {
                    position: from.to_array(),
                    color: [1.0, 0.85, 0.1, 1.0],
                });
                v.push(LineVertex {
                    position: at.to_array(),
                    color: [1.0, 0.85, 0.1, 1.0],
                });
            }
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                v.push(LineVertex {
                    position: (at - axis * s).to_array(),
                    color: [1.0, 1.0, 1.0, 1.0],
                });
                v.push(LineVertex {
                    position: (at + axis * s).to_array(),
                    color: [1.0, 1.0, 1.0, 1.0],
                });
            }
        }
        v.truncate(gpu.line_capacity);
        queue.write_buffer(&gpu.lines, 0, bytemuck::cast_slice(&v));
        self.lines_scratch = v;
    }

    /// Encodes the draw of `gpu` (already [`Renderer::update`]d) into `view` / `depth`.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
        gpu: &ModelGpu,
        opts: &RenderOptions,
        line_count: u32,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.16 * 0.16,
                        g: 0.17 * 0.17,
                        b: 0.2 * 0.2,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0),
                    store: wgpu::StoreOp::Discard,
                }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.scene_group, &[]);
        if opts.ground && !opts.facing_debug {
            pass.set_pipeline(&self.pipes.ground);
            pass.draw(0..6, 0..1);
            pass.set_pipeline(&self.pipes.shadow);
            pass.set_stencil_reference(0);
            draw_meshes(&mut pass, gpu);
        }
        let pipes = match (&self.pipes.wire, opts.wireframe) {
            (Some(w), true) => w,
            _ => &self.pipes.skinned,
        };
        pass.set_pipeline(&pipes[if gpu.front_ccw { 0 } else { 1 }]);
        draw_meshes(&mut pass, gpu);
        if opts.skeleton && line_count > 0 {
            pass.set_pipeline(&self.pipes.lines);
            pass.set_vertex_buffer(0, gpu.lines.slice(..));
            pass.draw(0..line_count, 0..1);
        }
    }

    /// Writes the scene uniform for `camera` over the bounds `lo..hi`.
    pub fn set_scene(&self, camera: &Camera, aspect: f32, lo: Vec3, hi: Vec3, facing_debug: bool) {
        let u = scene_uniform(camera, aspect, lo, hi, facing_debug);
        self.gpu
            .queue
            .write_buffer(&self.scene, 0, bytemuck::bytes_of(&u));
    }

    /// Renders `frame` of `model` (uploaded as `gpu`) into the renderer's own target and
    /// returns a sampleable view of it whose values are the sRGB-encoded bytes (for UI
    /// toolkits that expect gamma-space images); nothing is read back.
    pub fn render_offscreen(
        &mut self,
        gpu: &ModelGpu,
        model: &Model,
        frame: &Frame,
        camera: &Camera,
        bounds: (Vec3, Vec3),
        opts: &RenderOptions,
    ) -> &wgpu::TextureView {
        let (w, h) = (opts.width.max(1), opts.height.max(1));
        self.update(gpu, model, frame);
        self.set_scene(
            camera,
            w as f32 / h as f32,
            bounds.0,
            bounds.1,
            opts.facing_debug,
        );
        let line_count = (gpu
            .bone_links
            .iter()
            .map(|l| if l.1.is_some() { 8 } else { 6 })
            .sum::<usize>())
        .min(gpu.line_capacity) as u32;
        self.target(w, h);
        let t = self.target.as_ref().expect("made by target()");
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render"),
            });
        let (view, resolve) = match &t.msaa {
            Some(m) => (m, Some(&t.resolve_view)),
            None => (&t.resolve_view, None),
        };
        self.encode(&mut enc, view, resolve, &t.depth, gpu, opts, line_count);
        if let Some(copy) = &t.encoded_copy {
            enc.copy_texture_to_texture(
                t.resolve.as_image_copy(),
                copy.as_image_copy(),
                t.resolve.size(),
            );
        }
        self.gpu.queue.submit([enc.finish()]);
        &t.encoded_view
    }

    /// Reads the last offscreen picture back as an RGBA8 image.
    pub fn read_target(&self) -> Result<image::RgbaImage, RenderError> {
        self.target
            .as_ref()
            .ok_or_else(|| RenderError::Readback("nothing rendered yet".into()))?
            .read(&self.gpu)
    }

    /// Renders `frame` of `model` (uploaded as `gpu`) to an RGBA8 image (sRGB).
    pub fn render(
        &mut self,
        gpu: &ModelGpu,
        model: &Model,
        frame: &Frame,
        camera: &Camera,
        bounds: (Vec3, Vec3),
        opts: &RenderOptions,
    ) -> Result<image::RgbaImage, RenderError> {
        self.render_offscreen(gpu, model, frame, camera, bounds, opts);
        self.read_target()
    }
}

/// Draws every subset of every mesh with the pipeline already set (groups 1 and 2 per draw).
fn draw_meshes(pass: &mut wgpu::RenderPass<'_>, gpu: &ModelGpu) {
    for m in gpu.meshes.iter().flatten() {
        pass.set_bind_group(2, &m.palette_group, &[]);
        pass.set_vertex_buffer(0, m.vertices.slice(..));
        pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (first, count, group) in &m.draws {
            pass.set_bind_group(1, group, &[]);
            pass.draw_indexed(*first..first + count, 0, 0..1);
        }
    }
}
