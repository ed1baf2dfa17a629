//! The interactive viewer: a winit window with egui controls around the 3D view.
//!
//! Left-drag orbits, right-drag pans, the wheel zooms. The left panel lists the clips
//! (choosing one cross-fades to it) and has play/pause, speed, a time scrubber, the loop
//! mode, skeleton and wireframe toggles, the frame time, and a path field to open another
//! model (dropping a file on the window works too). The right panel is the layer stack
//! (`viewer::layers`): fade time and sync, per-layer clip, weight, mask bone and additive toggle,
//! and root motion with the camera following. The 3D view is rendered offscreen and shown as
//! an egui image.

mod layers;
mod morph;

use morph::morph_sliders;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use sinew::{Frame, LoopMode, Model};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

use crate::gpu::{Gpu, RenderError};
use crate::renderer::{ModelGpu, RenderOptions, Renderer};
use crate::scene::{Camera, bounds_over_clip, facing};
use crate::texture::Textures;

/// A model to show: its name, the model and its decoded textures.
pub struct ViewerModel {
    /// Shown in the panel.
    pub name: String,
    /// The model.
    pub model: Model,
    /// Decoded textures by material map name.
    pub textures: Textures,
}

/// Loads a model file for the viewer (the renderer itself never parses files).
pub type Loader = Box<dyn Fn(&Path) -> Result<ViewerModel, String>>;

/// Viewer start-up options.
#[derive(Clone, Debug, Default)]
pub struct ViewerOptions {
    /// Close after this many frames (for scripted runs and tests).
    pub exit_after: Option<u32>,
    /// Read the 3D view back when closing after `exit_after` frames ([`run`] returns it; the
    /// caller writes it, the renderer never writes files).
    pub screenshot: bool,
    /// Start with dual-quaternion skinning (the panel toggles it).
    pub dual_quaternion: bool,
}

struct Shown {
    vm: ViewerModel,
    gpu: ModelGpu,
    anim: layers::Animator,
    frame: Frame,
    bounds: (Vec3, Vec3),
    home: Camera,
}

struct Controls {
    playing: bool,
    speed: f32,
    mode: LoopMode,
    skeleton: bool,
    wireframe: bool,
    yaw: f32,
    pitch: f32,
    zoom: f32,
    pan: Vec3,
    path: String,
    status: String,
    frame_ms: f32,
    /// Dual-quaternion skinning instead of linear.
    dual_quaternion: bool,
    /// Morph weights set by the sliders (else the clips play them).
    morph_by_hand: bool,
}

struct Running {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    view_tex: Option<egui::TextureId>,
    view_size: (u32, u32),
    shown: Shown,
    controls: Controls,
    last: Instant,
    frames: u32,
}

struct App {
    initial: Option<ViewerModel>,
    loader: Loader,
    opts: ViewerOptions,
    running: Option<Running>,
    error: Option<RenderError>,
    shot: Option<image::RgbaImage>,
}

fn show(renderer: &Renderer, vm: ViewerModel, mode: LoopMode) -> Result<Shown, RenderError> {
    let gpu = renderer.upload(&vm.model, &vm.textures)?;
    let clip = if vm.model.clips.is_empty() {
        None
    } else {
        Some(0)
    };
    let bounds = bounds_over_clip(&vm.model, clip);
    let home = Camera::framing(bounds.0, bounds.1, 1.0, facing(&vm.model));
    let anim = layers::Animator::new(&vm.model, mode);
    let frame = Frame::new(&vm.model);
    Ok(Shown {
        vm,
        gpu,
        anim,
        frame,
        bounds,
        home,
    })
}

impl Shown {
    /// Frames the camera on the chosen clip as it plays now (in place with root motion).
    fn reframe(&mut self) {
        self.bounds = self.anim.bounds_in_place(&self.vm.model);
        let (lo, hi) = self.bounds;
        self.home = Camera::framing(lo, hi, 1.0, facing(&self.vm.model));
    }
}

impl App {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running, RenderError> {
        let attrs = Window::default_attributes()
            .with_title("sinew")
            .with_inner_size(winit::dpi::LogicalSize::new(1100.0, 720.0));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| RenderError::Device(format!("cannot open a window: {e}")))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| RenderError::Device(format!("cannot create a surface: {e}")))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let caps = surface.get_capabilities(&adapter);
        // A non-sRGB surface: egui writes gamma-space colours itself.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| RenderError::Device("the surface offers no format".into()))?;
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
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
        };
        let renderer = Renderer::new(Gpu::with_adapter(instance, adapter)?)?;
        surface.configure(&renderer.gpu.device, &config);
        let egui_ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            None,
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &renderer.gpu.device,
            format,
            egui_wgpu::RendererOptions::default(),
        );
        let vm = self
            .initial
            .take()
            .ok_or_else(|| RenderError::Model("no model".into()))?;
        let shown = show(&renderer, vm, LoopMode::Loop)?;
        let controls = Controls {
            playing: true,
            speed: 1.0,
            mode: LoopMode::Loop,
            skeleton: false,
            wireframe: false,
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            pan: Vec3::ZERO,
            path: String::new(),
            status: format!("adapter: {}", renderer.gpu.describe()),
            frame_ms: 0.0,
            dual_quaternion: self.opts.dual_quaternion,
            morph_by_hand: false,
        };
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
            shown,
            controls,
            last: Instant::now(),
            frames: 0,
        })
    }
}

impl Running {
    fn open(&mut self, path: &Path, loader: &Loader) {
        match loader(path)
            .and_then(|vm| show(&self.renderer, vm, self.controls.mode).map_err(|e| e.to_string()))
        {
            Ok(s) => {
                self.shown = s;
                self.controls.status = format!("opened {}", path.display());
                (
                    self.controls.yaw,
                    self.controls.pitch,
                    self.controls.zoom,
                    self.controls.pan,
                ) = (0.0, 0.0, 1.0, Vec3::ZERO);
            }
            Err(e) => self.controls.status = format!("cannot open {}: {e}", path.display()),
        }
    }

    fn camera(&self) -> Camera {
        let c = self
            .shown
            .home
            .orbit(self.controls.yaw, self.controls.pitch, self.controls.zoom);
        // The camera follows the character wherever root motion takes it.
        let follow = self.controls.pan + self.shown.anim.offset();
        Camera {
            eye: c.eye + follow,
            target: c.target + follow,
            ..c
        }
    }

    /// One frame: advance, pose, draw the 3D view offscreen, run the UI, paint the window.
    fn redraw(&mut self, loader: &Loader) -> Result<(), RenderError> {
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f32();
        self.last = now;
        self.controls.frame_ms = 0.9 * self.controls.frame_ms + 0.1 * dt * 1000.0;
        let s = &mut self.shown;
        let step = if self.controls.playing { dt } else { 0.0 };
        s.anim
            .update(
                &s.vm.model,
                step,
                self.controls.speed,
                self.controls.mode,
                &mut s.frame.locals,
            )
            .and_then(|()| s.frame.pose_from_locals(&s.vm.model))
            .map_err(|e| RenderError::Model(e.to_string()))?;
        s.frame.skinning = if self.controls.dual_quaternion {
            sinew::Skinning::DualQuaternion
        } else {
            sinew::Skinning::Linear
        };
        if !self.controls.morph_by_hand {
            s.frame
                .morph_weights_from_mixer(&s.vm.model, &s.anim.rig, &s.anim.mixer)
                .map_err(|e| RenderError::Model(e.to_string()))?;
        }

        // The 3D view at the size the panel had last frame.
        let (w, h) = self.view_size;
        let opts = RenderOptions {
            width: w,
            height: h,
            skeleton: self.controls.skeleton,
            wireframe: self.controls.wireframe,
            ..Default::default()
        };
        let camera = self.camera();
        let s = &self.shown;
        // The ground and shadow go where the character is.
        let offset = s.anim.offset();
        let bounds = (s.bounds.0 + offset, s.bounds.1 + offset);
        let view = self
            .renderer
            .render_offscreen(&s.gpu, &s.vm.model, &s.frame, &camera, bounds, &opts)
            .clone();
        let device = &self.renderer.gpu.device;
        match self.view_tex {
            Some(id) => self.egui_renderer.update_egui_texture_from_wgpu_texture(
                device,
                &view,
                wgpu::FilterMode::Linear,
                id,
            ),
            None => {
                self.view_tex = Some(self.egui_renderer.register_native_texture(
                    device,
                    &view,
                    wgpu::FilterMode::Linear,
                ))
            }
        }

        let input = self.egui_state.take_egui_input(&self.window);
        let ctx = self.egui_ctx.clone();
        let mut open: Option<PathBuf> = None;
        let mut new_size = self.view_size;
        let has_wire = self.renderer.has_wireframe();
        let tex = self.view_tex.expect("registered above");
        let shown = &mut self.shown;
        let c = &mut self.controls;
        let out = ctx.run_ui(input, |ui| {
            egui::Panel::left("controls")
                .resizable(false)
                .exact_size(250.0)
                .show(ui, |ui| {
                    ui.heading("sinew");
                    ui.label(&shown.vm.name);
                    ui.horizontal(|ui| {
                        ui.text_edit_singleline(&mut c.path);
                        if ui.button("Open").clicked() && !c.path.is_empty() {
                            open = Some(PathBuf::from(&c.path));
                        }
                    });
                    ui.separator();
                    ui.label("Clips");
                    let clips: Vec<String> = shown
                        .vm
                        .model
                        .clips
                        .iter()
                        .map(|c| c.name.clone())
                        .collect();
                    for (i, name) in clips.iter().enumerate() {
                        if ui.radio(shown.anim.clip == Some(i), name).clicked() {
                            shown.anim.choose(i, c.mode);
                            shown.reframe();
                        }
                    }
                    if clips.is_empty() {
                        ui.label("(no clips: rest pose)");
                    }
                    ui.separator();
                    ui.horizontal(|ui| {
                        if ui
                            .button(if c.playing { "Pause" } else { "Play" })
                            .clicked()
                        {
                            c.playing = !c.playing;
                        }
                        egui::ComboBox::from_id_salt("loop")
                            .selected_text(format!("{:?}", c.mode))
                            .show_ui(ui, |ui| {
                                for m in [
                                    LoopMode::Loop,
                                    LoopMode::Clamp,
                                    LoopMode::PingPong,
                                    LoopMode::Reset,
                                ] {
                                    ui.selectable_value(&mut c.mode, m, format!("{m:?}"));
                                }
                            });
                    });
                    ui.add(egui::Slider::new(&mut c.speed, -2.0..=2.0).text("speed"));
                    if let Some(p) = shown.anim.base_layer().map(|l| &mut l.player) {
                        let mut t = p.time();
                        let r = ui.add(
                            egui::Slider::new(&mut t, p.start()..=p.end().max(p.start() + 1e-3))
                                .text("time"),
                        );
                        if r.changed() {
                            c.playing = false;
                            p.seek(t);
                        }
                    }
                    ui.separator();
                    ui.checkbox(&mut c.skeleton, "skeleton");
                    ui.add_enabled(has_wire, egui::Checkbox::new(&mut c.wireframe, "wireframe"));
                    ui.horizontal(|ui| {
                        ui.label("skinning");
                        ui.radio_value(&mut c.dual_quaternion, false, "linear");
                        ui.radio_value(&mut c.dual_quaternion, true, "dual quat.");
                    });
                    morph_sliders(ui, shown, c);
                    if ui.button("Reset view").clicked() {
                        (c.yaw, c.pitch, c.zoom, c.pan) = (0.0, 0.0, 1.0, Vec3::ZERO);
                    }
                    ui.separator();
                    ui.label(format!(
                        "frame {:.2} ms ({:.0} fps)",
                        c.frame_ms,
                        1000.0 / c.frame_ms.max(0.01)
                    ));
                    ui.label(format!(
                        "{} vertices, {} bones",
                        shown.vm.model.vertex_count(),
                        shown.vm.model.skeleton.len()
                    ));
                    ui.label(egui::RichText::new(&c.status).small());
                });
            egui::Panel::right("layers")
                .resizable(false)
                .exact_size(230.0)
                .show(ui, |ui| {
                    let reframe = egui::ScrollArea::vertical()
                        .show(ui, |ui| shown.anim.ui(ui, &shown.vm.model))
                        .inner;
                    if let Some(clip) = shown.anim.pending_fade.take() {
                        shown.anim.choose(clip, c.mode);
                        shown.reframe();
                    } else if reframe {
                        shown.reframe();
                    }
                });
            egui::CentralPanel::no_frame().show(ui, |ui| {
                let avail = ui.available_size();
                let ppp = ui.ctx().pixels_per_point();
                new_size = (
                    ((avail.x * ppp) as u32).clamp(16, 4096),
                    ((avail.y * ppp) as u32).clamp(16, 4096),
                );
                let r = ui.add(egui::Image::new((tex, avail)).sense(egui::Sense::click_and_drag()));
                if r.dragged_by(egui::PointerButton::Primary) {
                    c.yaw -= r.drag_delta().x * 0.01;
                    c.pitch += r.drag_delta().y * 0.01;
                }
                if r.dragged_by(egui::PointerButton::Secondary) {
                    let size = (shown.bounds.1 - shown.bounds.0).length();
                    c.pan += Vec3::new(-r.drag_delta().x, r.drag_delta().y, 0.0) * size * 0.002;
                }
                if r.hovered() {
                    let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                    c.zoom = (c.zoom * (1.0 - scroll * 0.002)).clamp(0.05, 20.0);
                }
            });
        });
        self.view_size = new_size;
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
                return Ok(());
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
        if let Some(p) = open {
            self.open(&p, loader);
        }
        self.frames += 1;
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(r) => self.running = Some(r),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = &mut self.running else { return };
        let _ = r.egui_state.on_window_event(&r.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                r.config.width = size.width.max(1);
                r.config.height = size.height.max(1);
                r.surface.configure(&r.renderer.gpu.device, &r.config);
            }
            WindowEvent::DroppedFile(path) => r.open(&path, &self.loader),
            WindowEvent::RedrawRequested => {
                if let Err(e) = r.redraw(&self.loader) {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                if self.opts.exit_after.is_some_and(|n| r.frames >= n) {
                    if self.opts.screenshot {
                        match r.renderer.read_target() {
                            Ok(img) => self.shot = Some(img),
                            Err(e) => self.error = Some(e),
                        }
                    }
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }
}

/// Opens the viewer window on `initial` and runs until it is closed; returns the screenshot
/// when [`ViewerOptions::screenshot`] asked for one.
pub fn run(
    initial: ViewerModel,
    loader: Loader,
    opts: ViewerOptions,
) -> Result<Option<image::RgbaImage>, RenderError> {
    let event_loop = EventLoop::new().map_err(|e| {
        RenderError::Device(format!(
            "cannot start the window system (is there a display?): {e}"
        ))
    })?;
    let mut app = App {
        initial: Some(initial),
        loader,
        opts,
        running: None,
        error: None,
        shot: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| RenderError::Device(e.to_string()))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.shot),
    }
}
