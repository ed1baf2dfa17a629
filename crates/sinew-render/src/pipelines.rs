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
        let skinned = skinned_module(device, storage_palette);
        let ground_sh = device.create_shader_module(wgpu::include_wgsl!("shaders/ground.wgsl"));
        let lines_sh = device.create_shader_module(wgpu::include_wgsl!("shaders/lines.wgsl"));
        let scene_layout = scene_layout(device);
        let material_layout = material_layout(device);
        let palette_layout = deform_layout(device, storage_palette, wgpu::ShaderStages::VERTEX);
        let passes = Passes::new(
            device,
            [&scene_layout, &material_layout, &palette_layout],
            samples,
        );
        let skinned_pipes = passes.skinned_pair(&skinned, wgpu::PolygonMode::Fill);
        let wire = device
            .features()
            .contains(wgpu::Features::POLYGON_MODE_LINE)
            .then(|| passes.skinned_pair(&skinned, wgpu::PolygonMode::Line));
        let shadow = passes.shadow(&skinned);
        let ground = passes.ground(&ground_sh);
        let lines = passes.lines(&lines_sh);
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

/// `skinned.wgsl` after the deform source (palettes from storage buffers or uniforms).
fn skinned_module(device: &wgpu::Device, storage_palette: bool) -> wgpu::ShaderModule {
    let skinned_src = format!(
        "{}\n{}",
        deform_source(storage_palette, 2),
        include_str!("shaders/skinned.wgsl")
    );
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("skinned"),
        source: wgpu::ShaderSource::Wgsl(skinned_src.into()),
    })
}

/// A uniform buffer entry of a bind group layout.
fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A filterable 2D texture entry, read by the fragment shader.
fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// Group 0: the scene uniform.
fn scene_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("scene"),
        entries: &[uniform_entry(0, vf)],
    })
}

/// Group 1: the material uniform, its diffuse and normal maps and their sampler.
fn material_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material"),
        entries: &[
            uniform_entry(0, vf),
            texture_entry(1),
            texture_entry(2),
            wgpu::BindGroupLayoutEntry {
                binding: 3,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// The depth-stencil state of a pass on the [`DEPTH`] attachment.
fn depth(
    write: bool,
    compare: wgpu::CompareFunction,
    stencil: wgpu::StencilState,
) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil,
        bias: wgpu::DepthBiasState::default(),
    }
}

/// The one [`COLOR`] target of a pass, with `blend`.
fn target(blend: Option<wgpu::BlendState>) -> [Option<wgpu::ColorTargetState>; 1] {
    [Some(wgpu::ColorTargetState {
        format: COLOR,
        blend,
        write_mask: wgpu::ColorWrites::ALL,
    })]
}

/// Shadow: each pixel darkened once (stencil 0 -> 1), over the ground, under the body.
fn shadow_stencil() -> wgpu::StencilState {
    let once = wgpu::StencilFaceState {
        compare: wgpu::CompareFunction::Equal,
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op: wgpu::StencilOperation::Keep,
        pass_op: wgpu::StencilOperation::IncrementClamp,
    };
    wgpu::StencilState {
        front: once,
        back: once,
        read_mask: 0xff,
        write_mask: 0xff,
    }
}

/// What the render pipelines share: the device, their two pipeline layouts, the MSAA state.
struct Passes<'a> {
    device: &'a wgpu::Device,
    /// Scene, material and palette groups (the skinned body and its shadow).
    mesh_layout: wgpu::PipelineLayout,
    /// The scene group alone (ground, bone lines).
    scene_only: wgpu::PipelineLayout,
    ms: wgpu::MultisampleState,
}

impl<'a> Passes<'a> {
    /// The pipeline layouts from the scene, material and palette group layouts; `samples` MSAA.
    fn new(
        device: &'a wgpu::Device,
        [scene_layout, material_layout, palette_layout]: [&wgpu::BindGroupLayout; 3],
        samples: u32,
    ) -> Self {
        let mesh_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh"),
            bind_group_layouts: &[
                Some(scene_layout),
                Some(material_layout),
                Some(palette_layout),
            ],
            immediate_size: 0,
        });
        let scene_only = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene only"),
            bind_group_layouts: &[Some(scene_layout)],
            immediate_size: 0,
        });
        let ms = wgpu::MultisampleState {
            count: samples,
            mask: !0,
            alpha_to_coverage_enabled: false,
        };
        Self {
            device,
            mesh_layout,
            scene_only,
            ms,
        }
    }

    /// The skinned body in `polygon_mode`, counter-clockwise and clockwise front faces.
    fn skinned_pair(
        &self,
        module: &wgpu::ShaderModule,
        polygon_mode: wgpu::PolygonMode,
    ) -> [wgpu::RenderPipeline; 2] {
        [
            self.skinned(module, wgpu::FrontFace::Ccw, polygon_mode),
            self.skinned(module, wgpu::FrontFace::Cw, polygon_mode),
        ]
    }

    /// The skinned body: back faces culled, depth tested and written, opaque.
    fn skinned(
        &self,
        module: &wgpu::ShaderModule,
        front_face: wgpu::FrontFace,
        polygon_mode: wgpu::PolygonMode,
    ) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("skinned"),
                layout: Some(&self.mesh_layout),
                vertex: wgpu::VertexState {
                    module,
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
                multisample: self.ms,
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &target(None),
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    /// The planar shadow: the body flattened onto the ground, blended once per pixel.
    fn shadow(&self, module: &wgpu::ShaderModule) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("shadow"),
                layout: Some(&self.mesh_layout),
                vertex: wgpu::VertexState {
                    module,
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
                    shadow_stencil(),
                )),
                multisample: self.ms,
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_shadow"),
                    compilation_options: Default::default(),
                    targets: &target(Some(wgpu::BlendState::ALPHA_BLENDING)),
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    /// The ground plane: no vertex buffers, depth tested and written, opaque.
    fn ground(&self, module: &wgpu::ShaderModule) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("ground"),
                layout: Some(&self.scene_only),
                vertex: wgpu::VertexState {
                    module,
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
                multisample: self.ms,
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &target(None),
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    /// The bone overlay: [`LineVertex`] segments, drawn over everything.
    fn lines(&self, module: &wgpu::ShaderModule) -> wgpu::RenderPipeline {
        const LINE_ATTRS: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x3, 3 => Float32x2, 4 => Float32x4];
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("bones"),
                layout: Some(&self.scene_only),
                vertex: wgpu::VertexState {
                    module,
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
                multisample: self.ms,
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &target(None),
                }),
                multiview_mask: None,
                cache: None,
            })
    }
}
