//! What the scene is drawn with, built once from `shaders/scene.wgsl`: the `Globals` uniform,
//! the bind-group layouts and bind groups, the shadow map and its comparison sampler, the
//! shadow pipeline and the scene pass's pipelines.

use bytemuck::{Pod, Zeroable};

use super::gpu::{COLOR_FORMAT, DEPTH_FORMAT};
use super::mesh::Vertex;

/// Per-frame constants, laid out as `Globals` in `shaders/scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct Globals {
    pub(super) view_proj: [[f32; 4]; 4],
    pub(super) light_view_proj: [[f32; 4]; 4],
    pub(super) camera_pos: [f32; 4],
    pub(super) camera_fwd: [f32; 4],
    pub(super) light_dir: [f32; 4],
    pub(super) background: [f32; 4],
    pub(super) ground: [f32; 4],
    pub(super) grid_color: [f32; 4],
    pub(super) shadow: [f32; 4],
    /// x: 1 to drop solids, terrain and plumes below the ground (the multisampled pass of a
    /// split frame, ground seen from above), else 0; y: the ground's height (m); z: width of
    /// the band at the shadow map's edge over which shadows fade out (shadow-map uv; 0 none,
    /// frames without terrain).
    pub(super) clip: [f32; 4],
}

/// The scene pass's pipelines, one per kind of geometry, in draw order.
pub(super) struct ScenePipelines {
    /// Bases, free bodies and objects, actuator bodies (opaque).
    pub(super) solid: wgpu::RenderPipeline,
    /// Static terrain (opaque), from its own buffers.
    pub(super) terrain: wgpu::RenderPipeline,
    /// The ground plane (opaque).
    pub(super) ground: wgpu::RenderPipeline,
    /// The trail on the ground (translucent).
    pub(super) trail: wgpu::RenderPipeline,
    /// The jet plumes (translucent).
    pub(super) jet: wgpu::RenderPipeline,
}

/// A split frame's own pipelines (multisampled renderers only): the ground drawn
/// single-sampled (its grid lines are anti-aliased in the shader, so multisampling it, most of
/// the frame's pixels, bought nothing), and the composite of the multisampled solids, trail
/// and plumes over it.
pub(super) struct SplitPipelines {
    /// The ground plane, single-sampled, no depth.
    pub(super) ground: wgpu::RenderPipeline,
    /// The resolved solids, trail and plumes over the ground pass (`shaders/composite.wgsl`).
    pub(super) composite: wgpu::RenderPipeline,
    /// Its bind group's layout: the resolved overlay texture and the region's corner.
    pub(super) composite_layout: wgpu::BindGroupLayout,
    /// The region's corner in the frame (pixels; `vec4<i32>`, x and y used), read by the
    /// composite.
    pub(super) origin: wgpu::Buffer,
    /// The [`Globals`] of the multisampled pass: the frame's, seen through the region's
    /// sub-frustum (see [`super::split`]).
    pub(super) region_globals: wgpu::Buffer,
    /// The multisampled pass's bind group: `region_globals`, the shadow map and its sampler.
    pub(super) region_bind_group: wgpu::BindGroup,
}

impl SplitPipelines {
    /// The composite pass's bind group, reading `overlay` at the corner in `origin`.
    pub(super) fn composite_bind_group(
        &self,
        device: &wgpu::Device,
        overlay: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("composite"),
            layout: &self.composite_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(overlay),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.origin.as_entire_binding(),
                },
            ],
        })
    }
}

/// Everything the scene is drawn with apart from the meshes and the targets: built once, for
/// one sample count and one shadow-map size.
pub(super) struct Pipelines {
    /// The shadow map, written by the shadow pass and sampled by the scene pass.
    pub(super) shadow_view: wgpu::TextureView,
    pub(super) scene: ScenePipelines,
    /// The split frame's pipelines, where the scene pass is multisampled.
    pub(super) split: Option<SplitPipelines>,
    pub(super) shadow: wgpu::RenderPipeline,
    /// The [`Globals`] uniform buffer.
    pub(super) globals: wgpu::Buffer,
    /// The scene pass's bind group: globals, shadow map and its comparison sampler.
    pub(super) bind_group: wgpu::BindGroup,
    /// The shadow pass's bind group: globals only.
    pub(super) shadow_bind_group: wgpu::BindGroup,
}

impl Pipelines {
    /// Builds the shader, the bind groups, a `shadow_size`² shadow map and the pipelines, the
    /// scene pass's multisampled with `sample_count` samples.
    pub(super) fn new(device: &wgpu::Device, sample_count: u32, shadow_size: u32) -> Pipelines {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/scene.wgsl").into()),
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Globals>() as u64),
            },
            count: None,
        };
        let main_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &[
                globals_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        // The shadow pass writes the shadow map, so it must not have it bound.
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[globals_entry],
        });
        let shadow_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: shadow_size,
                height: shadow_size,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow_texture.create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let scene_bind_group = |globals: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("scene"),
                layout: &main_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: globals.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&shadow_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                    },
                ],
            })
        };
        let bind_group = scene_bind_group(&globals);
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let main_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&main_layout)],
            immediate_size: 0,
        });
        let shadow_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow"),
                bind_group_layouts: &[Some(&shadow_layout)],
                immediate_size: 0,
            });

        let vertex_attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4
        ];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &vertex_attributes,
        })];
        // One pipeline per pass, each with its own fragment entry point (see the shader).
        let make_pipeline =
            |label: &str, fragment: &str, translucent: bool, sample_count: u32, depth: bool| {
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(&main_pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &shader,
                        entry_point: Some("vs_main"),
                        compilation_options: Default::default(),
                        buffers: &buffers,
                    },
                    primitive: wgpu::PrimitiveState {
                        topology: wgpu::PrimitiveTopology::TriangleList,
                        front_face: wgpu::FrontFace::Ccw,
                        // The plume is an open cone, seen from inside and out.
                        cull_mode: if translucent {
                            None
                        } else {
                            Some(wgpu::Face::Back)
                        },
                        ..Default::default()
                    },
                    depth_stencil: depth.then(|| wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(!translucent),
                        depth_compare: Some(wgpu::CompareFunction::LessEqual),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: wgpu::MultisampleState {
                        count: sample_count,
                        mask: !0,
                        alpha_to_coverage_enabled: false,
                    },
                    fragment: Some(wgpu::FragmentState {
                        module: &shader,
                        entry_point: Some(fragment),
                        compilation_options: Default::default(),
                        targets: &[Some(wgpu::ColorTargetState {
                            format: COLOR_FORMAT,
                            blend: Some(if translucent {
                                wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING
                            } else {
                                wgpu::BlendState::REPLACE
                            }),
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
        let pipelines = ScenePipelines {
            solid: make_pipeline("solid", "fs_solid", false, sample_count, true),
            terrain: make_pipeline("terrain", "fs_terrain", false, sample_count, true),
            ground: make_pipeline("ground", "fs_ground", false, sample_count, true),
            trail: make_pipeline("trail", "fs_trail", true, sample_count, true),
            jet: make_pipeline("jet", "fs_jet", true, sample_count, true),
        };
        let split = (sample_count > 1).then(|| {
            let composite_layout = composite_bind_group_layout(device, "composite");
            let composite_shader = composite_shader(device, "composite.wgsl");
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("composite"),
                bind_group_layouts: &[Some(&composite_layout)],
                immediate_size: 0,
            });
            let composite = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("composite"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &composite_shader,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &composite_shader,
                    entry_point: Some("fs_composite"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
            let origin = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("region origin"),
                size: 16,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let region_globals = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("globals (region)"),
                size: std::mem::size_of::<Globals>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let region_bind_group = scene_bind_group(&region_globals);
            SplitPipelines {
                ground: make_pipeline("ground (single-sampled)", "fs_ground", false, 1, false),
                composite,
                composite_layout,
                origin,
                region_globals,
                region_bind_group,
            }
        });
        let shadow_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&shadow_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 1.5,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });

        Pipelines {
            shadow_view,
            scene: pipelines,
            split,
            shadow: shadow_pipeline,
            globals,
            bind_group,
            shadow_bind_group,
        }
    }
}

/// The bind group layout of `shaders/composite.wgsl`: the texture laid over (binding 0, read by
/// `textureLoad`) and its origin in the target (binding 1, 16 bytes). The window's present
/// (`view::shell`) draws with the same shader and layout.
pub(crate) fn composite_bind_group_layout(
    device: &wgpu::Device,
    label: &str,
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(16),
                },
                count: None,
            },
        ],
    })
}

/// `shaders/composite.wgsl`, compiled on `device`.
pub(crate) fn composite_shader(device: &wgpu::Device, label: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/composite.wgsl").into()),
    })
}
