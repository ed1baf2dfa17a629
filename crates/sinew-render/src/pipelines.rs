//! The renderer's bind group layouts and render pipelines (skinned body, wireframe, planar
//! shadow, ground, bone lines), built once per device for its palette path and sample count.

use crate::renderer::{COLOR, DEPTH, LineVertex, vertex_layout};

/// vec4s the uniform-buffer instance block holds (16 KiB, the smallest uniform binding
/// adapters give).
pub const UNIFORM_BLOCK_VEC4S: u32 = 1024;

/// `deform.wgsl` with its instance-block declaration: a storage array indexed by instance,
/// or a uniform array bound at each instance's offset; its bindings in group `group`.
pub(crate) fn deform_source(storage: bool, group: u32) -> String {
    let decl = if storage {
        "@group(2) @binding(0) var<storage, read> block: array<vec4<f32>>;\nfn blk(i: u32) -> vec4<f32> { return block[i]; }\nfn inst_base(instance: u32) -> u32 { return instance * mesh_info.stride; }".to_string()
    } else {
        format!(
            "@group(2) @binding(0) var<uniform> block: array<vec4<f32>, {UNIFORM_BLOCK_VEC4S}>;\nfn blk(i: u32) -> vec4<f32> {{ return block[min(i, {}u)]; }}\nfn inst_base(instance: u32) -> u32 {{ return 0u; }}",
            UNIFORM_BLOCK_VEC4S - 1
        )
    };
    include_str!("shaders/deform.wgsl")
        .replace("//BLOCK_DECL", &decl)
        .replace("@group(2)", &format!("@group({group})"))
}

/// The bind group layout of `deform.wgsl`: instance blocks (storage, or uniform with a
/// dynamic offset), the mesh's constants, its morph texture.
pub(crate) fn deform_layout(
    device: &wgpu::Device,
    storage: bool,
    visibility: wgpu::ShaderStages,
) -> wgpu::BindGroupLayout {
    let block = if storage {
        wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        }
    } else {
        wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: true,
            min_binding_size: wgpu::BufferSize::new(UNIFORM_BLOCK_VEC4S as u64 * 16),
        }
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("deform"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility,
                ty: block,
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
        ],
    })
}

/// Layouts and pipelines of a [`crate::Renderer`].
pub(crate) struct Pipelines {
    pub scene_layout: wgpu::BindGroupLayout,
    pub material_layout: wgpu::BindGroupLayout,
    pub palette_layout: wgpu::BindGroupLayout,
    /// Counter-clockwise and clockwise front faces.
    pub skinned: [wgpu::RenderPipeline; 2],
    /// The same in line polygon mode, where the adapter has it.
    pub wire: Option<[wgpu::RenderPipeline; 2]>,
    pub shadow: wgpu::RenderPipeline,
    pub ground: wgpu::RenderPipeline,
    pub lines: wgpu::RenderPipeline,
}

impl Pipelines {
    /// Builds them on `device`: palettes from storage buffers or uniforms, `samples` MSAA.
    pub fn new(device: &wgpu::Device, storage_palette: bool, samples: u32) -> Self {
        let skinned_src = format!(
            "{}\n{}",
            deform_source(storage_palette, 2),
            include_str!("shaders/skinned.wgsl")
        );
        let skinned = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("skinned"),
            source: wgpu::ShaderSource::Wgsl(skinned_src.into()),
        });
        let ground_sh = device.create_shader_module(wgpu::include_wgsl!("shaders/ground.wgsl"));
        let lines_sh = device.create_shader_module(wgpu::include_wgsl!("shaders/lines.wgsl"));

        let uniform_entry = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &[uniform_entry(0, vf)],
        });
        let tex_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material"),
            entries: &[
                uniform_entry(0, vf),
                tex_entry(1),
                tex_entry(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let palette_layout = deform_layout(device, storage_palette, wgpu::ShaderStages::VERTEX);
        let mesh_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh"),
            bind_group_layouts: &[
                Some(&scene_layout),
                Some(&material_layout),
                Some(&palette_layout),
            ],
            immediate_size: 0,
        });
        let scene_only = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene only"),
            bind_group_layouts: &[Some(&scene_layout)],
            immediate_size: 0,
        });
        let depth = |write: bool, compare: wgpu::CompareFunction, stencil: wgpu::StencilState| {
            wgpu::DepthStencilState {
                format: DEPTH,
                depth_write_enabled: Some(write),
                depth_compare: Some(compare),
                stencil,
                bias: wgpu::DepthBiasState::default(),
            }
        };
        let ms = wgpu::MultisampleState {
            count: samples,
            mask: !0,
            alpha_to_coverage_enabled: false,
        };
        let target = |blend: Option<wgpu::BlendState>| {
            [Some(wgpu::ColorTargetState {
                format: COLOR,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })]
        };
        let opaque = target(None);
        let mk_skinned = |front_face: wgpu::FrontFace, polygon_mode: wgpu::PolygonMode| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("skinned"),
                layout: Some(&mesh_layout),
                vertex: wgpu::VertexState {
                    module: &skinned,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout())],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face,
                    cull_mode: Some(wgpu::Face::Back),
                    polygon_mode,
                    ..Default::default()
                },
                depth_stencil: Some(depth(
                    true,
                    wgpu::CompareFunction::Less,
                    wgpu::StencilState::default(),
                )),
                multisample: ms,
                fragment: Some(wgpu::FragmentState {
                    module: &skinned,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &opaque,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let skinned_pipes = [
            mk_skinned(wgpu::FrontFace::Ccw, wgpu::PolygonMode::Fill),
            mk_skinned(wgpu::FrontFace::Cw, wgpu::PolygonMode::Fill),
        ];
        let wire = device
            .features()
            .contains(wgpu::Features::POLYGON_MODE_LINE)
            .then(|| {
                [
                    mk_skinned(wgpu::FrontFace::Ccw, wgpu::PolygonMode::Line),
                    mk_skinned(wgpu::FrontFace::Cw, wgpu::PolygonMode::Line),
                ]
            });
        // Shadow: each pixel darkened once (stencil 0 -> 1), over the ground, under the body.
        let once = wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::Equal,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::IncrementClamp,
        };
        let shadow_stencil = wgpu::StencilState {
            front: once,
            back: once,
            read_mask: 0xff,
            write_mask: 0xff,
        };
        let blended = target(Some(wgpu::BlendState::ALPHA_BLENDING));
        let shadow = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&mesh_layout),
            vertex: wgpu::VertexState {
                module: &skinned,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &[Some(vertex_layout())],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(depth(
                false,
                wgpu::CompareFunction::LessEqual,
                shadow_stencil,
            )),
            multisample: ms,
            fragment: Some(wgpu::FragmentState {
                module: &skinned,
                entry_point: Some("fs_shadow"),
                compilation_options: Default::default(),
                targets: &blended,
            }),
            multiview_mask: None,
            cache: None,
        });
        let ground = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("ground"),
            layout: Some(&scene_only),
            vertex: wgpu::VertexState {
                module: &ground_sh,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(depth(
                true,
                wgpu::CompareFunction::Less,
                wgpu::StencilState::default(),
            )),
            multisample: ms,
            fragment: Some(wgpu::FragmentState {
                module: &ground_sh,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &opaque,
            }),
            multiview_mask: None,
            cache: None,
        });
        const LINE_ATTRS: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x3, 3 => Float32x2, 4 => Float32x4];
        let lines = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("bones"),
            layout: Some(&scene_only),
            vertex: wgpu::VertexState {
                module: &lines_sh,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<LineVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &LINE_ATTRS,
                })],
            },
            // Screen-space quads (the vertex shader widens each segment), either winding.
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(depth(
                false,
                wgpu::CompareFunction::Always,
                wgpu::StencilState::default(),
            )),
            multisample: ms,
            fragment: Some(wgpu::FragmentState {
                module: &lines_sh,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &opaque,
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            scene_layout,
            material_layout,
            palette_layout,
            skinned: skinned_pipes,
            wire,
            shadow,
            ground,
            lines,
        }
    }
}
