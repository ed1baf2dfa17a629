//! The interactive viewer: a winit window with egui controls around the 3D view.
//!
//! Left-drag orbits, right-drag pans, the wheel zooms (within limits: the camera stays
//! outside the character); a click picks a bone. The left panel opens models (a path field
//! that takes Enter, a native file dialog, or a file dropped on the window), lists the
//! clips (choosing one cross-fades to it) and has play/pause, speed, the loop mode, the
//! overlay, wireframe, ground and background toggles, skinning, morph sliders, the bone
//! tree with a search and the selected bone's transforms, and a stats line. Under the view,
//! the timeline (`viewer::timeline`): playhead, key ticks of the selected bone or clip,
//! frame steps and a loop range. The right panel is the layer stack (`viewer::layers`).
//! Keyboard shortcuts (`viewer::keys`) are listed by the help overlay (F1). Scripted input
//! (`viewer::script`) drives all of it for tests. The 3D view is rendered offscreen and
//! shown as an egui image.

#![warn(missing_docs)]

mod bones;
mod error;
mod graph_panel;
mod keys;
mod layers;
mod morph;
mod panel;
pub mod script;

/// The clock's step a frame in a scripted run (`Options::script` not empty), seconds.
pub const SCRIPTED_STEP: f32 = 1.0 / 60.0;

mod timeline;
mod view;
mod window;

use morph::morph_sliders;
use panel::left_panel;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use sinew::{Character, LoopMode, Model};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

pub use error::{LoadError, ViewerError};
pub use graph_panel::{GraphBuilder, GraphSource};
use sinew_render::renderer::{ModelGpu, RenderOptions, Renderer};
use sinew_render::scene::{Camera, bounds_over_clip, facing};
use sinew_render::texture::Textures;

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
pub type Loader = Box<dyn Fn(&Path) -> Result<ViewerModel, LoadError>>;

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
    /// Scripted input, step by step ([`script`]).
    pub script: Vec<script::Step>,
    /// An animation graph to drive each model with (built for each model opened; one it
    /// does not fit plays its clips as usual).
    pub graph: Option<GraphSource>,
}

/// What the viewer showed when it closed: its screenshot (when asked for) and its state,
/// for scripted runs to check.
#[derive(Clone, Debug, Default)]
pub struct Finished {
    /// The 3D view's last picture (sRGB), with [`ViewerOptions::screenshot`].
    pub screenshot: Option<image::RgbaImage>,
    /// The model shown (its name in the panel).
    pub model: String,
    /// The clip playing, by name.
    pub clip: Option<String>,
    /// Whether it was playing.
    pub playing: bool,
    /// The base layer's clip time.
    pub time: Option<f32>,
    /// The selected bone, by name.
    pub selected: Option<String>,
    /// The zoom factor (1: the framing; smaller is closer).
    pub zoom: f32,
    /// The loop range, if one is set.
    pub loop_range: Option<(f32, f32)>,
    /// Whether the help overlay was open.
    pub help: bool,
    /// With a graph: the base layer's current state.
    pub graph_state: Option<String>,
    /// With a graph: its parameters by name.
    pub graph_parameters: Vec<(String, f32)>,
    /// The status line.
    pub status: String,
    /// Frames drawn.
    pub frames: u32,
    /// The camera's distance from what it looks at, and the character's bounding radius
    /// (the zoom keeps the first above 0.8 of the second).
    pub eye_distance: f32,
    /// See [`Finished::eye_distance`].
    pub radius: f32,
}

/// A clip and the selected bone (or none): what the timeline's ticks are made for.
type TickKey = (usize, Option<usize>);

struct Shown {
    vm: ViewerModel,
    gpu: ModelGpu,
    anim: layers::Animator,
    frame: Character,
    bounds: (Vec3, Vec3),
    home: Camera,
    /// The closest zoom: the eye stays outside the character's bounding sphere.
    min_zoom: f32,
    /// Each bone's children, for the bone tree (made once per model).
    children: Vec<Vec<usize>>,
    /// The timeline's ticks, for the (clip, bone) they were made for.
    ticks: Option<(TickKey, Vec<f32>)>,
}

struct Controls {
    playing: bool,
    speed: f32,
    mode: LoopMode,
    skeleton: bool,
    wireframe: bool,
    ground: bool,
    light_background: bool,
    yaw: f32,
    pitch: f32,
    zoom: f32,
    pan: Vec3,
    path: String,
    /// Give the path field the keyboard on the next frame.
    focus_path: bool,
    status: String,
    status_error: bool,
    frame_ms: f32,
    /// CPU time of the last pose (sample, blend, to-root), and of encoding the 3D view.
    pose_ms: f32,
    draw_ms: f32,
    /// GPU time of the 3D view's pass (skinning is in its vertex shader), where measurable.
    gpu_ms: Option<f32>,
    /// Dual-quaternion skinning instead of linear.
    dual_quaternion: bool,
    /// Morph weights set by the sliders (else the clips play them).
    morph_by_hand: bool,
    /// The selected bone.
    selected: Option<usize>,
    bone_filter: String,
    show_help: bool,
    /// Clip time range the playhead loops in.
    loop_range: Option<(f32, f32)>,
    /// Character the selected bone (or the character) on the next frame.
    frame_selected: bool,
    /// A file dialog's answer, while one is open.
    dialog: Option<std::sync::mpsc::Receiver<Option<PathBuf>>>,
}

impl Controls {
    fn reset_view(&mut self) {
        (self.yaw, self.pitch, self.zoom, self.pan) = (0.0, 0.0, 1.0, Vec3::ZERO);
    }

    /// The file dialog's answer, once it has one, replaces `open` (`None`: it was
    /// cancelled).
    fn take_dialog_answer(&mut self, open: &mut Option<PathBuf>) {
        if let Some(rx) = &self.dialog
            && let Ok(answer) = rx.try_recv()
        {
            self.dialog = None;
            *open = answer;
        }
    }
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
    /// Where the 3D view was drawn last frame (points), for scripted clicks.
    view_rect: egui::Rect,
    shown: Shown,
    controls: Controls,
    last: Instant,
    frames: u32,
    script: Vec<script::Step>,
    /// Scripted events held for the next frame (a click's release).
    script_next: Vec<egui::Event>,
    /// The graph each model opened is driven by.
    graph: Option<GraphSource>,
}

struct App {
    initial: Option<ViewerModel>,
    loader: Loader,
    opts: ViewerOptions,
    running: Option<Running>,
    error: Option<ViewerError>,
    finished: Finished,
}

fn show(renderer: &Renderer, vm: ViewerModel, mode: LoopMode) -> Result<Shown, ViewerError> {
    let gpu = renderer.upload(&vm.model, &vm.textures)?;
    let clip = if vm.model.clips.is_empty() {
        None
    } else {
        Some(0)
    };
    let bounds = bounds_over_clip(&vm.model, clip);
    let anim = layers::Animator::new(&vm.model, mode)?;
    let frame = Character::new(&anim.rig);
    let mut s = Shown {
        vm,
        gpu,
        anim,
        frame,
        bounds,
        home: Camera::framing(bounds.0, bounds.1, 1.0, Vec3::Z),
        min_zoom: 0.05,
        children: Vec::new(),
        ticks: None,
    };
    let sk = &s.vm.model.skeleton;
    s.children = vec![Vec::new(); sk.len()];
    for (b, p) in sk.parents.iter().enumerate() {
        if let Some(p) = p {
            s.children[*p].push(b);
        }
    }
    s.frame_home();
    Ok(s)
}

impl Shown {
    /// Drives the character by `graph` (built for this model), or by the layer stack when
    /// there is none or it does not fit; the status line to show, if any (an error flag).
    fn drive(&mut self, graph: Option<&GraphSource>) -> Option<(String, bool)> {
        let g = graph?;
        match (g.build)(&self.vm.model, &mut self.anim.rig) {
            Ok(built) => {
                self.anim.graph = Some(graph_panel::Driven::new(
                    g.name.clone(),
                    built,
                    &self.anim.rig,
                ));
                Some((format!("graph {} drives {}", g.name, self.vm.name), false))
            }
            Err(e) => Some((
                format!("graph {} does not fit {}: {e}", g.name, self.vm.name),
                true,
            )),
        }
    }

    /// Frames the camera on the chosen clip as it plays now (in place with root motion).
    fn reframe(&mut self) {
        self.bounds = self.anim.bounds_in_place(&self.vm.model);
        self.frame_home();
    }

    fn frame_home(&mut self) {
        let (lo, hi) = self.bounds;
        self.home = Camera::framing(lo, hi, 1.0, facing(&self.vm.model));
        let radius = ((hi - lo) * 0.5).length();
        let dist = (self.home.eye - self.home.target).length().max(1e-6);
        self.min_zoom = (0.8 * radius / dist).clamp(0.01, 1.0);
    }
}

impl Running {
    fn open(&mut self, path: &Path, loader: &Loader) {
        let shown = loader(path)
            .map_err(|source| ViewerError::Load {
                path: path.display().to_string(),
                source,
            })
            .and_then(|vm| show(&self.renderer, vm, self.controls.mode));
        match shown {
            Ok(s) => {
                self.shown = s;
                self.controls.status = format!("opened {}", path.display());
                self.controls.status_error = false;
                if let Some((text, error)) = self.shown.drive(self.graph.as_ref()) {
                    (self.controls.status, self.controls.status_error) = (text, error);
                }
                self.controls.reset_view();
                self.controls.selected = None;
                self.controls.loop_range = None;
            }
            Err(e) => {
                self.controls.status = match e {
                    ViewerError::Load { .. } => error::with_causes(&e),
                    e => format!("cannot open {}: {}", path.display(), error::with_causes(&e)),
                };
                self.controls.status_error = true;
            }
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
    fn redraw(&mut self, loader: &Loader) -> Result<(), ViewerError> {
        self.advance()?;
        let camera = self.camera();
        self.draw_view(&camera);
        // A scripted drop takes the path a dropped file does.
        let (input, mut open) = self.frame_input(&camera);
        self.controls.take_dialog_answer(&mut open);
        let out = self.run_ui(input, &camera, &mut open);
        self.present(out);
        if let Some(p) = open {
            self.open(&p, loader);
        }
        self.frames += 1;
        Ok(())
    }

    /// Advances the clock and the animation, poses the character, and applies "frame
    /// selected" and the zoom limits.
    fn advance(&mut self) -> Result<(), ViewerError> {
        let now = Instant::now();
        // A scripted run steps a fixed 1/60 s a frame, so that it replays the same however
        // fast the machine draws (a software renderer under load takes far longer a frame).
        let elapsed = (now - self.last).as_secs_f32();
        let dt = if self.script.is_empty() {
            elapsed
        } else {
            SCRIPTED_STEP
        };
        self.last = now;
        self.controls.frame_ms = 0.9 * self.controls.frame_ms + 0.1 * elapsed * 1000.0;
        let posing = Instant::now();
        let s = &mut self.shown;
        let step = if self.controls.playing { dt } else { 0.0 };
        s.anim.update(
            &s.vm.model,
            step,
            self.controls.speed,
            self.controls.mode,
            &mut s.frame.locals,
        )?;
        timeline::keep_in_loop(s, &self.controls);
        s.frame.pose_from_locals(&s.anim.rig)?;
        s.frame.skinning = if self.controls.dual_quaternion {
            sinew::Skinning::DualQuaternion
        } else {
            sinew::Skinning::Linear
        };
        if !self.controls.morph_by_hand {
            s.frame
                .morph_weights_from_mixer(&s.anim.rig, &s.anim.mixer)?;
        }
        let c = &mut self.controls;
        c.pose_ms = 0.9 * c.pose_ms + 0.1 * posing.elapsed().as_secs_f32() * 1000.0;
        // "Frame selected": the camera's target on the bone (or back on the character).
        if std::mem::take(&mut c.frame_selected) {
            match c.selected {
                Some(b) => {
                    let at = s.frame.to_root[b].w_axis.truncate();
                    c.pan = at - s.home.target - s.anim.offset();
                    c.zoom = (0.45f32).max(s.min_zoom);
                }
                None => c.reset_view(),
            }
        }
        c.zoom = c.zoom.clamp(s.min_zoom, 8.0);
        Ok(())
    }

    /// Draws the 3D view offscreen at the size the panel had last frame, and gives it to
    /// egui as the view's texture.
    fn draw_view(&mut self, camera: &Camera) {
        let (w, h) = self.view_size;
        let opts = RenderOptions {
            width: w,
            height: h,
            skeleton: self.controls.skeleton,
            wireframe: self.controls.wireframe,
            ground: self.controls.ground,
            background: if self.controls.light_background {
                [0.78, 0.8, 0.84, 1.0]
            } else {
                sinew_render::renderer::BACKGROUND
            },
            ..Default::default()
        };
        self.renderer.set_highlight(self.controls.selected);
        let drawing = Instant::now();
        let s = &self.shown;
        // The ground and shadow go where the character is.
        let offset = s.anim.offset();
        let bounds = (s.bounds.0 + offset, s.bounds.1 + offset);
        let view = self
            .renderer
            .render_offscreen(&s.gpu, &s.vm.model, &s.frame, camera, bounds, &opts)
            .clone();
        self.controls.draw_ms =
            0.9 * self.controls.draw_ms + 0.1 * drawing.elapsed().as_secs_f32() * 1000.0;
        // The pass's GPU time, where timestamp queries exist (read every 10th frame: the
        // read waits for the GPU).
        if self.frames.is_multiple_of(10) {
            self.controls.gpu_ms = self.renderer.last_draw_gpu_ms();
        }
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
    }

    /// This frame's input: the window system's events and this frame's scripted steps
    /// (`camera` places a click on a joint), and the path of a scripted drop.
    fn frame_input(&mut self, camera: &Camera) -> (egui::RawInput, Option<PathBuf>) {
        let (w, h) = self.view_size;
        let mut input = self.egui_state.take_egui_input(&self.window);
        // Scripted steps for this frame join the window system's events.
        input.events.append(&mut self.script_next);
        let ppp = self.egui_ctx.pixels_per_point();
        let joint = |name: &str| {
            let b = self.shown.vm.model.skeleton.find(name)?;
            let c = camera.view_proj(w as f32 / h as f32) * self.shown.frame.to_root[b].w_axis;
            let n = c.truncate() / c.w.max(1e-6);
            let px = egui::vec2((n.x * 0.5 + 0.5) * w as f32, (0.5 - n.y * 0.5) * h as f32);
            Some(self.view_rect.min + px / ppp)
        };
        let mut dropped = None;
        for step in self.script.iter().filter(|s| s.frame == self.frames) {
            match &step.action {
                script::Action::FocusPath => self.controls.focus_path = true,
                script::Action::Drop(p) => dropped = Some(p.clone()),
                _ => {}
            }
            let (now, next) = script::events(&step.action, self.view_rect, joint);
            input.events.extend(now);
            self.script_next.extend(next);
        }
        (input, dropped)
    }

    /// Runs the UI on `input`: the panels around the 3D view, the view itself and the help
    /// overlay; a model to open goes to `open`. Keeps where and how large the view was.
    fn run_ui(
        &mut self,
        input: egui::RawInput,
        camera: &Camera,
        open: &mut Option<PathBuf>,
    ) -> egui::FullOutput {
        let ctx = self.egui_ctx.clone();
        let mut new_size = self.view_size;
        let mut view_rect = self.view_rect;
        let has_wire = self.renderer.has_wireframe();
        let palette_path = if self.renderer.uses_storage_palette() {
            "storage"
        } else {
            "uniform"
        };
        let tex = self.view_tex.expect("registered by draw_view");
        let shown = &mut self.shown;
        let c = &mut self.controls;
        let out = ctx.run_ui(input, |ui| {
            keys::handle(ui.ctx(), shown, c);
            egui::Panel::left("controls")
                .resizable(true)
                .default_size(290.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        left_panel(ui, shown, c, has_wire, palette_path, open);
                    });
                });
            egui::Panel::right("layers")
                .resizable(false)
                .exact_size(230.0)
                .show(ui, |ui| layers_panel(ui, shown, c));
            egui::Panel::bottom("timeline").show(ui, |ui| timeline::ui(ui, shown, c));
            egui::CentralPanel::no_frame().show(ui, |ui| {
                view::ui(ui, tex, shown, c, camera, &mut new_size, &mut view_rect);
            });
            keys::help(ui.ctx(), c);
        });
        self.view_rect = view_rect;
        self.view_size = new_size;
        out
    }
}

/// The right panel: the layer stack, and the cross-fade or new framing it asks for.
fn layers_panel(ui: &mut egui::Ui, shown: &mut Shown, c: &Controls) {
    if let Some(g) = &mut shown.anim.graph {
        egui::ScrollArea::vertical().show(ui, |ui| g.ui(ui));
        return;
    }
    let reframe = egui::ScrollArea::vertical()
        .show(ui, |ui| shown.anim.ui(ui, &shown.vm.model))
        .inner;
    if let Some(clip) = shown.anim.pending_fade.take() {
        shown.anim.choose(clip, c.mode);
        shown.reframe();
    } else if reframe {
        shown.reframe();
    }
}

impl Running {
    /// The state a scripted run checks, written into `f` (its screenshot kept).
    fn finish(&mut self, f: &mut Finished) {
        let s = &mut self.shown;
        let c = &self.controls;
        let m = &s.vm.model;
        f.model = s.vm.name.clone();
        f.clip = s.anim.clip.map(|i| m.clips[i].name.clone());
        f.playing = c.playing;
        f.time = s.anim.base_layer().map(|l| l.player.time());
        f.selected = c.selected.map(|b| m.skeleton.names[b].clone());
        f.zoom = c.zoom;
        f.loop_range = c.loop_range;
        f.help = c.show_help;
        f.graph_state = s.anim.graph.as_ref().map(|g| g.state_name());
        f.graph_parameters = s
            .anim
            .graph
            .as_ref()
            .map_or_else(Vec::new, |g| g.parameters());
        f.status = c.status.clone();
        f.frames = self.frames;
        let cam = self.camera();
        f.eye_distance = (cam.eye - cam.target).length();
        f.radius = ((self.shown.bounds.1 - self.shown.bounds.0) * 0.5).length();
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
                            Ok(img) => self.finished.screenshot = Some(img),
                            Err(e) => self.error = Some(e.into()),
                        }
                    }
                    r.finish(&mut self.finished);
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

/// Opens the viewer window on `initial` and runs until it is closed; returns what it
/// showed (with the screenshot when [`ViewerOptions::screenshot`] asked for one).
pub fn run(
    initial: ViewerModel,
    loader: Loader,
    opts: ViewerOptions,
) -> Result<Finished, ViewerError> {
    let event_loop = EventLoop::new().map_err(ViewerError::EventLoop)?;
    let mut app = App {
        initial: Some(initial),
        loader,
        opts,
        running: None,
        error: None,
        finished: Finished::default(),
    };
    event_loop
        .run_app(&mut app)
        .map_err(ViewerError::EventLoop)?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.finished),
    }
}
