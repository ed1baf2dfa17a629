//! Uploading a model: vertex and index buffers (once per distinct mesh data), a palette
//! buffer per mesh, material uniforms and textures (once per distinct image).

use std::collections::HashMap;

use glam::{Mat4, Vec3};
use sinew::{Handedness, Material, Model};
use wgpu::util::DeviceExt;

use super::{GpuVertex, LineVertex, MaterialUniform, MeshGpu, MeshInfo, ModelGpu, Renderer};
use crate::gpu::RenderError;
use crate::instances::BlockLayout;
use crate::texture::{self, Textures};

impl Renderer {
    /// Uploads a model. `textures` maps material map names to decoded images; a name without
    /// an image, or whose image the adapter cannot hold, is drawn with the material colour
    /// (and named in [`ModelGpu::warnings`]). Each distinct image is uploaded once.
    pub fn upload(&self, model: &Model, textures: &Textures) -> Result<ModelGpu, RenderError> {
        let layout = BlockLayout::new(model);
        let (instances, instance_bytes) = self.instance_buffer(&layout, 1)?;
        let mut up = ModelUpload {
            renderer: self,
            model,
            textures,
            layout: &layout,
            instances: &instances,
            warnings: Vec::new(),
            views: HashMap::new(),
            uploaded: HashMap::new(),
            bounds: (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        };
        let mut meshes = Vec::new();
        for mesh in &model.meshes {
            let mi = meshes.len();
            let gpu = up.mesh(mi, mesh)?;
            meshes.push(gpu);
        }
        let warnings = up.warnings;
        let bone_links = bone_links(model);
        let line_capacity = bone_links.len() * super::LINE_VERTICES_PER_BONE;
        let lines = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bone lines"),
            size: (line_capacity.max(2) * size_of::<LineVertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(ModelGpu {
            meshes,
            layout,
            instances,
            capacity: 1,
            instance_bytes,
            count: std::cell::Cell::new(1),
            front_ccw: model.handedness == Handedness::Right,
            lines,
            line_capacity,
            bone_links,
            warnings,
        })
    }
}

/// What uploading one model's meshes shares: the buffers and texture views uploaded so far
/// (each uploaded once), the warnings.
struct ModelUpload<'a> {
    renderer: &'a Renderer,
    model: &'a Model,
    textures: &'a Textures,
    layout: &'a BlockLayout,
    /// The model's instance blocks.
    instances: &'a wgpu::Buffer,
    warnings: Vec<String>,
    /// Texture views by image and colour space (`None`: the upload failed).
    views: HashMap<(usize, bool), Option<wgpu::TextureView>>,
    /// Vertex and index buffers by mesh data and skinning path.
    uploaded: HashMap<([usize; 10], bool), (wgpu::Buffer, wgpu::Buffer)>,
    /// The lowest and highest vertex positions of the drawn meshes.
    bounds: (Vec3, Vec3),
}

impl ModelUpload<'_> {
    /// Mesh `mi` on the GPU: its vertices and indices, constants, deform group and a material
    /// group per subset; `None` (with a warning) for a mesh without triangles.
    fn mesh(&mut self, mi: usize, mesh: &sinew::Mesh) -> Result<Option<MeshGpu>, RenderError> {
        let n = mesh.vertex_count();
        if n == 0 || mesh.indices.is_empty() {
            self.warnings.push(format!(
                "mesh '{}' has no triangles: nothing to draw",
                mesh.name
            ));
            return Ok(None);
        }
        let skinned = gpu_skinned(mesh)?;
        let (lo, hi) = &mut self.bounds;
        for p in &mesh.positions {
            *lo = lo.min(*p);
            *hi = hi.max(*p);
        }
        let (vertices, indices) = self.shared_buffers(mesh, skinned);
        let r = self.renderer;
        let (info, morph) = mesh_constants(
            &r.gpu.device,
            &r.gpu.queue,
            self.layout,
            mi,
            mesh,
            skinned,
            &r.no_morph,
        )?;
        let group = r.deform_group(self.instances, &info, &morph);
        let subsets = mesh.draw_subsets();
        let mut draws = Vec::new();
        for s in subsets.iter() {
            let mat = self
                .model
                .materials
                .get(s.material)
                .cloned()
                .unwrap_or_default();
            let group = self.material_group(&mat);
            draws.push((3 * s.face_start, 3 * s.face_count, group));
        }
        Ok(Some(MeshGpu {
            vertices,
            indices,
            info,
            morph,
            group,
            draws,
        }))
    }

    /// The vertex and index buffers of `mesh` drawn `skinned`, uploaded on first use.
    fn shared_buffers(
        &mut self,
        mesh: &sinew::Mesh,
        skinned: bool,
    ) -> (wgpu::Buffer, wgpu::Buffer) {
        let device = &self.renderer.gpu.device;
        // Meshes sharing their arrays (one glTF mesh placed at many nodes) share the
        // vertex and index buffers too: uploaded once.
        let key = (mesh.data_key(), skinned);
        self.uploaded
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
            .clone()
    }

    /// The material bind group of `mat`: its uniform, diffuse and normal maps (white and a
    /// flat normal where it has none) and the sampler.
    fn material_group(&mut self, mat: &Material) -> wgpu::BindGroup {
        let dview = self.view(&mat.diffuse_map, true);
        let nview = self.view(&mat.normal_map, false);
        // 2: a two-channel BC5 normal map sampled as is (the shader rebuilds z).
        let two_channel = self.two_channel_normals(mat);
        let normal_flag = if nview.is_none() {
            0.0
        } else if two_channel {
            2.0
        } else {
            1.0
        };
        let u = material_uniform(mat, self.model.handedness, dview.is_some(), normal_flag);
        let r = self.renderer;
        let ubuf = r
            .gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("material"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        r.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material"),
            layout: &r.pipes.material_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(
                        dview.as_ref().unwrap_or(&r.white),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(
                        nview.as_ref().unwrap_or(&r.flat_normal),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(&r.sampler),
                },
            ],
        })
    }

    /// The view of the image map `name` refers to (`srgb` for colour maps), uploaded on first
    /// use; `None` without a name or image, or where the upload failed (a warning).
    fn view(&mut self, name: &Option<String>, srgb: bool) -> Option<wgpu::TextureView> {
        let name = name.as_ref()?;
        let img = self.textures.get(name)?;
        let r = self.renderer;
        let warnings = &mut self.warnings;
        self.views
            .entry((std::sync::Arc::as_ptr(img) as usize, srgb))
            .or_insert_with(|| {
                match texture::upload(&r.gpu.device, &r.gpu.queue, img, srgb, name, r.mipmaps) {
                    Ok(v) => Some(v),
                    Err(e) => {
                        warnings.push(format!("{e}; using the material colour"));
                        None
                    }
                }
            })
            .clone()
    }

    /// Whether `mat`'s normal map is a BC5 image that goes up as BC blocks (two channels).
    fn two_channel_normals(&self, mat: &Material) -> bool {
        mat.normal_map
            .as_ref()
            .and_then(|n| self.textures.get(n))
            .is_some_and(|img| {
                let img: &texture::Image = img;
                matches!(img.bc, Some((5, _)))
                    && texture::uploads_as_bc(&self.renderer.gpu.device, img, self.renderer.mipmaps)
            })
    }
}

/// The uniform of `mat` (metals keep less diffuse light and tint their reflection), with
/// its flags: diffuse map, normal map kind, right-handed model, alpha cutoff.
fn material_uniform(
    mat: &Material,
    handedness: Handedness,
    diffuse_map: bool,
    normal_flag: f32,
) -> MaterialUniform {
    let metal = mat.metallic.clamp(0.0, 1.0);
    let base = mat.diffuse;
    let r0 = mat.fresnel_r0.lerp(base.truncate(), metal);
    MaterialUniform {
        diffuse: (base.truncate() * (1.0 - metal * 0.8))
            .extend(base.w)
            .to_array(),
        fresnel_r0: r0.extend(mat.roughness.clamp(0.0, 1.0)).to_array(),
        flags: [
            diffuse_map as u32 as f32,
            normal_flag,
            (handedness == Handedness::Right) as u32 as f32,
            if mat.alpha_clip {
                mat.alpha_cutoff
            } else {
                0.0
            },
        ],
        model: Mat4::IDENTITY.to_cols_array(),
    }
}

/// Bone overlay: joints of any skin (all bones when there is no skin), each linked to
/// its nearest drawn ancestor.
fn bone_links(model: &Model) -> Vec<(usize, Option<usize>)> {
    let bones = model.skeleton.len();
    let mut drawn = vec![model.skins.is_empty(); bones];
    for s in &model.skins {
        for j in &s.joints {
            drawn[*j] = true;
        }
    }
    (0..bones)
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
        .collect()
}

/// Whether the GPU skins `mesh` with its palette (`false`: a rigid mesh, drawn with its
/// node's matrix). Both GPU paths blend up to 8 influences.
pub(crate) fn gpu_skinned(mesh: &sinew::Mesh) -> Result<bool, RenderError> {
    Ok(mesh.skin.is_some() && mesh.is_skinned())
}

/// Joint indices and weights of vertex `v` as the GPU reads them (influences 1..4, then
/// 5..8 with zero weights where the mesh has at most 4); rigid meshes bind every vertex to
/// their node's matrix.
pub(crate) fn influences(
    mesh: &sinew::Mesh,
    skinned: bool,
    v: usize,
) -> ([u32; 4], [f32; 4], [u32; 4], [f32; 4]) {
    if skinned {
        let (j1, w1) = match (mesh.extra_joints.get(v), mesh.extra_weights.get(v)) {
            (Some(j), Some(w)) => (j.map(u32::from), *w),
            _ => ([0; 4], [0.0; 4]),
        };
        (mesh.joints[v].map(u32::from), mesh.weights[v], j1, w1)
    } else {
        ([0; 4], [1.0, 0.0, 0.0, 0.0], [0; 4], [0.0; 4])
    }
}

/// Mesh `mi`'s `MeshInfo` uniform (where its parts lie in `layout`'s blocks, whether it is
/// rigid or morphed) and its morph-offset texture (`none` without targets), for the
/// renderer and the compute pass alike.
pub(crate) fn mesh_constants(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    layout: &BlockLayout,
    mi: usize,
    mesh: &sinew::Mesh,
    skinned: bool,
    none: &wgpu::TextureView,
) -> Result<(wgpu::Buffer, wgpu::TextureView), RenderError> {
    let (morph, tex_width) = if mesh.morph_targets.is_empty() {
        (none.clone(), 1)
    } else {
        morph_texture(device, queue, mesh)?
    };
    let info = MeshInfo {
        stride: layout.stride,
        palette_base: layout.palette_base[mi],
        morph_base: layout.morph_base[mi],
        flags: (!skinned) as u32 | ((!mesh.morph_targets.is_empty()) as u32) << 1,
        vertex_count: mesh.vertex_count() as u32,
        tex_width,
        pad: [0; 2],
    };
    let info = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mesh info"),
        contents: bytemuck::bytes_of(&info),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    Ok((info, morph))
}

/// The morph target offsets of `mesh` as an Rgba32Float texture read by `textureLoad`:
/// texel `(target · n + vertex) · 3 + k` holds the position (k = 0), normal (1) and tangent
/// (2) offset, rows of the returned width.
fn morph_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    mesh: &sinew::Mesh,
) -> Result<(wgpu::TextureView, u32), RenderError> {
    let n = mesh.vertex_count();
    let texels = mesh.morph_targets.len() * n * 3;
    let max = device.limits().max_texture_dimension_2d as usize;
    let width = texels.clamp(1, max);
    let height = texels.div_ceil(width).max(1);
    if height > max {
        return Err(RenderError::Model(format!(
            "mesh '{}': {} morph targets of {n} vertices need {texels} texels, more than a {max}×{max} texture holds",
            mesh.name,
            mesh.morph_targets.len()
        )));
    }
    let mut data = vec![[0f32; 4]; width * height];
    for (t, target) in mesh.morph_targets.iter().enumerate() {
        for v in 0..n {
            let at = (t * n + v) * 3;
            let get = |a: &[Vec3]| a.get(v).map_or([0.0; 4], |x| x.extend(0.0).to_array());
            data[at] = get(&target.positions);
            data[at + 1] = get(&target.normals);
            data[at + 2] = get(&target.tangents);
        }
    }
    let size = wgpu::Extent3d {
        width: width as u32,
        height: height as u32,
        depth_or_array_layers: 1,
    };
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("morph targets"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        tex.as_image_copy(),
        bytemuck::cast_slice(&data),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width as u32 * 16),
            rows_per_image: Some(height as u32),
        },
        size,
    );
    Ok((tex.create_view(&Default::default()), width as u32))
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
            let (joints, weights, joints1, weights1) = influences(mesh, skinned, v);
            GpuVertex {
                joints1,
                weights1,
                position: mesh.positions[v].to_array(),
                normal: normals[v].to_array(),
                uv: mesh.uvs.get(v).map_or([0.0; 2], |u| u.to_array()),
                tangent: mesh.tangents.get(v).map_or([0.0; 4], |t| t.to_array()),
                color: mesh.colors.get(v).map_or([1.0; 4], |c| c.to_array()),
                joints,
                weights,
            }
        })
        .collect()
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
