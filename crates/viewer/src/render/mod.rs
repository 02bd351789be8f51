//! The 3D view rendered with wgpu (through eframe's `egui_wgpu`, so the tree has one wgpu):
//! the collision shapes as instanced unit meshes lit by a directional light with a 2048² shadow
//! map, a ground plane with a grid, and the reference pose as a translucent ghost.
//!
//! [`Renderer3d::render`] draws a [`Scene3d`] into the renderer's own colour and depth targets
//! (4× MSAA, resolved into a texture): the viewer does it from an egui paint callback
//! ([`ViewCallback`]) and copies the texture into egui's frame, and the offscreen test renders
//! the same way and reads the texture back ([`Renderer3d::read_pixels`]).

pub mod scene;

use eframe::egui_wgpu::{self, wgpu};
use wgpu::util::DeviceExt;

pub use scene::{Instance, MAX_SKIN_JOINTS, MESHES, Mesh, Scene3d, SkinDraw};

/// Format of the view's colour target (gamma-encoded by the shader, like egui's).
pub const VIEW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Multisampling of the view.
const SAMPLES: u32 = 4;
/// Side of the square shadow map, texels.
const SHADOW_SIZE: u32 = 2048;
/// Background colour (gamma-encoded).
pub const BACKGROUND: [f64; 3] = [0.125, 0.133, 0.15];
/// Spacing of the ground grid's lines, m.
const GRID_SPACING_M: f32 = 0.5;
/// Half size of the drawn ground, m.
const GROUND_HALF_EXTENT_M: f32 = 12.0;
/// Floats per instance (see [`Instance::gpu_words`]).
const INSTANCE_WORDS: usize = 20;

/// A unit mesh on the GPU.
struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

/// Render targets of one size.
struct Targets {
    size: [u32; 2],
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
    /// The resolved picture.
    resolved: wgpu::Texture,
    copy_group: wgpu::BindGroup,
}

/// The GPU side of the 3D view: pipelines, meshes, the shadow map and the targets.
pub struct Renderer3d {
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    shadow_view: wgpu::TextureView,
    shadow_group: wgpu::BindGroup,
    shadow_pipeline: wgpu::RenderPipeline,
    opaque_pipeline: wgpu::RenderPipeline,
    ghost_pipeline: wgpu::RenderPipeline,
    ground_pipeline: wgpu::RenderPipeline,
    copy_pipeline: wgpu::RenderPipeline,
    copy_layout: wgpu::BindGroupLayout,
    copy_sampler: wgpu::Sampler,
    meshes: [GpuMesh; 3],
    instances: wgpu::Buffer,
    instance_capacity: usize,
    /// Instance ranges of the last frame: per layer (opaque, ghost), per mesh.
    ranges: [[std::ops::Range<u32>; 3]; 2],
    targets: Option<Targets>,
    skin_pipeline: wgpu::RenderPipeline,
    skin_shadow_pipeline: wgpu::RenderPipeline,
    skin_uniform: wgpu::Buffer,
    skin_group: wgpu::BindGroup,
    /// The skinned mesh on the GPU, with the address of the `Arc` it came from, and whether
    /// the last frame draws it.
    skin_mesh: Option<(usize, GpuMesh)>,
    draw_skin: bool,
}

/// Bytes of the skin uniform: a colour and [`MAX_SKIN_JOINTS`] matrices.
const SKIN_BYTES: u64 = 16 + 64 * MAX_SKIN_JOINTS as u64;
/// Floats per skinned vertex: position, normal, joints (as floats), weights.
const SKIN_VERTEX_WORDS: usize = 14;
const SKIN_ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4
];

/// The vertices of `mesh` as the skinning shader reads them.
fn skin_vertex_words(mesh: &mocap::gltf::SkinnedMesh) -> Vec<f32> {
    let mut w = Vec::with_capacity(SKIN_VERTEX_WORDS * mesh.positions.len());
    for k in 0..mesh.positions.len() {
        w.extend_from_slice(&mesh.positions[k]);
        w.extend_from_slice(mesh.normals.get(k).unwrap_or(&[0.0, 1.0, 0.0]));
        let j = mesh.joints.get(k).copied().unwrap_or_default();
        w.extend(j.map(|j| f32::from(j.min(MAX_SKIN_JOINTS as u16 - 1))));
        w.extend_from_slice(mesh.weights.get(k).unwrap_or(&[1.0, 0.0, 0.0, 0.0]));
    }
    w
}

impl Renderer3d {
    /// Creates the renderer on `device`; `output_format` is the format of the frame the
    /// composite pass draws into (egui's target).
    pub fn new(device: &wgpu::Device, output_format: wgpu::TextureFormat) -> Renderer3d {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("puppetry view"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let copy_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("puppetry view copy"),
            source: wgpu::ShaderSource::Wgsl(include_str!("copy.wgsl").into()),
        });
        let (globals, globals_layout, globals_group) = uniform_block(
            device,
            "view globals",
            GLOBALS_BYTES,
            wgpu::ShaderStages::VERTEX_FRAGMENT,
        );
        let shadow_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: SHADOW_SIZE,
                height: SHADOW_SIZE,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow_texture.create_view(&wgpu::TextureViewDescriptor::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let shadow_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow"),
            layout: &shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let shadow_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow pass"),
                bind_group_layouts: &[Some(&globals_layout)],
                immediate_size: 0,
            });
        let lit_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lit pass"),
            bind_group_layouts: &[Some(&globals_layout), Some(&shadow_layout)],
            immediate_size: 0,
        });
        let mesh_buffers = [Some(vertex_layout()), Some(instance_layout())];
        let depth = |write: bool, bias: wgpu::DepthBiasState| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias,
        };
        let msaa = wgpu::MultisampleState {
            count: SAMPLES,
            ..Default::default()
        };
        let shadow = |label, layout, entry, buffers: &[Option<wgpu::VertexBufferLayout<'_>>]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(depth(
                    true,
                    wgpu::DepthBiasState {
                        constant: 2,
                        slope_scale: 2.0,
                        clamp: 0.0,
                    },
                )),
                multisample: wgpu::MultisampleState::default(),
                fragment: None,
                multiview_mask: None,
                cache: None,
            })
        };
        let shadow_pipeline = shadow(
            "shadow",
            &shadow_pipeline_layout,
            "vs_shadow",
            &mesh_buffers,
        );
        let lit = |label,
                   layout,
                   vs,
                   fs,
                   buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                   write,
                   blend,
                   cull| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: cull,
                    ..Default::default()
                },
                depth_stencil: Some(depth(write, wgpu::DepthBiasState::default())),
                multisample: msaa,
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: VIEW_FORMAT,
                        blend: Some(blend),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let opaque_pipeline = lit(
            "opaque",
            &lit_layout,
            "vs_main",
            "fs_main",
            &mesh_buffers,
            true,
            wgpu::BlendState::REPLACE,
            Some(wgpu::Face::Back),
        );
        let ghost_pipeline = lit(
            "ghost",
            &lit_layout,
            "vs_main",
            "fs_main",
            &mesh_buffers,
            false,
            wgpu::BlendState::ALPHA_BLENDING,
            Some(wgpu::Face::Back),
        );
        let ground_pipeline = lit(
            "ground",
            &lit_layout,
            "vs_ground",
            "fs_ground",
            &[],
            true,
            wgpu::BlendState::REPLACE,
            // Seen from below too.
            None,
        );
        let copy_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view copy"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let copy_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("view copy"),
            bind_group_layouts: &[Some(&copy_layout)],
            immediate_size: 0,
        });
        let copy_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("view copy"),
            layout: Some(&copy_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &copy_shader,
                entry_point: Some("vs_copy"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &copy_shader,
                entry_point: Some("fs_copy"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: output_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let copy_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("view copy"),
            ..Default::default()
        });
        let (skin_uniform, skin_layout, skin_group) =
            uniform_block(device, "skin", SKIN_BYTES, wgpu::ShaderStages::VERTEX);
        let skin_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: (SKIN_VERTEX_WORDS * 4) as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &SKIN_ATTRIBUTES,
        })];
        let skin_lit_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skinned lit pass"),
            bind_group_layouts: &[
                Some(&globals_layout),
                Some(&shadow_layout),
                Some(&skin_layout),
            ],
            immediate_size: 0,
        });
        let skin_shadow_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skinned shadow pass"),
            bind_group_layouts: &[Some(&globals_layout), None, Some(&skin_layout)],
            immediate_size: 0,
        });
        // A glTF mesh may be open or single-sided: both faces drawn.
        let skin_pipeline = lit(
            "skinned",
            &skin_lit_layout,
            "vs_skin",
            "fs_main",
            &skin_buffers,
            true,
            wgpu::BlendState::REPLACE,
            None,
        );
        let skin_shadow_pipeline = shadow(
            "skinned shadow",
            &skin_shadow_layout,
            "vs_skin_shadow",
            &skin_buffers,
        );
        let meshes = MESHES.map(|m| {
            let (vertices, indices) = mesh_data(m);
            GpuMesh {
                vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("mesh vertices"),
                    contents: bytemuck::cast_slice(&vertices),
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("mesh indices"),
                    contents: bytemuck::cast_slice(&indices),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                count: indices.len() as u32,
            }
        });
        let instance_capacity = 256;
        Renderer3d {
            globals,
            globals_group,
            shadow_view,
            shadow_group,
            shadow_pipeline,
            opaque_pipeline,
            ghost_pipeline,
            ground_pipeline,
            copy_pipeline,
            copy_layout,
            copy_sampler,
            meshes,
            instances: instance_buffer(device, instance_capacity),
            instance_capacity,
            ranges: Default::default(),
            targets: None,
            skin_pipeline,
            skin_shadow_pipeline,
            skin_uniform,
            skin_group,
            skin_mesh: None,
            draw_skin: false,
        }
    }

    /// Draws `scene` into the renderer's targets at `size` pixels (recreated when the size
    /// changes), recording the shadow and view passes into `encoder`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene3d,
        size: [u32; 2],
    ) {
        let size = [size[0].max(1), size[1].max(1)];
        if self.targets.as_ref().map(|t| t.size) != Some(size) {
            self.targets = Some(self.make_targets(device, size));
        }
        queue.write_buffer(
            &self.globals,
            0,
            bytemuck::cast_slice(&globals_words(scene)),
        );
        self.upload_instances(device, queue, scene);
        self.upload_skin(device, queue, scene);
        let Some(targets) = &self.targets else {
            return;
        };
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, &self.globals_group, &[]);
            self.draw_layer(&mut pass, 0);
            pass.set_pipeline(&self.skin_shadow_pipeline);
            self.draw_skin(&mut pass);
        }
        let [r, g, b] = BACKGROUND;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &targets.msaa,
                depth_slice: None,
                resolve_target: Some(
                    &targets
                        .resolved
                        .create_view(&wgpu::TextureViewDescriptor::default()),
                ),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        pass.set_bind_group(0, &self.globals_group, &[]);
        pass.set_bind_group(1, &self.shadow_group, &[]);
        pass.set_pipeline(&self.ground_pipeline);
        pass.draw(0..6, 0..1);
        pass.set_pipeline(&self.opaque_pipeline);
        self.draw_layer(&mut pass, 0);
        pass.set_pipeline(&self.skin_pipeline);
        self.draw_skin(&mut pass);
        pass.set_pipeline(&self.ghost_pipeline);
        self.draw_layer(&mut pass, 1);
    }

    /// Copies the last rendered view into the current render pass (egui's, with its viewport
    /// set to the view's rectangle).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(targets) = &self.targets {
            pass.set_pipeline(&self.copy_pipeline);
            pass.set_bind_group(0, &targets.copy_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// The last rendered view: RGBA8 rows, top first, `size` pixels (offscreen tests and
    /// screenshots of the view alone). Waits for the GPU.
    pub fn read_pixels(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Option<([u32; 2], Vec<u8>)> {
        let targets = self.targets.as_ref()?;
        let [w, h] = targets.size;
        let row = (4 * w).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view readback"),
            size: u64::from(row * h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("view readback"),
        });
        encoder.copy_texture_to_buffer(
            targets.resolved.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: None,
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let slice = buffer.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        device.poll(wgpu::PollType::wait_indefinitely()).ok()?;
        let data = slice.get_mapped_range().ok()?;
        let mut pixels = Vec::with_capacity((4 * w * h) as usize);
        for y in 0..h as usize {
            let start = y * row as usize;
            pixels.extend_from_slice(&data[start..start + 4 * w as usize]);
        }
        Some(([w, h], pixels))
    }

    fn draw_layer(&self, pass: &mut wgpu::RenderPass<'_>, layer: usize) {
        pass.set_vertex_buffer(1, self.instances.slice(..));
        for (m, range) in self.ranges[layer].iter().enumerate() {
            if range.is_empty() {
                continue;
            }
            let mesh = &self.meshes[m];
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.count, 0, range.clone());
        }
    }

    /// Draws the skinned mesh, if the frame has one, with the pipeline set.
    fn draw_skin(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let (true, Some((_, mesh))) = (self.draw_skin, &self.skin_mesh) {
            pass.set_bind_group(2, &self.skin_group, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.count, 0, 0..1);
        }
    }

    /// Uploads the frame's skin matrices, and its mesh when it is a new one.
    fn upload_skin(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene3d) {
        self.draw_skin = false;
        let Some(skin) = &scene.skin else {
            return;
        };
        let mesh = &skin.mesh;
        if mesh.indices.is_empty() || skin.matrices.len() > MAX_SKIN_JOINTS {
            return;
        }
        let key = std::sync::Arc::as_ptr(mesh) as usize;
        if self.skin_mesh.as_ref().map(|m| m.0) != Some(key) {
            let vertices = skin_vertex_words(mesh);
            self.skin_mesh = Some((
                key,
                GpuMesh {
                    vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("skinned vertices"),
                        contents: bytemuck::cast_slice(&vertices),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("skinned indices"),
                        contents: bytemuck::cast_slice(&mesh.indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    count: mesh.indices.len() as u32,
                },
            ));
        }
        let mut words = Vec::with_capacity(4 + 16 * skin.matrices.len());
        words.extend_from_slice(&skin.color.to_array());
        for m in &skin.matrices {
            words.extend_from_slice(&m.to_cols_array());
        }
        queue.write_buffer(&self.skin_uniform, 0, bytemuck::cast_slice(&words));
        self.draw_skin = true;
    }

    /// Writes the instances grouped by layer and mesh, and records the ranges.
    fn upload_instances(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene3d) {
        let mut words =
            Vec::with_capacity(INSTANCE_WORDS * (scene.opaque.len() + scene.ghost.len()));
        let mut n = 0u32;
        for (layer, instances) in [&scene.opaque, &scene.ghost].into_iter().enumerate() {
            for (m, mesh) in MESHES.iter().enumerate() {
                let start = n;
                for i in instances.iter().filter(|i| i.mesh == *mesh) {
                    words.extend_from_slice(&i.gpu_words());
                    n += 1;
                }
                self.ranges[layer][m] = start..n;
            }
        }
        if n as usize > self.instance_capacity {
            self.instance_capacity = (n as usize).next_power_of_two();
            self.instances = instance_buffer(device, self.instance_capacity);
        }
        if !words.is_empty() {
            queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&words));
        }
    }

    fn make_targets(&self, device: &wgpu::Device, size: [u32; 2]) -> Targets {
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa = texture("view msaa", VIEW_FORMAT, SAMPLES, attach);
        let depth = texture("view depth", DEPTH_FORMAT, SAMPLES, attach);
        let resolved = texture(
            "view",
            VIEW_FORMAT,
            1,
            attach | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let copy_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view copy"),
            layout: &self.copy_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(
                        &resolved.create_view(&wgpu::TextureViewDescriptor::default()),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.copy_sampler),
                },
            ],
        });
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        Targets {
            size,
            msaa: view(&msaa),
            depth: view(&depth),
            resolved,
            copy_group,
        }
    }
}

/// A uniform buffer of `size` bytes with its one-entry bind group layout and bind group.
fn uniform_block(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    visibility: wgpu::ShaderStages,
) -> (wgpu::Buffer, wgpu::BindGroupLayout, wgpu::BindGroup) {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buffer.as_entire_binding(),
        }],
    });
    (buffer, layout, group)
}

/// Bytes of the globals uniform: two matrices and three vectors.
const GLOBALS_BYTES: u64 = 4 * (16 + 16 + 4 + 4 + 4);

/// The globals uniform of `scene` (see `Globals` in the shader).
fn globals_words(scene: &Scene3d) -> [f32; 44] {
    let mut w = [0.0; 44];
    w[0..16].copy_from_slice(&scene.view_proj.to_cols_array());
    w[16..32].copy_from_slice(&scene.light_view_proj().to_cols_array());
    w[32..36].copy_from_slice(&scene.eye.extend(1.0).to_array());
    w[36..40].copy_from_slice(&scene::LIGHT_DIR.normalize().extend(0.0).to_array());
    w[40..44].copy_from_slice(&[
        GRID_SPACING_M,
        GROUND_HALF_EXTENT_M,
        1.0 / SHADOW_SIZE as f32,
        0.0,
    ]);
    w
}

fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instances"),
        size: (capacity * INSTANCE_WORDS * 4) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
];

fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: 6 * 4,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

fn instance_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: (INSTANCE_WORDS * 4) as u64,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &INSTANCE_ATTRIBUTES,
    }
}

/// Vertices (position, normal: six floats each) and counter-clockwise triangles of a unit mesh.
pub fn mesh_data(mesh: Mesh) -> (Vec<f32>, Vec<u32>) {
    use std::f32::consts::{PI, TAU};
    let (mut v, mut ix) = (Vec::new(), Vec::new());
    let mut push = |p: [f32; 3], n: [f32; 3]| {
        v.extend_from_slice(&p);
        v.extend_from_slice(&n);
    };
    // A grid of `rows + 1` × `cols + 1` vertices, quads split in two, counter-clockwise seen
    // from the side where columns run right and rows run down.
    let grid = |ix: &mut Vec<u32>, base: u32, rows: u32, cols: u32| {
        for r in 0..rows {
            for c in 0..cols {
                let a = base + r * (cols + 1) + c;
                let b = a + cols + 1;
                ix.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
    };
    match mesh {
        Mesh::Sphere => {
            let (rows, cols) = (16, 24);
            for r in 0..=rows {
                let theta = PI * r as f32 / rows as f32;
                for c in 0..=cols {
                    let phi = TAU * c as f32 / cols as f32;
                    let n = [
                        theta.sin() * phi.sin(),
                        theta.cos(),
                        theta.sin() * phi.cos(),
                    ];
                    push(n, n);
                }
            }
            grid(&mut ix, 0, rows, cols);
        }
        Mesh::Cylinder => {
            let cols = 24;
            for y in [1.0f32, -1.0] {
                for c in 0..=cols {
                    let phi = TAU * c as f32 / cols as f32;
                    let n = [phi.sin(), 0.0, phi.cos()];
                    push([n[0], y, n[2]], n);
                }
            }
            grid(&mut ix, 0, 1, cols);
        }
        Mesh::Cube => {
            // Per face: its normal and two in-plane axes with u × w = −n (rows run along w, so
            // the grid winds counter-clockwise seen from outside).
            let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
                ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]),
                ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
                ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
                ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
                ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
                ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
            ];
            for (k, (n, u, w)) in faces.iter().enumerate() {
                for j in 0..2 {
                    for i in 0..2 {
                        let (a, b) = (2.0 * i as f32 - 1.0, 2.0 * j as f32 - 1.0);
                        let p = [0, 1, 2].map(|d| n[d] + a * u[d] + b * w[d]);
                        push(p, *n);
                    }
                }
                grid(&mut ix, 4 * k as u32, 1, 1);
            }
        }
    }
    (v, ix)
}

/// A wgpu device without a window (any adapter, software ones included: lavapipe in CI), for
/// offscreen rendering; `None` when the machine has no adapter.
pub fn headless_device() -> Option<(wgpu::Device, wgpu::Queue)> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::LowPower,
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .ok()?;
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).ok()
}

/// Renders `scene` offscreen at `size` pixels on `device`: RGBA8 rows, top first.
pub fn render_offscreen(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene3d,
    size: [u32; 2],
) -> Option<Vec<u8>> {
    let mut renderer = Renderer3d::new(device, VIEW_FORMAT);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("offscreen view"),
    });
    renderer.render(device, queue, &mut encoder, scene, size);
    queue.submit([encoder.finish()]);
    renderer.read_pixels(device, queue).map(|(_, p)| p)
}

/// An egui paint callback that renders a [`Scene3d`] with the [`Renderer3d`] kept in egui's
/// callback resources and copies it into the frame.
pub struct ViewCallback {
    /// The frame to draw.
    pub scene: Scene3d,
    /// Size of the view, physical pixels.
    pub size: [u32; 2],
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = resources.get_mut::<Renderer3d>() {
            renderer.render(device, queue, encoder, &self.scene, self.size);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: eframe::egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<Renderer3d>() {
            renderer.paint(pass);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_meshes_wind_outward_and_their_normals_are_unit() {
        // Back-face culling draws a triangle only when it winds counter-clockwise seen from
        // outside: for a convex mesh about the origin, its geometric normal points away.
        for mesh in MESHES {
            let (v, ix) = mesh_data(mesh);
            let p = |i: u32| glam::Vec3::from_slice(&v[6 * i as usize..6 * i as usize + 3]);
            let mut checked = 0;
            for t in ix.chunks(3) {
                let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
                let n = (b - a).cross(c - a);
                if n.length() < 1e-6 {
                    continue; // the sphere's poles
                }
                assert!(n.dot(a + b + c) > 0.0, "{mesh:?}: inward triangle {t:?}");
                checked += 1;
            }
            assert!(checked > 10, "{mesh:?}");
            for k in 0..v.len() / 6 {
                let n = glam::Vec3::from_slice(&v[6 * k + 3..6 * k + 6]);
                assert!((n.length() - 1.0).abs() < 1e-5, "{mesh:?}");
            }
        }
    }
}
