//! The wgpu side of the 3D view: GPU resources kept in egui_wgpu's callback
//! resources, and the paint callback that draws a [`LayerCache`].
//!
//! The scene is rendered off screen (4× MSAA, its own depth buffer) in
//! [`CallbackTrait::prepare`], then blitted into egui's render pass in
//! [`CallbackTrait::paint`], so it works whatever egui's pass has (eframe
//! and egui_kittest differ in depth and sample count). Each layer's vertex
//! buffer is uploaded only when its version changed: a large scene is sent
//! to the GPU once, not every frame. Triangles are indexed, their vertices
//! shared within a mesh.
//!
//! Frame time measured with `quadplan --bench-frames 100` (the camera
//! orbits every frame, vsync off) on Mesa's software Vulkan driver
//! (lavapipe) under `xvfb-run`, 1280×800, on a 2-core machine shared with
//! other builds (load ≈ 4), release build: the terrain of 1,002,528
//! triangles written by `examples/big_scene.rs` took 544 ms a frame (median
//! 534 ms); the demo problem (852 triangles) 96 ms.
//!
//! The planner's exploration is one more buffer, written only when its
//! lines change (never per frame); its one-point lines are line primitives
//! (two vertices each), wider ones quads. Measured the same way (load ≈ 6):
//! the wall task with the step log of `quadplan-cli plan wall.toml --param
//! segments_per_cubic_metre=210 --time-limit 20 --log big.jsonl` opened by
//! `quadplan wall.toml --steps big.jsonl --exploration --bench-frames 100`,
//! 51,164 exploration lines: mean 384 ms a frame (median 386 ms), against
//! 133 ms for the same run without `--exploration`; drawn as quads they
//! took 434 ms (150 ms without). Lavapipe rasterises on the CPU; the cost
//! is rasterising, not uploading.

use crate::canvas3d::{LayerCache, LayerGeometry, LineInstance, TriVertex};
use bytemuck::{Pod, Zeroable};
use eframe::egui;
use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor, wgpu};
use std::sync::Arc;

mod pipelines;

use pipelines::{ScenePipelines, blit_resources, uniform_resources};

const MSAA_SAMPLES: u32 = 4;
/// Extra lines at most this wide (points) are drawn as line primitives.
pub const THIN_WIDTH: f32 = 1.0;
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Background of the 3D view (sRGB).
pub const BACKGROUND: [f64; 4] = [0.11, 0.12, 0.14, 1.0];

#[derive(Clone, Copy, Debug, Pod, Zeroable)]
#[repr(C)]
struct Uniforms {
    clip_from_world: [[f32; 4]; 4],
    eye: [f32; 4],
    viewport: [f32; 4],
}

#[derive(Default)]
struct GpuLayer {
    version: u64,
    triangles: Option<wgpu::Buffer>,
    /// The opaque triangles' indices, then the translucent ones'.
    indices: Option<wgpu::Buffer>,
    index_count: u32,
    translucent_count: u32,
    lines: Option<wgpu::Buffer>,
    line_count: u32,
    points: Option<wgpu::Buffer>,
    point_count: u32,
}

impl GpuLayer {
    /// Draws the triangles of this layer's indices `range`.
    fn draw_triangles(&self, pass: &mut wgpu::RenderPass<'_>, range: std::ops::Range<u32>) {
        if let (Some(vertices), Some(indices)) = (&self.triangles, &self.indices)
            && !range.is_empty()
        {
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(range, 0, 0..1);
        }
    }
}

struct Target {
    size: [u32; 2],
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
    blit_group: wgpu::BindGroup,
}

/// Everything the 3D view keeps on the GPU.
pub struct SceneGpu {
    tri_pipeline: wgpu::RenderPipeline,
    translucent_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    thin_pipeline: wgpu::RenderPipeline,
    point_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    uniforms: wgpu::Buffer,
    uniform_group: wgpu::BindGroup,
    layers: Vec<GpuLayer>,
    /// The extra lines (exploration), written when their version changes:
    /// those wider than [`THIN_WIDTH`] as quads (`lines`), the others as
    /// one-pixel line primitives (`triangles` holds their vertices,
    /// `index_count` their number).
    extra: GpuLayer,
    target: Option<Target>,
    resolved: Option<wgpu::TextureView>,
}

/// Creates the 3D view's GPU resources in `render_state`'s callback
/// resources. Call once when the app starts.
pub fn install(render_state: &egui_wgpu::RenderState) {
    let gpu = SceneGpu::new(&render_state.device, render_state.target_format);
    render_state.renderer.write().callback_resources.insert(gpu);
}

impl SceneGpu {
    fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        let (uniform_layout, uniforms, uniform_group) = uniform_resources(device);
        let scene = ScenePipelines::new(device, &uniform_layout);
        let (blit_layout, blit_pipeline) = blit_resources(device, target_format);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("quadplan blit"),
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..wgpu::SamplerDescriptor::default()
        });
        Self {
            tri_pipeline: scene.triangles,
            translucent_pipeline: scene.translucent,
            line_pipeline: scene.lines,
            thin_pipeline: scene.thin,
            point_pipeline: scene.points,
            blit_pipeline,
            blit_layout,
            sampler,
            uniforms,
            uniform_group,
            layers: (0..3).map(|_| GpuLayer::default()).collect(),
            extra: GpuLayer::default(),
            target: None,
            resolved: None,
        }
    }

    fn ensure_target(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        let msaa = texture(
            "quadplan msaa",
            COLOR_FORMAT,
            MSAA_SAMPLES,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let depth = texture(
            "quadplan depth",
            DEPTH_FORMAT,
            MSAA_SAMPLES,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let resolved = texture(
            "quadplan resolved",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quadplan blit"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&resolved),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        self.target = Some(Target {
            size,
            msaa,
            depth,
            blit_group,
        });
        self.resolved = Some(resolved);
    }

    fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        i: usize,
        geometry: &LayerGeometry,
        version: u64,
    ) {
        let layer = &mut self.layers[i];
        if layer.version == version {
            return;
        }
        layer.version = version;
        layer.index_count = geometry.indices.len() as u32;
        layer.translucent_count = geometry.translucent.len() as u32;
        let indices = [&geometry.indices[..], &geometry.translucent[..]].concat();
        layer.line_count = geometry.lines.len() as u32;
        layer.point_count = geometry.points.len() as u32;
        upload_into(
            device,
            queue,
            &mut layer.triangles,
            bytemuck::cast_slice(&geometry.triangles),
            wgpu::BufferUsages::VERTEX,
            "quadplan triangles",
        );
        upload_into(
            device,
            queue,
            &mut layer.indices,
            bytemuck::cast_slice(&indices),
            wgpu::BufferUsages::INDEX,
            "quadplan triangle indices",
        );
        upload_into(
            device,
            queue,
            &mut layer.lines,
            bytemuck::cast_slice(&geometry.lines),
            wgpu::BufferUsages::VERTEX,
            "quadplan lines",
        );
        upload_into(
            device,
            queue,
            &mut layer.points,
            bytemuck::cast_slice(&geometry.points),
            wgpu::BufferUsages::VERTEX,
            "quadplan points",
        );
    }
}

impl SceneGpu {
    fn upload_extra(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lines: &[LineInstance],
        version: u64,
    ) {
        if self.extra.version == version {
            return;
        }
        self.extra.version = version;
        let (thin, wide): (Vec<&LineInstance>, Vec<&LineInstance>) =
            lines.iter().partition(|l| l.width <= THIN_WIDTH);
        let wide: Vec<LineInstance> = wide.into_iter().copied().collect();
        let thin: Vec<TriVertex> = thin
            .into_iter()
            .flat_map(|l| {
                [
                    TriVertex {
                        pos: l.a,
                        color: l.color,
                    },
                    TriVertex {
                        pos: l.b,
                        color: l.color,
                    },
                ]
            })
            .collect();
        self.extra.line_count = wide.len() as u32;
        self.extra.index_count = thin.len() as u32;
        upload_into(
            device,
            queue,
            &mut self.extra.lines,
            bytemuck::cast_slice(&wide),
            wgpu::BufferUsages::VERTEX,
            "quadplan exploration lines",
        );
        upload_into(
            device,
            queue,
            &mut self.extra.triangles,
            bytemuck::cast_slice(&thin),
            wgpu::BufferUsages::VERTEX,
            "quadplan exploration thin lines",
        );
    }
}

/// Writes `bytes` into `buffer`, growing it when too small.
fn upload_into(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &mut Option<wgpu::Buffer>,
    bytes: &[u8],
    usage: wgpu::BufferUsages,
    label: &str,
) {
    if bytes.is_empty() {
        return;
    }
    let size = bytes.len() as u64;
    if buffer.as_ref().is_none_or(|b| b.size() < size) {
        *buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.next_power_of_two().max(256),
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }));
    }
    if let Some(b) = buffer {
        queue.write_buffer(b, 0, bytes);
    }
}

/// The paint callback of one frame of the 3D view.
pub struct SceneCallback {
    /// The layers to draw and their versions.
    pub layers: [Arc<LayerGeometry>; 3],
    /// Their versions.
    pub versions: [u64; 3],
    /// The extra lines (exploration) and their version.
    pub extra_lines: Arc<Vec<LineInstance>>,
    /// Version of `extra_lines`.
    pub extra_version: u64,
    /// `clip_from_world`, column-major.
    pub clip_from_world: [[f32; 4]; 4],
    /// Eye position, world.
    pub eye: [f32; 3],
    /// Where the view is on screen, points.
    pub rect: egui::Rect,
}

impl SceneCallback {
    /// The callback for `cache` seen through `clip_from_world` from `eye`.
    pub fn new(
        cache: &LayerCache,
        clip_from_world: [[f32; 4]; 4],
        eye: [f32; 3],
        rect: egui::Rect,
    ) -> Self {
        Self {
            layers: cache.layers.clone(),
            versions: cache.versions,
            extra_lines: cache.extra_lines.clone(),
            extra_version: cache.extra_version,
            clip_from_world,
            eye,
            rect,
        }
    }
}

impl CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        screen: &ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(gpu) = resources.get_mut::<SceneGpu>() else {
            return Vec::new();
        };
        let ppp = screen.pixels_per_point;
        let size = [
            ((self.rect.width() * ppp).round() as u32).clamp(1, 8192),
            ((self.rect.height() * ppp).round() as u32).clamp(1, 8192),
        ];
        gpu.ensure_target(device, size);
        for i in 0..3 {
            gpu.upload(device, queue, i, &self.layers[i], self.versions[i]);
        }
        gpu.upload_extra(device, queue, &self.extra_lines, self.extra_version);
        let uniforms = Uniforms {
            clip_from_world: self.clip_from_world,
            eye: [self.eye[0], self.eye[1], self.eye[2], 1.0],
            viewport: [size[0] as f32, size[1] as f32, ppp, 0.0],
        };
        queue.write_buffer(&gpu.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let (Some(target), Some(resolved)) = (&gpu.target, &gpu.resolved) else {
            return Vec::new();
        };
        let [r, g, b, a] = BACKGROUND;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("quadplan scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.msaa,
                depth_slice: None,
                resolve_target: Some(resolved),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        pass.set_bind_group(0, &gpu.uniform_group, &[]);
        pass.set_pipeline(&gpu.tri_pipeline);
        for layer in &gpu.layers {
            layer.draw_triangles(&mut pass, 0..layer.index_count);
        }
        pass.set_pipeline(&gpu.point_pipeline);
        for layer in &gpu.layers {
            if let (Some(buf), n @ 1..) = (&layer.points, layer.point_count) {
                pass.set_vertex_buffer(0, buf.slice(..));
                pass.draw(0..n, 0..1);
            }
        }
        if let (Some(vertices), n @ 1..) = (&gpu.extra.triangles, gpu.extra.index_count) {
            pass.set_pipeline(&gpu.thin_pipeline);
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.draw(0..n, 0..1);
        }
        pass.set_pipeline(&gpu.line_pipeline);
        for layer in gpu.layers.iter().chain([&gpu.extra]) {
            if let (Some(buf), n @ 1..) = (&layer.lines, layer.line_count) {
                pass.set_vertex_buffer(0, buf.slice(..));
                pass.draw(0..6, 0..n);
            }
        }
        // Last, over everything opaque: the translucent triangles.
        pass.set_pipeline(&gpu.translucent_pipeline);
        for l in &gpu.layers {
            l.draw_triangles(
                &mut pass,
                l.index_count..l.index_count + l.translucent_count,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(gpu) = resources.get::<SceneGpu>() else {
            return;
        };
        let Some(target) = &gpu.target else {
            return;
        };
        render_pass.set_pipeline(&gpu.blit_pipeline);
        render_pass.set_bind_group(0, &target.blit_group, &[]);
        render_pass.draw(0..3, 0..1);
    }
}
