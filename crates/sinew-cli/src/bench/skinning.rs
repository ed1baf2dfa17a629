//! Skinning figures: every skinned mesh by its skin's palette (positions only and full, one
//! thread and all of rayon's), and the deformation job on the largest mesh (linear, dual
//! quaternion, linear after morph targets).

use std::hint::black_box;

use anyhow::Result;
use sinew::Model;
use sinew::fast_skin::FastSkin;

use super::pose::PoseFigures;
use super::{Subject, median_ns};

/// The skinning figures (ns per call) and what they ran on.
pub(crate) struct SkinningFigures {
    /// Skinned vertices over every skinned mesh.
    pub vertices: usize,
    /// Skinned meshes.
    pub meshes: usize,
    /// Vertices of the largest mesh (the deformation job's).
    pub deform_vertices: usize,
    /// Where its influence groups (1/2/3/4/8) end.
    pub group_ends: [usize; 5],
    /// Positions only, one thread.
    pub positions_ns: f64,
    /// Positions, normals and tangents, one thread.
    pub full_ns: f64,
    /// The same on rayon's threads.
    pub full_threads_ns: f64,
    /// Rayon's thread count.
    pub threads: usize,
    /// The deformation job, linear.
    pub lbs_ns: f64,
    /// The deformation job, dual quaternion.
    pub dq_ns: f64,
    /// The deformation job, linear after this many morph targets.
    pub morph_targets: usize,
    /// ... in ns.
    pub morph_ns: f64,
}

/// Measures skinning with the palettes of the last pose.
pub(crate) fn measure(
    model: &Model,
    subject: &Subject,
    pose: &PoseFigures,
) -> Result<SkinningFigures> {
    let mesh = &model.meshes[subject.mesh];
    let palettes = &pose.palettes;
    let all: Vec<(FastSkin, usize)> = subject
        .skinned
        .iter()
        .map(|&i| {
            let m = &model.meshes[i];
            (FastSkin::new(m), m.skin.unwrap_or(0))
        })
        .collect();
    let mut outs: Vec<sinew::skin::SkinnedVertices> = all.iter().map(|(f, _)| f.output()).collect();
    let n: usize = all.iter().map(|(f, _)| f.len()).sum();
    let skin_positions_ns = median_ns(|| {
        for ((f, s), o) in all.iter().zip(&mut outs) {
            f.skin_positions(&palettes[*s], 0, &mut o.positions)
                .unwrap();
        }
        black_box(&outs);
    });
    let skin_full_ns = median_ns(|| {
        for ((f, s), o) in all.iter().zip(&mut outs) {
            f.skin_full(
                &palettes[*s],
                0,
                &mut o.positions,
                &mut o.normals,
                &mut o.tangents,
            )
            .unwrap();
        }
        black_box(&outs);
    });
    let threads = rayon::current_num_threads();
    let full_threads_ns = skin_on_threads(&all, &mut outs, palettes, n, threads);
    let fast = FastSkin::new(mesh);
    let (lbs_ns, dq_ns, morph_targets, morph_ns) =
        measure_deform(mesh, &fast, &palettes[subject.skin]);
    Ok(SkinningFigures {
        vertices: n,
        meshes: all.len(),
        deform_vertices: fast.len(),
        group_ends: fast.group_ends,
        positions_ns: skin_positions_ns,
        full_ns: skin_full_ns,
        full_threads_ns,
        threads,
        lbs_ns,
        dq_ns,
        morph_targets,
        morph_ns,
    })
}

/// The same meshes split over rayon's threads (contiguous ranges of each mesh's sorted
/// order, all meshes' ranges in one parallel loop).
fn skin_on_threads(
    all: &[(FastSkin, usize)],
    outs: &mut [sinew::skin::SkinnedVertices],
    palettes: &[Vec<glam::Mat4>],
    n: usize,
    threads: usize,
) -> f64 {
    use rayon::prelude::*;
    let chunk = n.div_ceil(threads).clamp(1, 4096);
    median_ns(|| {
        let mut jobs = Vec::new();
        for ((f, s), o) in all.iter().zip(outs.iter_mut()) {
            let parts = o
                .positions
                .chunks_mut(chunk)
                .zip(o.normals.chunks_mut(chunk))
                .zip(o.tangents.chunks_mut(chunk))
                .enumerate();
            for (i, ((p, nn), t)) in parts {
                jobs.push((f, *s, i * chunk, p, nn, t));
            }
        }
        jobs.into_par_iter()
            .for_each(|(f, s, at, p, nn, t)| f.skin_full(&palettes[s], at, p, nn, t).unwrap());
        black_box(&*outs);
    })
}

/// The deformation job in the mesh's order: linear, dual quaternion, and linear after morph
/// targets (every target at weight 0.5, each moving every vertex, where the mesh has none of
/// its own); (lbs, dq, morph targets, morph) in ns.
fn measure_deform(
    mesh: &sinew::Mesh,
    fast: &FastSkin,
    palette: &[glam::Mat4],
) -> (f64, f64, usize, f64) {
    let mut in_order = sinew::skin::SkinnedVertices::for_mesh(mesh);
    let mut deform_scratch = sinew::deform::DeformScratch::for_skin(fast, palette.len());
    let mut deform_ns = |f: &FastSkin, w: &[f32], method: sinew::Skinning| {
        median_ns(|| {
            f.deform(palette, w, method, &mut deform_scratch, &mut in_order)
                .unwrap();
            black_box(&in_order.positions);
        })
    };
    let lbs_ns = deform_ns(fast, &[], sinew::Skinning::Linear);
    let dq_ns = deform_ns(fast, &[], sinew::Skinning::DualQuaternion);
    let mut morphed = mesh.clone();
    if morphed.morph_targets.is_empty() {
        morphed.morph_targets = (0..4)
            .map(|k| sinew::morph::MorphTarget {
                name: format!("bench{k}"),
                positions: mesh.normals.iter().map(|n| *n * 0.01).collect(),
                normals: mesh.normals.iter().map(|n| *n * 0.1).collect(),
                tangents: Vec::new().into(),
            })
            .collect();
    }
    let morph_fast = FastSkin::new(&morphed);
    let morph_targets = morphed.morph_targets.len();
    let morph_ns = deform_ns(
        &morph_fast,
        &vec![0.5; morph_targets],
        sinew::Skinning::Linear,
    );
    (lbs_ns, dq_ns, morph_targets, morph_ns)
}
