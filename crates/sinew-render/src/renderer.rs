//! The renderer: pipelines, a model's GPU resources, and drawing a posed frame to an image.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use sinew::{Frame, Handedness, Model};
use wgpu::util::DeviceExt;

use crate::gpu::{Gpu, RenderError};
use crate::pipelines::Pipelines;
use crate::scene::{Camera, SceneUniform, scene_uniform};
use crate::target::Target;
use crate::texture::{self, Textures};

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

    /// Uploads a model. `textures` maps material map names to decoded images; a name without
    /// an image, or whose image the adapter cannot hold, is drawn with the material colour
    /// (and named in [`ModelGpu::warnings`]). Each distinct image is uploaded once.
    pub fn upload(&self, model: &Model, textures: &Textures) -> Result<ModelGpu, RenderError> {
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        let mut warnings = Vec::new();
        let mut views: HashMap<(usize, bool), Option<wgpu::TextureView>> = HashMap::new();
        let mut view = |name: &Option<String>, srgb: bool, warnings: &mut Vec<String>| {
            let name = name.as_ref()?;
            let img = textures.get(name)?;
            views
                .entry((std::sync::Arc::as_ptr(img) as usize, srgb))
                .or_insert_with(|| match texture::upload(device, queue, img, srgb, name) {
                    Ok(v) => Some(v),
                    Err(e) => {
                        warnings.push(format!("{e}; using the material colour"));
                        None
                    }
                })
                .clone()
        };
        let mut meshes = Vec::new();
        let mut uploaded: HashMap<[usize; 8], (wgpu::Buffer, wgpu::Buffer)> = HashMap::new();
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for mesh in &model.meshes {
            let n = mesh.vertex_count();
            if n == 0 || mesh.indices.is_empty() {
                warnings.push(format!(
                    "mesh '{}' has no triangles: nothing to draw",
                    mesh.name
                ));
                meshes.push(None);
                continue;
            }
            let skinned = gpu_skinned(mesh)?;
            for p in &mesh.positions {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
            // Meshes sharing their arrays (one glTF mesh placed at many nodes) share the
            // vertex and index buffers too: uploaded once.
            let key = [
                mesh.positions.id(),
                mesh.normals.id(),
                mesh.uvs.id(),
                mesh.tangents.id(),
                mesh.joints.id(),
                mesh.weights.id(),
                mesh.indices.id(),
                skinned as usize,
            ];
            let (vertices, indices) = uploaded
                .entry(key)
                .or_insert_with(|| {
                    let verts = gpu_vertices(mesh, skinned);
                    (
                        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("vertices"),
                            contents: bytemuck::cast_slice(&verts),
                            usage: wgpu::BufferUsages::VERTEX,
                        }),
                        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("indices"),
                            contents: bytemuck::cast_slice(&mesh.indices),
                            usage: wgpu::BufferUsages::INDEX,
                        }),
                    )
                })
                .clone();
            let palette_len = if skinned {
                model.skins[mesh.skin.unwrap_or(0)].joints.len()
            } else {
                1
            };
            if !self.storage_palette && palette_len > UNIFORM_PALETTE_JOINTS {
                return Err(RenderError::Model(format!(
                    "mesh '{}': {palette_len} joints do not fit the uniform palette ({UNIFORM_PALETTE_JOINTS})",
                    mesh.name
                )));
            }
            let palette_bytes = if self.storage_palette {
                palette_len.max(1) * 64
            } else {
                UNIFORM_PALETTE_JOINTS * 64
            };
            let usage = if self.storage_palette {
                wgpu::BufferUsages::STORAGE
            } else {
                wgpu::BufferUsages::UNIFORM
            };
            let palette = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("palette"),
                size: palette_bytes as u64,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let palette_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("palette"),
                layout: &self.pipes.palette_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: palette.as_entire_binding(),
                }],
            });
            let subsets = mesh.draw_subsets();
            let mut draws = Vec::new();
            for s in subsets.iter() {
                let mat = model.materials.get(s.material).cloned().unwrap_or_default();
                let metal = mat.metallic.clamp(0.0, 1.0);
                let base = mat.diffuse;
                let r0 = mat.fresnel_r0.lerp(base.truncate(), metal);
                let dview = view(&mat.diffuse_map, true, &mut warnings);
                let nview = view(&mat.normal_map, false, &mut warnings);
                // 2: a two-channel BC5 normal map sampled as is (the shader rebuilds z).
                let two_channel = mat
                    .normal_map
                    .as_ref()
                    .and_then(|n| textures.get(n))
                    .is_some_and(|img| {
                        let img: &texture::Image = img;
                        matches!(img.bc, Some((5, _))) && texture::uses_bc(device, img)
                    });
                let normal_flag = if nview.is_none() {
                    0.0
                } else if two_channel {
                    2.0
                } else {
                    1.0
                };
                let u = MaterialUniform {
                    diffuse: (base.truncate() * (1.0 - metal * 0.8))
                        .extend(base.w)
                        .to_array(),
                    fresnel_r0: r0.extend(mat.roughness.clamp(0.0, 1.0)).to_array(),
                    flags: [
                        dview.is_some() as u32 as f32,
                        normal_flag,
                        (model.handedness == Handedness::Right) as u32 as f32,
                        if mat.alpha_clip {
                            mat.alpha_cutoff
                        } else {
                            0.0
                        },
                    ],
                    model: Mat4::IDENTITY.to_cols_array(),
                };
                let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("material"),
                    contents: bytemuck::bytes_of(&u),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("material"),
                    layout: &self.pipes.material_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: ubuf.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(
                                dview.as_ref().unwrap_or(&self.white),
                            ),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::TextureView(
                                nview.as_ref().unwrap_or(&self.flat_normal),
                            ),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: wgpu::BindingResource::Sampler(&self.sampler),
                        },
                    ],
                });
                draws.push((3 * s.face_start, 3 * s.face_count, group));
            }
            meshes.push(Some(MeshGpu {
                vertices,
                indices,
                palette,
                palette_group,
                palette_len,
                draws,
            }));
        }
        // Bone overlay: joints of any skin (all bones when there is no skin), each linked to
        // its nearest drawn ancestor.
        let bones = model.skeleton.len();
        let mut drawn = vec![model.skins.is_empty(); bones];
        for s in &model.skins {
            for j in &s.joints {
                drawn[*j] = true;
            }
        }
        let bone_links: Vec<(usize, Option<usize>)> = (0..bones)
            .filter(|b| drawn[*b])
            .map(|b| {
                let mut p = model.skeleton.parents[b];
                while let Some(q) = p {
                    if drawn[q] {
                        break;
                    }
                    p = model.skeleton.parents[q];
                }
                (b, p)
            })
            .collect();
        let line_capacity = bone_links.len() * 8;
        let lines = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bone lines"),
            size: (line_capacity.max(2) * size_of::<LineVertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(ModelGpu {
            meshes,
            front_ccw: model.handedness == Handedness::Right,
            lines,
            line_capacity,
            bone_links,
            size: (hi - lo).max_element().max(1e-6),
            warnings,
        })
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

/// Whether the GPU skins `mesh` with its palette (`false`: a rigid mesh, drawn with a
/// one-matrix palette). The GPU paths blend 4 influences: meshes with more are refused
/// rather than skinned with some influences dropped.
pub(crate) fn gpu_skinned(mesh: &sinew::Mesh) -> Result<bool, RenderError> {
    if !mesh.extra_joints.is_empty() {
        return Err(RenderError::Model(format!(
            "mesh '{}' has more than 4 influences per vertex: the GPU paths blend 4",
            mesh.name
        )));
    }
    Ok(mesh.skin.is_some() && mesh.is_skinned())
}

/// Joint indices and weights of vertex `v` as the GPU reads them; rigid meshes bind every
/// vertex to joint 0 (their node's matrix) with weight 1.
pub(crate) fn influences(mesh: &sinew::Mesh, skinned: bool, v: usize) -> ([u32; 4], [f32; 4]) {
    if skinned {
        (mesh.joints[v].map(u32::from), mesh.weights[v])
    } else {
        ([0; 4], [1.0, 0.0, 0.0, 0.0])
    }
}

/// The vertices of `mesh` as the skinning vertex shader reads them (face normals where the
/// mesh has none).
fn gpu_vertices(mesh: &sinew::Mesh, skinned: bool) -> Vec<GpuVertex> {
    let n = mesh.vertex_count();
    let computed;
    let normals: &[Vec3] = if mesh.normals.len() == n {
        &mesh.normals
    } else {
        computed = face_normals(mesh);
        &computed
    };
    (0..n)
        .map(|v| {
            let (joints, weights) = influences(mesh, skinned, v);
            GpuVertex {
                position: mesh.positions[v].to_array(),
                normal: normals[v].to_array(),
                uv: mesh.uvs.get(v).map_or([0.0; 2], |u| u.to_array()),
                tangent: mesh.tangents.get(v).map_or([0.0; 4], |t| t.to_array()),
                joints,
                weights,
            }
        })
        .collect()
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

/// Area-weighted vertex normals from the triangles (for meshes that have none).
fn face_normals(mesh: &sinew::Mesh) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; mesh.vertex_count()];
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.positions[i as usize]);
        let f = (b - a).cross(c - a);
        for i in t {
            n[*i as usize] += f;
        }
    }
    n.iter().map(|v| v.normalize_or(Vec3::Y)).collect()
}
