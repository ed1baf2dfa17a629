//! The viewer's window: opening it (winit window, wgpu surface, egui), and painting each
//! frame's egui output onto the surface.

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use sinew::LoopMode;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use super::ViewerError;
use super::{App, Controls, Running, show};
use sinew_render::gpu::Gpu;
use sinew_render::renderer::Renderer;

impl App {
    pub(super) fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running, ViewerError> {
        let attrs = Window::default_attributes()
            .with_title("sinew")
            .with_inner_size(winit::dpi::LogicalSize::new(1100.0, 720.0));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(ViewerError::Window)?,
        );
        let (instance, surface, adapter) = surface_and_adapter(&window)?;
        let config = surface_config(&surface, &adapter, window.inner_size())?;
        let renderer = Renderer::new(Gpu::with_adapter(instance, adapter)?)?;
        surface.configure(&renderer.gpu.device, &config);
        let (egui_ctx, egui_state, egui_renderer) = egui_on(&window, &renderer, config.format);
        let vm = self
            .initial
            .take()
            .expect("the window is started once, with the initial model");
        let graph = self.opts.graph.clone();
        let mut shown = show(&renderer, vm, LoopMode::Loop)?;
        let status = shown.drive(graph.as_ref());
        set_visuals(&egui_ctx);
        let mut controls = initial_controls(&renderer, self.opts.dual_quaternion);
        if let Some((text, error)) = status {
            (controls.status, controls.status_error) = (text, error);
        }
        Ok(Running {
            window,
            surface,
            config,
            renderer,
            egui_ctx,
            egui_state,
            egui_renderer,
            view_tex: None,
            view_size: (640, 640),
            view_rect: egui::Rect::from_min_size(egui::pos2(290.0, 0.0), egui::vec2(580.0, 640.0)),
            shown,
            controls,
            last: Instant::now(),
            frames: 0,
            script: std::mem::take(&mut self.opts.script),
            script_next: Vec::new(),
            graph,
        })
    }
}

/// The surface's configuration for a window of `size`.
fn surface_config(
    surface: &wgpu::Surface<'static>,
    adapter: &wgpu::Adapter,
    size: winit::dpi::PhysicalSize<u32>,
) -> Result<wgpu::SurfaceConfiguration, ViewerError> {
    let caps = surface.get_capabilities(adapter);
    // A non-sRGB surface: egui writes gamma-space colours itself.
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| !f.is_srgb())
        .or(caps.formats.first().copied())
        .ok_or(ViewerError::NoSurfaceFormat)?;
    Ok(wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        format,
        color_space: wgpu::SurfaceColorSpace::Auto,
        width: size.width.max(1),
        height: size.height.max(1),
        present_mode: wgpu::PresentMode::AutoVsync,
        desired_maximum_frame_latency: 2,
        alpha_mode: caps
            .alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: vec![],
    })
}

/// egui on the window: its context, its winit input state, and its renderer drawing to
/// surfaces of `format`.
fn egui_on(
    window: &Arc<Window>,
    renderer: &Renderer,
    format: wgpu::TextureFormat,
) -> (egui::Context, egui_winit::State, egui_wgpu::Renderer) {
    let egui_ctx = egui::Context::default();
    let egui_state = egui_winit::State::new(
        egui_ctx.clone(),
        egui::ViewportId::ROOT,
        window,
        Some(window.scale_factor() as f32),
        None,
        None,
    );
    let egui_renderer = egui_wgpu::Renderer::new(
        &renderer.gpu.device,
        format,
        egui_wgpu::RendererOptions::default(),
    );
    (egui_ctx, egui_state, egui_renderer)
}

/// Readable at a glance: light text on darker panels.
fn set_visuals(egui_ctx: &egui::Context) {
    let mut visuals = egui::Visuals::dark();
    visuals.override_text_color = Some(egui::Color32::from_gray(232));
    visuals.panel_fill = egui::Color32::from_gray(30);
    visuals.extreme_bg_color = egui::Color32::from_gray(12);
    egui_ctx.set_visuals(visuals);
}

/// The controls as the viewer starts: playing in a loop, the ground on, the status line
/// naming the adapter.
fn initial_controls(renderer: &Renderer, dual_quaternion: bool) -> Controls {
    Controls {
        playing: true,
        speed: 1.0,
        mode: LoopMode::Loop,
        skeleton: false,
        wireframe: false,
        ground: true,
        light_background: false,
        yaw: 0.0,
        pitch: 0.0,
        zoom: 1.0,
        pan: Vec3::ZERO,
        path: String::new(),
        focus_path: false,
        status: format!("adapter: {}", renderer.gpu.describe()),
        status_error: false,
        frame_ms: 0.0,
        pose_ms: 0.0,
        draw_ms: 0.0,
        gpu_ms: None,
        dual_quaternion,
        morph_by_hand: false,
        selected: None,
        bone_filter: String::new(),
        show_help: false,
        loop_range: None,
        frame_selected: false,
        dialog: None,
    }
}

impl Running {
    /// Paints egui's output for this frame onto the window's surface and presents it.
    pub(super) fn present(&mut self, out: egui::FullOutput) {
        self.egui_state
            .handle_platform_output(&self.window, out.platform_output);
        let ppp = out.pixels_per_point;
        let jobs = self.egui_ctx.tessellate(out.shapes, ppp);
        let device = &self.renderer.gpu.device;
        let queue = &self.renderer.gpu.queue;
        let mut textures = out.textures_delta;
        for (id, deltas) in &textures.set {
            for delta in deltas {
                self.egui_renderer.update_texture(device, queue, *id, delta);
            }
        }
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => {
                self.surface.configure(device, &self.config);
                return;
            }
        };
        let target = frame.texture.create_view(&Default::default());
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point: ppp,
        };
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("egui"),
        });
        let extra = self
            .egui_renderer
            .update_buffers(device, queue, &mut enc, &jobs, &screen);
        {
            let pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.egui_renderer
                .render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        queue.submit(extra.into_iter().chain([enc.finish()]));
        queue.present(frame);
        for id in &textures.free {
            self.egui_renderer.free_texture(id);
        }
        // Marks the deltas handled (egui checks that in debug builds).
        textures.clear();
    }
}

/// An instance that knows the window's display (EGL needs it for OpenGL), a surface on the
/// window and an adapter that can draw to it, chosen as headless rendering chooses: the
/// backends `WGPU_BACKEND` names, or else Vulkan (Metal, DX12) first and OpenGL only where
/// those find no adapter.
fn surface_and_adapter(
    window: &Arc<Window>,
) -> Result<(wgpu::Instance, wgpu::Surface<'static>, wgpu::Adapter), ViewerError> {
    let attempt = |backends: Option<wgpu::Backends>| {
        let mut desc =
            wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(window.clone()));
        if let Some(b) = backends {
            desc.backends = b;
        }
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .map_err(ViewerError::Surface)?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(ViewerError::NoAdapter)?;
        Ok((instance, surface, adapter))
    };
    if wgpu::Backends::from_env().is_some() {
        attempt(None)
    } else {
        attempt(Some(wgpu::Backends::PRIMARY)).or_else(|_| attempt(None))
    }
}
