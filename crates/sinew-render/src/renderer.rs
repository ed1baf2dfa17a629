//! The renderer: pipelines, a model's GPU resources, and drawing a posed frame to an image.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use sinew::{Character, Model};

use crate::gpu::{Gpu, RenderError};
use crate::instances::{BlockLayout, HEADER, SLOT};
use crate::pipelines::{Pipelines, UNIFORM_BLOCK_VEC4S};
use crate::scene::{Camera, SceneUniform, scene_uniform};
use crate::target::Target;

mod instances;
mod timer;
mod upload;
use crate::texture;
pub(crate) use upload::{gpu_skinned, influences, mesh_constants};

/// The colour format the renderer's pipelines draw into (a target of your own for
/// [`Renderer::encode`] must have it).
pub const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The depth-stencil format the renderer's pipelines use (the planar shadow needs stencil).
pub const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
/// MSAA samples wanted; fewer where the adapter cannot render them ([`Gpu::sample_count`]).
const SAMPLES: u32 = 4;
/// Joints one instance block holds in a uniform buffer (used where vertex shaders cannot
/// read storage), over all of a model's skins.
pub const UNIFORM_PALETTE_JOINTS: usize = ((UNIFORM_BLOCK_VEC4S - HEADER) / SLOT) as usize;

/// One vertex as the skinning vertex shader reads it (128 bytes): up to 8 influences and a
/// colour multiplying the material's.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuVertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    tangent: [f32; 4],
    joints: [u32; 4],
    weights: [f32; 4],
    joints1: [u32; 4],
    weights1: [f32; 4],
    color: [f32; 4],
}

/// A mesh's constants for `deform.wgsl` (its `MeshInfo`).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct MeshInfo {
    pub stride: u32,
    pub palette_base: u32,
    pub morph_base: u32,
    pub flags: u32,
    pub vertex_count: u32,
    pub tex_width: u32,
    pub pad: [u32; 2],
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
    /// This end of the segment (world space).
    position: [f32; 3],
    /// Pixels across: the quad's half-width is half of it.
    width: f32,
    /// The other end (world space); equal to `position` for a joint's square.
    other: [f32; 3],
    /// Which corner: x along the segment's side (±1), y along it (±1, squares only).
    side: [f32; 2],
    color: [f32; 4],
}

/// Bone overlay colours: segments, joints, their dark outline, and the selected bone.
const BONE_COLOR: [f32; 4] = [1.0, 0.78, 0.1, 1.0];
const JOINT_COLOR: [f32; 4] = [1.0, 1.0, 1.0, 1.0];
const OUTLINE_COLOR: [f32; 4] = [0.02, 0.02, 0.03, 1.0];
const SELECTED_COLOR: [f32; 4] = [0.2, 0.95, 1.0, 1.0];
/// Overlay vertices per drawn bone: its segment and its joint, each a quad (6 vertices)
/// drawn twice (outline, then colour).
pub(crate) const LINE_VERTICES_PER_BONE: usize = 24;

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
    /// Background colour: sRGB-encoded red, green, blue and a straight alpha (0: a
    /// transparent picture, whose read-back pixels carry straight alpha for PNG).
    pub background: [f32; 4],
}

/// The default background (sRGB): a dark blue-grey.
pub const BACKGROUND: [f32; 4] = [0.174, 0.186, 0.221, 1.0];

/// An sRGB-encoded component in linear light.
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Undoes the resolve's premultiplication where the background was (partly) transparent:
/// edge pixels averaged with clear samples of alpha 0 get their colour back.
fn straight_alpha(img: &mut image::RgbaImage) {
    for p in img.pixels_mut() {
        let a = p.0[3] as u32;
        if a > 0 && a < 255 {
            for c in &mut p.0[..3] {
                *c = ((*c as u32 * 255 + a / 2) / a).min(255) as u8;
            }
        }
    }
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
            background: BACKGROUND,
        }
    }
}

/// One mesh on the GPU (`None` in [`ModelGpu::meshes`] for a mesh with nothing to draw).
struct MeshGpu {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// Its `MeshInfo` uniform.
    info: wgpu::Buffer,
    /// Its morph target offsets (a 1×1 placeholder without targets).
    morph: wgpu::TextureView,
    /// The deform bind group over the model's instance buffer.
    group: wgpu::BindGroup,
    /// (first index, index count, material bind group)
    draws: Vec<(u32, u32, wgpu::BindGroup)>,
}

/// A model on the GPU: meshes and materials uploaded once, and the per-instance blocks
/// (palettes, world transforms, morph weights) of as many instances as were last updated.
pub struct ModelGpu {
    meshes: Vec<Option<MeshGpu>>,
    /// Where each part of an instance's block lies.
    pub(crate) layout: BlockLayout,
    /// The instance blocks.
    instances: wgpu::Buffer,
    /// Instances the buffer holds.
    capacity: u32,
    /// Bytes from one instance's block to the next.
    instance_bytes: u64,
    /// Instances drawn.
    count: std::cell::Cell<u32>,
    front_ccw: bool,
    lines: wgpu::Buffer,
    line_capacity: usize,
    /// Bones drawn by the overlay and the bone each connects to.
    bone_links: Vec<(usize, Option<usize>)>,
    /// What the upload left out (textures the adapter refused, empty meshes), for the caller
    /// to report.
    pub warnings: Vec<String>,
}

impl ModelGpu {
    /// The bones the overlay draws (skin joints; every bone of a model without skins), in
    /// skeleton order: what a click in the view can pick.
    pub fn overlay_bones(&self) -> impl Iterator<Item = usize> + '_ {
        self.bone_links.iter().map(|l| l.0)
    }
}

/// Pipelines and shared resources; draws [`ModelGpu`]s posed by a [`Character`].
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
    /// Times the 3D view's pass on the GPU, where the adapter has timestamp queries.
    timer: Option<timer::PassTimer>,
    /// The bone the overlay highlights.
    highlight: Option<usize>,
    blocks_scratch: Vec<glam::Vec4>,
    no_morph: wgpu::TextureView,
    mipmaps: bool,
}

pub(crate) fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 9] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4, 4 => Uint32x4, 5 => Float32x4, 6 => Uint32x4, 7 => Float32x4, 8 => Float32x4];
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
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let white = texture::solid(device, &gpu.queue, [255; 4], true);
        let no_morph = texture::placeholder_rgba32f(device);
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
            timer: timer::PassTimer::new(&gpu),
            highlight: None,
            blocks_scratch: Vec::new(),
            no_morph,
            mipmaps: true,
            gpu,
        })
    }

    /// Whether uploads build mip chains (on by default: textures the file gives no mips
    /// get generated ones). Off uploads level 0 only (for comparisons).
    pub fn set_mipmaps(&mut self, on: bool) {
        self.mipmaps = on;
    }

    /// True when the wireframe view is available.
    pub fn has_wireframe(&self) -> bool {
        self.pipes.wire.is_some()
    }

    /// The MSAA sample count the pipelines were made for (targets given to
    /// [`Renderer::encode`] must have it).
    pub fn sample_count(&self) -> u32 {
        self.samples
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

    /// Writes one instance, `frame` (posed `model`) at the origin, and the bone lines into
    /// `gpu`'s buffers; draws will show that one instance.
    pub fn update(&mut self, gpu: &ModelGpu, model: &Model, frame: &Character) {
        let mut block = std::mem::take(&mut self.blocks_scratch);
        block.clear();
        block.resize(gpu.layout.stride as usize, glam::Vec4::ZERO);
        gpu.layout.write(model, frame, Mat4::IDENTITY, &mut block);
        self.gpu
            .queue
            .write_buffer(&gpu.instances, 0, bytemuck::cast_slice(&block));
        self.blocks_scratch = block;
        gpu.count.set(1);
        self.update_lines(gpu, frame);
    }

    /// The GPU time of the last offscreen draw's render pass in milliseconds (skinning runs
    /// in its vertex shader), where the adapter has timestamp queries; waits for the draw.
    pub fn last_draw_gpu_ms(&self) -> Option<f32> {
        self.timer.as_ref()?.read_ms(&self.gpu)
    }

    /// Marks bone `bone` (or none) to be drawn in the overlay's highlight colour.
    pub fn set_highlight(&mut self, bone: Option<usize>) {
        self.highlight = bone;
    }

    pub(crate) fn update_lines(&mut self, gpu: &ModelGpu, frame: &Character) {
        let queue = &self.gpu.queue;
        // Reused between frames: no allocation once it has grown to the model's size.
        let mut v = std::mem::take(&mut self.lines_scratch);
        v.clear();
        // A screen-space quad from `a` to `b` (a square at `a` when they are equal).
        let quad = |v: &mut Vec<LineVertex>, a: Vec3, b: Vec3, width: f32, color: [f32; 4]| {
            let corner = |at: Vec3, other: Vec3, side: [f32; 2]| LineVertex {
                position: at.to_array(),
                width,
                other: other.to_array(),
                side,
                color,
            };
            let (a0, a1) = (corner(a, b, [1.0, -1.0]), corner(a, b, [-1.0, -1.0]));
            let (b0, b1) = (corner(b, a, [-1.0, 1.0]), corner(b, a, [1.0, 1.0]));
            v.extend([a0, a1, b0, a1, b1, b0]);
        };
        // Outlines first, over the whole skeleton, then the colours on top.
        for pass in 0..2 {
            for &(b, p) in &gpu.bone_links {
                let at = frame.to_root[b].w_axis.truncate();
                // The selected bone: its joint and the segments it moves (to its children).
                let (joint_on, segment_on) = (
                    self.highlight == Some(b),
                    p.is_some() && self.highlight == p,
                );
                let pick = |on: bool, normal: [f32; 4]| match (pass, on) {
                    (0, _) => OUTLINE_COLOR,
                    (_, true) => SELECTED_COLOR,
                    _ => normal,
                };
                let grow = if pass == 0 { 3.0 } else { 0.0 };
                if let Some(p) = p {
                    let from = frame.to_root[p].w_axis.truncate();
                    let w = if segment_on { 5.0 } else { 3.0 };
                    quad(&mut v, from, at, w + grow, pick(segment_on, BONE_COLOR));
                }
                let w = if joint_on { 11.0 } else { 7.0 };
                quad(&mut v, at, at, w + grow, pick(joint_on, JOINT_COLOR));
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
                    load: wgpu::LoadOp::Clear({
                        // Premultiplied, in linear light (the target is sRGB).
                        let [r, g, b, a] = opts.background.map(|c| c.clamp(0.0, 1.0));
                        wgpu::Color {
                            r: (srgb_to_linear(r) * a) as f64,
                            g: (srgb_to_linear(g) * a) as f64,
                            b: (srgb_to_linear(b) * a) as f64,
                            a: a as f64,
                        }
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
            timestamp_writes: self.timer.as_ref().map(timer::PassTimer::writes),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.scene_group, &[]);
        if opts.ground && !opts.facing_debug {
            pass.set_pipeline(&self.pipes.ground);
            pass.draw(0..6, 0..1);
            pass.set_pipeline(&self.pipes.shadow);
            pass.set_stencil_reference(0);
            draw_meshes(&mut pass, gpu, self.storage_palette);
        }
        let pipes = match (&self.pipes.wire, opts.wireframe) {
            (Some(w), true) => w,
            _ => &self.pipes.skinned,
        };
        pass.set_pipeline(&pipes[if gpu.front_ccw { 0 } else { 1 }]);
        draw_meshes(&mut pass, gpu, self.storage_palette);
        if opts.skeleton && line_count > 0 {
            pass.set_pipeline(&self.pipes.lines);
            pass.set_vertex_buffer(0, gpu.lines.slice(..));
            pass.draw(0..line_count, 0..1);
        }
    }

    /// Writes the scene uniform for `camera` over the bounds `lo..hi`.
    pub fn set_scene(
        &self,
        camera: &Camera,
        size: (u32, u32),
        lo: Vec3,
        hi: Vec3,
        facing_debug: bool,
    ) {
        let u = scene_uniform(camera, size, lo, hi, facing_debug);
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
        frame: &Character,
        camera: &Camera,
        bounds: (Vec3, Vec3),
        opts: &RenderOptions,
    ) -> &wgpu::TextureView {
        self.update(gpu, model, frame);
        self.draw_offscreen(gpu, camera, bounds, opts)
    }

    /// Draws `gpu` as last updated (one instance by [`Renderer::update`], or many by
    /// [`Renderer::update_instances`]) into the renderer's own target; see
    /// [`Renderer::render_offscreen`].
    pub fn draw_offscreen(
        &mut self,
        gpu: &ModelGpu,
        camera: &Camera,
        bounds: (Vec3, Vec3),
        opts: &RenderOptions,
    ) -> &wgpu::TextureView {
        let (w, h) = (opts.width.max(1), opts.height.max(1));
        self.set_scene(camera, (w, h), bounds.0, bounds.1, opts.facing_debug);
        let line_count = (gpu
            .bone_links
            .iter()
            .map(|l| if l.1.is_some() { 24 } else { 12 })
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
        if let Some(timer) = &self.timer {
            timer.resolve(&mut enc);
        }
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
            .ok_or(RenderError::NothingRendered)?
            .read(&self.gpu)
    }

    /// Draws every instance of `gpu` as last [`Renderer::update_instances`]d to an RGBA8
    /// image (sRGB).
    pub fn render_instances(
        &mut self,
        gpu: &ModelGpu,
        camera: &Camera,
        bounds: (Vec3, Vec3),
        opts: &RenderOptions,
    ) -> Result<image::RgbaImage, RenderError> {
        self.draw_offscreen(gpu, camera, bounds, opts);
        let mut img = self.read_target()?;
        if opts.background[3] < 1.0 {
            straight_alpha(&mut img);
        }
        Ok(img)
    }

    /// Renders `frame` of `model` (uploaded as `gpu`) to an RGBA8 image (sRGB).
    pub fn render(
        &mut self,
        gpu: &ModelGpu,
        model: &Model,
        frame: &Character,
        camera: &Camera,
        bounds: (Vec3, Vec3),
        opts: &RenderOptions,
    ) -> Result<image::RgbaImage, RenderError> {
        self.render_offscreen(gpu, model, frame, camera, bounds, opts);
        let mut img = self.read_target()?;
        if opts.background[3] < 1.0 {
            straight_alpha(&mut img);
        }
        Ok(img)
    }
}

/// Draws every subset of every mesh for every instance with the pipeline already set
/// (groups 1 and 2 per draw): one instanced draw per subset from storage blocks, or one
/// draw per instance at its uniform block's offset.
fn draw_meshes(pass: &mut wgpu::RenderPass<'_>, gpu: &ModelGpu, storage: bool) {
    let n = gpu.count.get();
    for m in gpu.meshes.iter().flatten() {
        pass.set_vertex_buffer(0, m.vertices.slice(..));
        pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (first, count, group) in &m.draws {
            pass.set_bind_group(1, group, &[]);
            if storage {
                pass.set_bind_group(2, &m.group, &[]);
                pass.draw_indexed(*first..first + count, 0, 0..n);
            } else {
                for i in 0..n {
                    pass.set_bind_group(2, &m.group, &[(i as u64 * gpu.instance_bytes) as u32]);
                    pass.draw_indexed(*first..first + count, 0, 0..1);
                }
            }
        }
    }
}
