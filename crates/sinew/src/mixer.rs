//! The per-character animation state a game holds: a stack of layers, each played by its
//! own [`Player`], blended into one local pose every update, with cross-fades, phase-synced
//! locomotion, events and root motion.
//!
//! ```
//! use sinew::mixer::{CrossFade, Mixer};
//! use sinew::{LoopMode, Rig};
//! use sinew_offline::demo;
//!
//! let model = demo::build();
//! let rig = Rig::build(&model).unwrap();
//! let mut mixer = Mixer::new(&rig);
//! let walk = model.find_clip("walk").unwrap();
//! let wave = model.find_clip("wave").unwrap();
//! mixer.play(&rig, walk, LoopMode::Loop).unwrap();
//! let mut locals = model.skeleton.rest.clone();
//! mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
//! // Fade to the wave over a quarter second, keeping the phase.
//! mixer.cross_fade(&rig, wave, CrossFade::new(0.25).synced()).unwrap();
//! for _ in 0..30 {
//!     mixer.update(&rig, 1.0 / 60.0, &mut locals).unwrap();
//! }
//! assert_eq!(mixer.layers().len(), 1); // the walk faded out and was removed
//! ```

use std::sync::Arc;

use crate::blend::{DEFAULT_THRESHOLD, Layer, blend_layers};
use crate::error::{JobError, check_len};
use crate::events::wraps;
pub use crate::events::{Event, EventKind, marker_passes};
use crate::fade::Fade;
pub use crate::fade::{CrossFade, Ramp};
use crate::player::{LoopMode, Player, Step};
use crate::rig::{Rig, RigId};
use crate::root_motion::{Motion, MotionSum, RootMotion};
use crate::sample::{Animation, Cursor};
use crate::transform::Transform;

/// Most layers a mixer holds (normal and additive together).
pub const MAX_LAYERS: usize = 16;

/// Most events one update reports; more are counted in [`Mixer::dropped_events`].
pub const MAX_EVENTS: usize = 256;

/// Event room reserved up front (it grows, up to [`MAX_EVENTS`], only when an update reports
/// more at once).
const EVENTS_RESERVED: usize = 16;

/// Settings of a new layer (see [`Mixer::add_layer`]).
#[derive(Clone, Debug)]
pub struct LayerOptions {
    /// Layer weight (normal layers: > 0 counts; additive: negative subtracts).
    pub weight: f32,
    /// Loop mode.
    pub mode: LoopMode,
    /// Playback rate.
    pub speed: f32,
    /// Per-joint weights (see [`crate::mask::build_mask`]), shared between characters.
    pub mask: Option<Arc<[f32]>>,
    /// Advance with the other synced layers by normalised phase.
    pub sync: bool,
}

impl Default for LayerOptions {
    fn default() -> Self {
        Self {
            weight: 1.0,
            mode: LoopMode::Loop,
            speed: 1.0,
            mask: None,
            sync: false,
        }
    }
}

/// One layer of a [`Mixer`]: a player over one animation of the rig, its weight and mask.
#[derive(Clone, Debug)]
pub struct MixLayer {
    /// Playback state; its clip index is the rig's animation index.
    pub player: Player,
    /// Sampling cursor (fits every animation of the rig).
    pub cursor: Cursor,
    /// Current weight (moved by a running fade).
    pub weight: f32,
    /// Per-joint weights.
    pub mask: Option<Arc<[f32]>>,
    /// Advance by normalised phase with the other synced layers.
    pub sync: bool,
    additive: bool,
    fade: Option<Fade>,
    pose: Vec<Transform>,
    step: Step,
}

impl MixLayer {
    /// True for a layer playing an additive (delta) animation.
    pub fn is_additive(&self) -> bool {
        self.additive
    }

    /// True while a fade moves this layer's weight.
    pub fn is_fading(&self) -> bool {
        self.fade.is_some()
    }

    /// The local pose sampled at the last update (deltas for an additive layer); not kept
    /// when the layer is the mixer's only one at full weight (it is sampled straight into
    /// the output then).
    pub fn pose(&self) -> &[Transform] {
        &self.pose
    }

    /// What the last update's player step covered.
    pub fn last_step(&self) -> Step {
        self.step
    }

    fn mask_at(&self, bone: usize) -> f32 {
        self.mask.as_ref().map_or(1.0, |m| m[bone])
    }
}

/// A character's layer stack (see the module note). Built once per character; updates
/// allocate nothing once the layers exist.
#[derive(Clone, Debug)]
pub struct Mixer {
    layers: Vec<MixLayer>,
    spare: Vec<MixLayer>,
    /// Blend threshold (see [`crate::blend`]).
    pub threshold: f32,
    /// Root motion extraction, off by default.
    pub root_motion: Option<RootMotion>,
    /// The character's placement, moved by root motion at each update.
    pub world: Motion,
    motion: Motion,
    events: Vec<Event>,
    dropped: usize,
    bones: usize,
    rig: RigId,
}

impl Default for Mixer {
    /// An empty stack that belongs to no rig (every rig is refused until it is replaced by
    /// [`Mixer::new`]).
    fn default() -> Self {
        Self {
            layers: Vec::new(),
            spare: Vec::new(),
            threshold: DEFAULT_THRESHOLD,
            root_motion: None,
            world: Motion::IDENTITY,
            motion: Motion::IDENTITY,
            events: Vec::new(),
            dropped: 0,
            bones: 0,
            rig: RigId::NONE,
        }
    }
}

impl Mixer {
    /// An empty stack for `rig`'s characters (it poses the rest pose until a layer is
    /// added); it refuses any other rig.
    pub fn new(rig: &Rig) -> Self {
        Self {
            layers: Vec::with_capacity(2),
            spare: Vec::new(),
            threshold: DEFAULT_THRESHOLD,
            root_motion: None,
            world: Motion::IDENTITY,
            motion: Motion::IDENTITY,
            events: Vec::with_capacity(EVENTS_RESERVED),
            dropped: 0,
            bones: rig.bone_count(),
            rig: rig.id(),
        }
    }

    /// The layers, bottom first.
    pub fn layers(&self) -> &[MixLayer] {
        &self.layers
    }

    /// One layer, to change its weight, speed, mask or time.
    pub fn layer_mut(&mut self, index: usize) -> Option<&mut MixLayer> {
        self.layers.get_mut(index)
    }

    /// Events of the last update.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Events the last update could not report (past [`MAX_EVENTS`]).
    pub fn dropped_events(&self) -> usize {
        self.dropped
    }

    /// Bytes this mixer holds on the heap (layers, poses, cursors, event room).
    pub fn heap_bytes(&self) -> usize {
        let layer =
            |l: &MixLayer| l.pose.capacity() * size_of::<Transform>() + l.cursor.heap_bytes();
        (self.layers.capacity() + self.spare.capacity()) * size_of::<MixLayer>()
            + self
                .layers
                .iter()
                .chain(&self.spare)
                .map(layer)
                .sum::<usize>()
            + self.events.capacity() * size_of::<Event>()
    }

    /// Root motion of the last update (identity when off), in the character's frame.
    pub fn motion(&self) -> Motion {
        self.motion
    }

    /// Adds a layer playing animation `animation` of `rig` from its start; returns its index.
    pub fn add_layer(
        &mut self,
        rig: &Rig,
        animation: usize,
        options: LayerOptions,
    ) -> Result<usize, JobError> {
        rig.check_handle("Mixer", self.rig)?;
        if self.layers.len() >= MAX_LAYERS {
            return Err(JobError::Index {
                what: "mixer layer (too many)",
                index: self.layers.len(),
                len: MAX_LAYERS,
            });
        }
        if !options.weight.is_finite() {
            return Err(JobError::Value {
                what: "layer weight (must be finite)",
                value: options.weight,
            });
        }
        if let Some(m) = &options.mask {
            check_len("layer mask", self.bones, m.len())?;
        }
        let mut player = Player::new(rig.animations(), animation, options.mode)?;
        player.speed = options.speed;
        let mut layer = match self.spare.pop() {
            Some(l) if l.cursor_fits(rig) => l,
            _ => MixLayer {
                player,
                cursor: rig.cursor(),
                weight: 0.0,
                mask: None,
                sync: false,
                additive: false,
                fade: None,
                pose: Vec::new(),
                step: Step::default(),
            },
        };
        layer.player = player;
        layer.weight = options.weight;
        layer.mask = options.mask;
        layer.sync = options.sync;
        layer.additive = rig.is_additive(animation);
        layer.fade = None;
        layer.step = Step::default();
        self.layers.push(layer);
        // A lone layer is sampled straight into the output; blending needs a pose per layer.
        if self.layers.len() > 1 {
            for l in &mut self.layers {
                l.pose.resize(self.bones, Transform::IDENTITY);
            }
        }
        Ok(self.layers.len() - 1)
    }

    /// Removes layer `index` (its buffers are kept for the next layer added).
    pub fn remove_layer(&mut self, index: usize) -> Option<()> {
        if index >= self.layers.len() {
            return None;
        }
        let l = self.layers.remove(index);
        self.spare.push(l);
        Some(())
    }

    /// Switches layer `index` to another animation of `rig` (a clip or its additive form),
    /// at the same normalised time; weight, mask and fade are kept.
    pub fn set_animation(
        &mut self,
        rig: &Rig,
        index: usize,
        animation: usize,
    ) -> Result<(), JobError> {
        rig.check_handle("Mixer", self.rig)?;
        let layers = self.layers.len();
        let l = self.layers.get_mut(index).ok_or(JobError::Index {
            what: "mixer layer",
            index,
            len: layers,
        })?;
        let x = l.player.normalized_time();
        l.player.set_clip(rig.animations(), animation)?;
        let p = &mut l.player;
        p.seek(p.start() + x * (p.end() - p.start()));
        l.additive = rig.is_additive(animation);
        Ok(())
    }

    /// Replaces every layer with one playing `animation` at weight 1.
    pub fn play(&mut self, rig: &Rig, animation: usize, mode: LoopMode) -> Result<usize, JobError> {
        rig.check_handle("Mixer", self.rig)?;
        rig.animation(animation)?;
        while !self.layers.is_empty() {
            self.remove_layer(self.layers.len() - 1);
        }
        self.add_layer(
            rig,
            animation,
            LayerOptions {
                mode,
                ..Default::default()
            },
        )
    }

    /// Fades every normal layer out (each removed when it reaches 0) and a new layer playing
    /// `animation` in to weight 1, over `fade.duration` seconds; returns the new layer's
    /// index. With `fade.sync`, the new layer starts at the normalised time of the heaviest
    /// normal layer and they advance together by normalised phase.
    pub fn cross_fade(
        &mut self,
        rig: &Rig,
        animation: usize,
        fade: CrossFade,
    ) -> Result<usize, JobError> {
        rig.check_handle("Mixer", self.rig)?;
        if !(fade.duration.is_finite() && fade.duration >= 0.0) {
            return Err(JobError::Value {
                what: "cross-fade duration (must be finite and >= 0)",
                value: fade.duration,
            });
        }
        let lead = self
            .layers
            .iter()
            .filter(|l| !l.additive)
            .max_by(|a, b| a.weight.total_cmp(&b.weight))
            .map(|l| l.player.normalized_time());
        // Fades started faster than they end: make room by dropping the faintest layer that
        // is already fading out.
        if self.layers.len() >= MAX_LAYERS
            && let Some(i) = self
                .layers
                .iter()
                .enumerate()
                .filter(|(_, l)| l.fade.is_some_and(|f| f.remove))
                .min_by(|a, b| a.1.weight.total_cmp(&b.1.weight))
                .map(|(i, _)| i)
        {
            self.remove_layer(i);
        }
        let index = self.add_layer(
            rig,
            animation,
            LayerOptions {
                weight: 0.0,
                mode: fade.mode,
                sync: fade.sync,
                ..Default::default()
            },
        )?;
        if fade.sync
            && let Some(x) = lead
        {
            let p = &mut self.layers[index].player;
            p.seek(p.start() + x * (p.end() - p.start()));
        }
        for (i, l) in self.layers.iter_mut().enumerate() {
            if l.additive {
                continue;
            }
            let (to, remove) = if i == index {
                (1.0, false)
            } else {
                (0.0, true)
            };
            if fade.sync {
                l.sync = true;
            }
            l.fade = Some(Fade {
                from: l.weight,
                to,
                elapsed: 0.0,
                duration: fade.duration,
                ramp: fade.ramp,
                remove,
            });
        }
        self.advance_fades(0.0);
        // Removals keep the order, and the new layer was pushed last.
        Ok(self.layers.len() - 1)
    }

    /// Moves every fade by `dt` seconds; removes layers whose fade-out ended.
    fn advance_fades(&mut self, dt: f32) {
        for l in &mut self.layers {
            if let Some(f) = &mut l.fade {
                f.elapsed += dt.max(0.0);
                let x = if f.duration > 0.0 {
                    f.elapsed / f.duration
                } else {
                    1.0
                };
                l.weight = f.from + (f.to - f.from) * f.ramp.at(x);
                if x >= 1.0 {
                    l.weight = f.to;
                    if !f.remove {
                        l.fade = None;
                    }
                }
            }
        }
        let mut i = 0;
        while i < self.layers.len() {
            let l = &self.layers[i];
            if l.fade.is_some_and(|f| f.remove && l.weight == f.to) {
                self.remove_layer(i);
            } else {
                i += 1;
            }
        }
    }

    /// Advances every layer by `dt` seconds (wall clock), samples them, extracts root motion
    /// and blends normal then additive layers into `out` (local transforms, one per bone).
    /// Allocates nothing.
    pub fn update(&mut self, rig: &Rig, dt: f32, out: &mut [Transform]) -> Result<(), JobError> {
        self.check_update(rig, out)?;
        self.events.clear();
        self.dropped = 0;
        // Fades first: a layer whose fade-out ends now (weight 0) is removed before it plays.
        self.advance_fades(dt);
        let sync_len = self.sync_length();
        let rest = &rig.skeleton().rest;
        // One full-weight, unmasked normal layer: sampled straight into `out`, exactly.
        let direct = matches!(self.layers.as_slice(), [l] if !l.additive && l.mask.is_none()
            && l.weight >= self.threshold);
        let mut motion = MotionSum::default();
        for (li, l) in self.layers.iter_mut().enumerate() {
            let anim = rig.animation(l.player.clip())?;
            let was_finished = l.player.is_finished();
            l.advance(dt, sync_len);
            l.report_events(li, anim, was_finished, &mut self.events, &mut self.dropped);
            let root_motion = self.root_motion.as_ref();
            l.sample_pose(rig, anim, root_motion, direct, out, &mut motion)?;
        }
        if self.root_motion.is_none() {
            self.motion = Motion::IDENTITY;
        } else {
            self.motion = motion.average(self.threshold);
            self.world = self.world.then(self.motion);
        }
        if direct {
            return Ok(());
        }
        self.blend(rest, out)
    }

    /// Checks what [`Mixer::update`] indexes with: the rig, the output's length, the root
    /// motion bone and the layers' masks.
    fn check_update(&self, rig: &Rig, out: &[Transform]) -> Result<(), JobError> {
        rig.check_handle("Mixer", self.rig)?;
        check_len("Mixer::update output", self.bones, out.len())?;
        if let Some(rm) = &self.root_motion
            && rm.bone >= self.bones
        {
            return Err(JobError::Index {
                what: "root motion bone",
                index: rm.bone,
                len: self.bones,
            });
        }
        // Masks can be replaced through `layer_mut`: check them before any is indexed.
        for l in &self.layers {
            if let Some(m) = &l.mask {
                check_len("layer mask", self.bones, m.len())?;
            }
        }
        Ok(())
    }

    /// The synced layers' durations averaged by weight (0 when none plays): the length of
    /// the cycle they advance through together.
    fn sync_length(&self) -> f64 {
        let (mut sw, mut sl) = (0.0f64, 0.0f64);
        for l in self.layers.iter().filter(|l| l.sync && l.weight > 0.0) {
            sw += l.weight as f64;
            sl += l.weight as f64 * l.player.duration();
        }
        if sw > 0.0 { sl / sw } else { 0.0 }
    }

    /// Blends the layers' sampled poses into `out` (no advancing or sampling).
    fn blend(&self, rest: &[Transform], out: &mut [Transform]) -> Result<(), JobError> {
        let empty = Layer::new(&[], 0.0);
        let mut normal = [empty; MAX_LAYERS];
        let mut additive = [empty; MAX_LAYERS];
        let (mut n, mut a) = (0, 0);
        for l in &self.layers {
            let mut layer = Layer::new(&l.pose, l.weight);
            if let Some(m) = &l.mask {
                layer = layer.masked(m);
            }
            if l.additive {
                additive[a] = layer;
                a += 1;
            } else {
                normal[n] = layer;
                n += 1;
            }
        }
        blend_layers(rest, &normal[..n], &additive[..a], self.threshold, out)
    }
}

impl MixLayer {
    fn cursor_fits(&self, rig: &Rig) -> bool {
        self.cursor.lines() >= rig.time_lines()
    }

    /// Moves the player by `dt` seconds, or for a synced layer by the same share of the
    /// synced cycle (`sync_len` seconds) as the others; keeps what the step covered.
    #[inline]
    fn advance(&mut self, dt: f32, sync_len: f64) {
        self.step = if self.sync && sync_len > 0.0 {
            let d = dt as f64 * self.player.speed as f64 * self.player.duration() / sync_len;
            self.player.advance_by(d)
        } else {
            self.player.advance(dt)
        };
    }

    /// Reports what the last step of layer `li` (playing `anim`) passed: its markers, loops
    /// and the end; past [`MAX_EVENTS`] the events are counted in `dropped`.
    #[inline]
    fn report_events(
        &self,
        li: usize,
        anim: &Animation,
        was_finished: bool,
        events: &mut Vec<Event>,
        dropped: &mut usize,
    ) {
        // At most the room left is pushed; the rest is counted, not looped over (a huge
        // step can pass a marker billions of times).
        let mut push = |kind, n: u64| {
            let room = (MAX_EVENTS - events.len()) as u64;
            for _ in 0..n.min(room) {
                events.push(Event {
                    layer: li,
                    animation: self.player.clip(),
                    kind,
                    weight: self.weight,
                });
            }
            let over = usize::try_from(n.saturating_sub(room)).unwrap_or(usize::MAX);
            *dropped = dropped.saturating_add(over);
        };
        for (m, marker) in anim.markers.iter().enumerate() {
            let n = marker_passes(&self.player, self.step, marker.time);
            push(EventKind::Marker(m), n);
        }
        push(EventKind::Looped, wraps(&self.player, self.step));
        if !was_finished && self.player.is_finished() {
            push(EventKind::Finished, 1);
        }
    }

    /// Samples `anim` at the player's time into `out` (when `direct`) or the layer's pose;
    /// for a normal layer with root motion on, adds the root's step to `motion` and keeps
    /// the root in place.
    #[inline]
    fn sample_pose(
        &mut self,
        rig: &Rig,
        anim: &Animation,
        root_motion: Option<&RootMotion>,
        direct: bool,
        out: &mut [Transform],
        motion: &mut MotionSum,
    ) -> Result<(), JobError> {
        let rest = &rig.skeleton().rest;
        let base = if self.additive { rig.identity() } else { rest };
        let root_weight = root_motion.map_or(0.0, |rm| self.weight * self.mask_at(rm.bone));
        if !direct && self.pose.len() != out.len() {
            // Only after layers were removed down to a lone, muted one.
            self.pose.resize(out.len(), Transform::IDENTITY);
        }
        let pose: &mut [Transform] = if direct { out } else { &mut self.pose };
        anim.sample(&mut self.cursor, base, self.player.time(), pose)?;
        if let Some(rm) = root_motion
            && !self.additive
        {
            if root_weight > 0.0 {
                let d = rm.step(anim, &rest[rm.bone], &self.player, self.step);
                motion.add(d, root_weight);
            }
            rm.in_place(anim, &rest[rm.bone], pose);
        }
        Ok(())
    }
}
