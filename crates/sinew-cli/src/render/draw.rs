//! Drawing `sinew render`'s frames: the model uploaded once, then one character, a `--pose`
//! still or a crowd posed and drawn per frame.

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use sinew::{Character, Model, Rig};
use sinew_formats::pose_spec::PoseSpec;
use sinew_render::{Camera, ModelGpu, RenderOptions, Renderer, bounds_of_frame, bounds_over_clip};

use super::camera::Framing;
use super::crowd::Crowd;
use super::plan::Plan;
use super::{Args, Fit};
use crate::graph::Playback;
use crate::load::load_textures;

/// The GPU, the uploaded model and what each frame draws.
pub struct Scene<'m> {
    model: &'m Model,
    /// The headless renderer.
    pub renderer: Renderer,
    gpu: ModelGpu,
    character: Character,
    crowd: Option<Crowd>,
    /// A graph played instead of a clip (`--graph`), with its drive; and its state at time
    /// 0, to play again from (a sheet's next direction).
    graph: Option<(Playback, Playback)>,
    /// The box the camera fits for `--fit clip`: the whole clip's motion (or the still's
    /// pose), grown to hold a crowd.
    clip_bounds: (Vec3, Vec3),
    /// How the camera is aimed.
    pub framing: Framing,
    fit: Option<Fit>,
    opts: RenderOptions,
}

impl<'m> Scene<'m> {
    /// Uploads `model` with its textures and frames it for the plan's frames.
    pub fn open(
        a: &Args,
        plan: &Plan,
        model: &'m Model,
        rig: &Rig,
        spec: Option<&mut PoseSpec>,
        graph: Option<(sinew::graph::Graph, sinew_formats::graph_file::Drive)>,
    ) -> Result<Self> {
        let textures = load_textures(model, a.model.as_deref(), a.textures.as_deref());
        let renderer = Renderer::headless()?;
        let gpu = renderer.upload(model, &textures)?;
        let mut seen = std::collections::HashSet::new();
        for w in &gpu.warnings {
            if seen.insert(w.clone()) {
                eprintln!("warning: {w}");
            }
        }
        let mut character = Character::new(rig);
        character.skinning = a.skinning;
        // A still of a layer stack is framed on that pose; a clip on its whole motion, a
        // graph on its motion at the frames drawn.
        let graph = graph.map(|(g, d)| Playback::new(g, d, rig, 60.0));
        let one_bounds = match (spec, &graph) {
            (Some(spec), _) => {
                spec.evaluate(rig, &mut character)?;
                character.skin(rig, false)?;
                bounds_of_frame(model, &character)
            }
            (None, Some(p)) => graph_bounds(model, rig, p, plan)?,
            (None, None) => bounds_over_clip(model, plan.clip),
        };
        let crowd = a.crowd.map(|n| Crowd::new(n, one_bounds, rig, a.skinning));
        let clip_bounds = crowd.as_ref().map_or(one_bounds, |c| c.bounds(one_bounds));
        let front = sinew_render::facing(model);
        let mut framing = Framing::new(a, plan.size, front, crowd.is_some());
        framing.share_distance(clip_bounds);
        // A motion without a mesh (BVH) is drawn as its bones.
        let opts = RenderOptions {
            width: plan.size.0,
            height: plan.size.1,
            skeleton: a.skeleton || model.vertex_count() == 0,
            ground: !a.no_ground,
            background: a.background,
            ..Default::default()
        };
        Ok(Scene {
            model,
            renderer,
            gpu,
            character,
            crowd,
            graph: graph.map(|p| (p.clone(), p)),
            clip_bounds,
            framing,
            fit: a.fit,
            opts,
        })
    }

    /// Poses and draws the frame at clip time `t` seen from direction `d`.
    pub fn draw(
        &mut self,
        plan: &Plan,
        rig: &Rig,
        spec: Option<&mut PoseSpec>,
        t: f32,
        d: u32,
    ) -> Result<(RgbaImage, Camera)> {
        let animated = plan.kind.animated();
        let distance = self.framing.distance;
        if let Some(crowd) = &mut self.crowd {
            crowd.pose(rig, plan.clip, (plan.start, plan.end), t, animated)?;
            let renderer = &mut self.renderer;
            renderer.update_instances(
                &mut self.gpu,
                self.model,
                &crowd.characters,
                &crowd.worlds,
            )?;
            let camera = self.framing.camera(self.clip_bounds, d, distance);
            let img =
                renderer.render_instances(&self.gpu, &camera, self.clip_bounds, &self.opts)?;
            return Ok((img, camera));
        }
        match (spec, &mut self.graph) {
            (Some(spec), _) => spec.evaluate(rig, &mut self.character)?,
            (None, Some((p, start))) => {
                if (t as f64) < p.time() {
                    *p = start.clone();
                }
                p.play_to(rig, t as f64, &mut self.character.locals)?;
                self.character.pose_from_locals(rig)?;
            }
            (None, None) => self.character.pose(rig, plan.clip, t)?,
        }
        let fit = self
            .fit
            .unwrap_or(if animated { Fit::Clip } else { Fit::Frame });
        let bounds = match fit {
            Fit::Frame => {
                self.character.skin(rig, false)?;
                bounds_of_frame(self.model, &self.character)
            }
            Fit::Clip => self.clip_bounds,
        };
        let camera = self.framing.camera(bounds, d, distance);
        let img = self.renderer.render(
            &self.gpu,
            self.model,
            &self.character,
            &camera,
            self.clip_bounds,
            &self.opts,
        )?;
        Ok((img, camera))
    }
}

/// The box around the skinned mesh at every frame the plan draws of a graph (played on a
/// copy of its playback).
fn graph_bounds(model: &Model, rig: &Rig, p: &Playback, plan: &Plan) -> Result<(Vec3, Vec3)> {
    let mut p = p.clone();
    let mut c = Character::new(rig);
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for i in 0..plan.per_direction {
        p.play_to(rig, plan.time_of(i) as f64, &mut c.locals)?;
        c.pose_from_locals(rig)?;
        c.skin(rig, false)?;
        let (a, b) = bounds_of_frame(model, &c);
        (lo, hi) = (lo.min(a), hi.max(b));
    }
    Ok((lo, hi))
}

/// A progress bar for animations (hidden for a still).
pub fn progress_bar(plan: &Plan) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(plan.total as u64)
        .with_message(format!("rendering {}", plan.out.display()));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if !plan.kind.animated() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}
