//! Measuring a compressed clip against the raw one: virtual vertices of every bone at every
//! evaluation time, and the model's skinned vertices at every key time.

use glam::{Affine3A, Mat4, Vec3, Vec3A};

use sinew::compressed::CompressedClip;
use sinew::fast_skin::FastSkin;
use sinew::model::Model;
use sinew::transform::Transform;

use super::Settings;

/// Largest and 99th-percentile error over a set of samples (model units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    /// Largest error.
    pub max: f32,
    /// 99th percentile.
    pub p99: f32,
    /// Samples measured (bone x time, or vertex x key time).
    pub samples: usize,
}

/// Model-space (to-root) affines of `locals`, `bones` per evaluation time.
pub(crate) fn to_model(
    parents: &[Option<usize>],
    locals: &[Transform],
    bones: usize,
) -> Vec<Affine3A> {
    let mut out = vec![Affine3A::IDENTITY; locals.len()];
    fill_model(parents, locals, bones, &mut out);
    out
}

fn fill_model(parents: &[Option<usize>], locals: &[Transform], bones: usize, out: &mut [Affine3A]) {
    for (l, o) in locals
        .chunks(bones.max(1))
        .zip(out.chunks_mut(bones.max(1)))
    {
        for k in 0..l.len() {
            let t = &l[k];
            let local =
                Affine3A::from_scale_rotation_translation(t.scale, t.rotation, t.translation);
            o[k] = match parents[k] {
                Some(p) => o[p] * local,
                None => local,
            };
        }
    }
}

/// A skinned mesh: its sorted form, its skin, the bones moving each sorted vertex.
struct MeshCheck {
    fast: FastSkin,
    skin: usize,
    bones: Vec<Vec<usize>>,
    raw: Option<Vec<Vec3>>,
}

/// What [`super::compress`] measures with, sized once.
pub(crate) struct Checker<'a> {
    model: &'a Model,
    raw_model: &'a [Affine3A],
    times: &'a [f32],
    bones: usize,
    shell: f32,
    /// Raw model-space column lengths per evaluation time and bone (to measure at the shell
    /// distance in model units whatever the bone's scale).
    norms: Vec<Vec3>,
    locals: Vec<Transform>,
    model_out: Vec<Affine3A>,
    meshes: Vec<MeshCheck>,
}

impl<'a> Checker<'a> {
    pub fn new(
        model: &'a Model,
        raw_model: &'a [Affine3A],
        times: &'a [f32],
        bones: usize,
        settings: &Settings,
    ) -> Self {
        let norms = raw_model
            .iter()
            .map(|m| {
                let n = Vec3::new(
                    m.matrix3.x_axis.length(),
                    m.matrix3.y_axis.length(),
                    m.matrix3.z_axis.length(),
                );
                n.max(Vec3::splat(1e-12))
            })
            .collect();
        let frames = times.len().div_ceil(2);
        let mut meshes = Vec::new();
        if settings.mesh_tolerance.is_some() {
            for mesh in &model.meshes {
                let Some(skin) = mesh.skin.filter(|_| mesh.is_skinned()) else {
                    continue;
                };
                let Some(sk) = model.skins.get(skin) else {
                    continue;
                };
                let fast = FastSkin::new(mesh);
                let moving = fast
                    .order
                    .iter()
                    .map(|&v| {
                        let v = v as usize;
                        let mut out = Vec::new();
                        let mut add = |j: Option<&[u16; 4]>, w: Option<&[f32; 4]>| {
                            if let (Some(j), Some(w)) = (j, w) {
                                for (j, w) in j.iter().zip(w) {
                                    if *w != 0.0
                                        && let Some(&b) = sk.joints.get(*j as usize)
                                        && !out.contains(&b)
                                    {
                                        out.push(b);
                                    }
                                }
                            }
                        };
                        add(mesh.joints.get(v), mesh.weights.get(v));
                        add(mesh.extra_joints.get(v), mesh.extra_weights.get(v));
                        out
                    })
                    .collect();
                meshes.push(MeshCheck {
                    fast,
                    skin,
                    bones: moving,
                    raw: None,
                });
            }
        }
        let mut c = Checker {
            model,
            raw_model,
            times,
            bones,
            shell: settings.shell,
            norms,
            locals: vec![Transform::IDENTITY; raw_model.len()],
            model_out: vec![Affine3A::IDENTITY; raw_model.len()],
            meshes,
        };
        // Raw skinned positions at every frame, kept when they fit in 64 MB.
        for i in 0..c.meshes.len() {
            let n = c.meshes[i].fast.len();
            if n * frames * 12 <= 64 << 20 {
                let mut all = vec![Vec3::ZERO; n * frames];
                for f in 0..frames {
                    let pal = c.palette(
                        c.meshes[i].skin,
                        &raw_model[2 * f * bones..(2 * f + 1) * bones],
                    );
                    let _ = c.meshes[i]
                        .fast
                        .skin_positions(&pal, 0, &mut all[f * n..(f + 1) * n]);
                }
                c.meshes[i].raw = Some(all);
            }
        }
        c
    }

    fn palette(&self, skin: usize, m: &[Affine3A]) -> Vec<Mat4> {
        let s = &self.model.skins[skin];
        s.joints
            .iter()
            .zip(&s.inverse_binds)
            .map(|(&j, ib)| Mat4::from(m[j]) * *ib)
            .collect()
    }

    /// The compressed local transforms of the last measurement (evaluation time x bone).
    pub fn locals(&self) -> &[Transform] {
        &self.locals
    }

    /// Samples `clip` at every evaluation time into the working buffers.
    fn sample(&mut self, clip: &CompressedClip, rest: &[Transform]) {
        let b = self.bones;
        for (e, &t) in self.times.iter().enumerate() {
            let _ = clip.sample(rest, t, &mut self.locals[e * b..(e + 1) * b]);
        }
        fill_model(
            &self.model.skeleton.parents,
            &self.locals,
            b,
            &mut self.model_out,
        );
    }

    /// Virtual-vertex error of sample `i` (evaluation time x bone).
    #[inline]
    fn virtual_error(&self, i: usize) -> f32 {
        let (r, c) = (&self.raw_model[i], &self.model_out[i]);
        let dt: Vec3A = c.translation - r.translation;
        let n = self.norms[i];
        let mut worst = dt.length();
        for (axis, len) in [
            (c.matrix3.x_axis - r.matrix3.x_axis, n.x),
            (c.matrix3.y_axis - r.matrix3.y_axis, n.y),
            (c.matrix3.z_axis - r.matrix3.z_axis, n.z),
        ] {
            let d = axis * (self.shell / len);
            worst = worst.max((dt + d).length()).max((dt - d).length());
        }
        worst
    }

    /// Every (bone, evaluation time) whose error is over `target`, virtual vertices first,
    /// then skinned vertices (the bones moving each vertex that is over).
    pub fn over(
        &mut self,
        clip: &CompressedClip,
        rest: &[Transform],
        target: f32,
        mesh_target: Option<f32>,
    ) -> Vec<(usize, usize)> {
        self.sample(clip, rest);
        let b = self.bones.max(1);
        let mut out: Vec<(usize, usize)> = (0..self.raw_model.len())
            .filter(|&i| self.virtual_error(i) > target)
            .map(|i| (i % b, i / b))
            .collect();
        self.each_mesh_error(|bones, e, err| {
            if mesh_target.is_some_and(|m| err > m) {
                out.extend(bones.iter().map(|&bone| (bone, e)));
            }
        });
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Calls `f(bones moving the vertex, evaluation time, error)` for every skinned vertex
    /// at every key time.
    fn each_mesh_error(&mut self, mut f: impl FnMut(&[usize], usize, f32)) {
        let b = self.bones;
        let frames = self.times.len().div_ceil(2);
        for mi in 0..self.meshes.len() {
            let n = self.meshes[mi].fast.len();
            let mut now = vec![Vec3::ZERO; n];
            let mut then = vec![Vec3::ZERO; n];
            for fr in 0..frames {
                let span = 2 * fr * b..(2 * fr + 1) * b;
                let pal = self.palette(self.meshes[mi].skin, &self.model_out[span.clone()]);
                let m = &self.meshes[mi];
                let _ = m.fast.skin_positions(&pal, 0, &mut now);
                let raw: &[Vec3] = match &m.raw {
                    Some(all) => &all[fr * n..(fr + 1) * n],
                    None => {
                        let pal = self.palette(m.skin, &self.raw_model[span]);
                        let _ = m.fast.skin_positions(&pal, 0, &mut then);
                        &then
                    }
                };
                for (v, (a, r)) in now.iter().zip(raw).enumerate() {
                    f(&m.bones[v], 2 * fr, (*a - *r).length());
                }
            }
        }
    }

    /// Error statistics of `clip`: virtual vertices, and skinned vertices when checked.
    pub fn stats(
        &mut self,
        clip: &CompressedClip,
        rest: &[Transform],
    ) -> (ErrorStats, Option<ErrorStats>) {
        self.sample(clip, rest);
        let mut errs: Vec<f32> = (0..self.raw_model.len())
            .map(|i| self.virtual_error(i))
            .collect();
        let virt = stats_of(&mut errs);
        if self.meshes.is_empty() {
            return (virt, None);
        }
        // A histogram for the skinned vertices (there may be tens of millions of samples):
        // 64 bins per octave, so the percentile is within 1.1 % of the exact one.
        let mut hist = vec![0usize; HIST_BINS];
        let (mut max, mut count) = (0.0f32, 0usize);
        self.each_mesh_error(|_, _, e| {
            max = max.max(e);
            count += 1;
            hist[bin(e)] += 1;
        });
        let need = (count as f64 * 0.99).ceil() as usize;
        let mut seen = 0;
        let mut p99 = max;
        for (i, h) in hist.iter().enumerate() {
            seen += h;
            if seen >= need {
                p99 = bin_top(i).min(max);
                break;
            }
        }
        let mesh = ErrorStats {
            max,
            p99,
            samples: count,
        };
        (virt, Some(mesh))
    }
}

fn stats_of(errs: &mut [f32]) -> ErrorStats {
    if errs.is_empty() {
        return ErrorStats::default();
    }
    let n = errs.len();
    let max = errs.iter().copied().fold(0.0, f32::max);
    let k = ((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1;
    let (_, p99, _) = errs.select_nth_unstable_by(k, f32::total_cmp);
    ErrorStats {
        max,
        p99: *p99,
        samples: n,
    }
}

const HIST_BINS: usize = 64 * 64;

/// Histogram bin of an error: 64 per octave from 2^-44.
fn bin(e: f32) -> usize {
    if e <= 0.0 || !e.is_finite() {
        return if e > 0.0 { HIST_BINS - 1 } else { 0 };
    }
    (((e.log2() + 44.0) * 64.0).max(0.0) as usize).min(HIST_BINS - 1)
}

/// The upper edge of bin `i`.
fn bin_top(i: usize) -> f32 {
    ((i + 1) as f32 / 64.0 - 44.0).exp2()
}
