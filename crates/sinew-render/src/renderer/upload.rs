//! Uploading a model: vertex and index buffers (once per distinct mesh data), a palette
//! buffer per mesh, material uniforms and textures (once per distinct image).

use std::collections::HashMap;

use glam::{Mat4, Vec3};
use sinew::{Handedness, Model};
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
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        let mut warnings = Vec::new();
        let mut views: HashMap<(usize, bool), Option<wgpu::TextureView>> = HashMap::new();
        let mut view = |name: &Option<String>, srgb: bool, warnings: &mut Vec<String>| {
            let name = name.as_ref()?;
            let img = textures.get(name)?;
            views
                .entry((std::sync::Arc::as_ptr(img) as usize, srgb))
                .or_insert_with(|| {
                    match texture::upload(device, queue, img, srgb, name, self.mipmaps) {
                        Ok(v) => Some(v),
                        Err(e) => {
                            warnings.push(format!("{e}; using the material colour"));
                            None
                        }
                    }
                })
                .clone()
        };
        let layout = BlockLayout::new(model);
        let (instances, instance_bytes) = self.instance_buffer(&layout, 1)?;
        let mut meshes = Vec::new();
        let mut uploaded: HashMap<([usize; 9], bool), (wgpu::Buffer, wgpu::Buffer)> =
            HashMap::new();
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
            let key = (mesh.data_key(), skinned);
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
            let mi = meshes.len();
            let (info, morph) =
                mesh_constants(device, queue, &layout, mi, mesh, skinned, &self.no_morph)?;
            let group = self.deform_group(&instances, &info, &morph);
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
                        matches!(img.bc, Some((5, _)))
                            && texture::uploads_as_bc(device, img, self.mipmaps)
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
                info,
                morph,
                group,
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
        let line_capacity = bone_links.len() * super::LINE_VERTICES_PER_BONE;
        let lines = device.create_buffer(&wgpu::BufferDescriptor {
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
