//! The same-run baselines: (a) a copy of as many bytes as the full skinning reads and
//! writes; (b) the book's algorithm, straightforwardly ported (M3D-shaped models only).

use std::hint::black_box;

use glam::{Vec3, Vec4};
use sinew::Model;
use sinew::fast_skin::FastSkin;

use super::pose::PoseFigures;
use super::skinning::SkinningFigures;
use super::{Subject, median_ns};

/// The baselines (ns per call).
pub(crate) struct Baselines {
    /// The memcpy of the skinned bytes.
    pub memcpy_ns: f64,
    /// Its byte count.
    pub memcpy_bytes: usize,
    /// The book's pose (final transforms), where it applies.
    pub book_pose_ns: Option<f64>,
    /// The book's full skinning, where it applies.
    pub book_skin_full_ns: Option<f64>,
}

/// Measures both baselines.
pub(crate) fn measure(
    model: &Model,
    subject: &Subject,
    pose: &PoseFigures,
    skinning: &SkinningFigures,
) -> Baselines {
    let n = skinning.vertices;
    let (read, written) = FastSkin::bytes_per_vertex();
    let bytes = n * (read + written);
    let src = vec![1u8; bytes];
    let mut dst = vec![0u8; bytes];
    let memcpy_ns = median_ns(|| {
        dst.copy_from_slice(black_box(&src));
        black_box(&dst);
    });
    let (book_pose_ns, book_skin_full_ns) = book(model, subject, pose, n);
    Baselines {
        memcpy_ns,
        memcpy_bytes: bytes,
        book_pose_ns,
        book_skin_full_ns,
    }
}

/// The book's algorithm on an M3D-shaped model with one skinned mesh whose joints are the
/// bones: (pose, full skinning) in ns, or neither.
fn book(
    model: &Model,
    subject: &Subject,
    pose: &PoseFigures,
    n: usize,
) -> (Option<f64>, Option<f64>) {
    let (skin, mesh) = (subject.skin, &model.meshes[subject.mesh]);
    let palette = &pose.palettes[skin];
    if !(subject.m3d_like
        && subject.skinned.len() == 1
        && skin == 0
        && model.skins[0]
            .joints
            .iter()
            .copied()
            .eq(0..model.skeleton.len()))
    {
        return (None, None);
    }
    let clip = &model.clips[0];
    let (start, end) = clip.time_range();
    let mut t = start;
    let mut finals = Vec::new();
    let bp = median_ns(|| {
        t += 1.0 / 60.0;
        if t > end {
            t = start;
        }
        crate::book::final_transforms(
            clip,
            &model.skeleton.parents,
            &model.skins[0].inverse_binds,
            t,
            &mut finals,
        );
        black_box(&finals);
    });
    let (mut p, mut nn, mut tt) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![Vec4::ZERO; n],
    );
    let bs = median_ns(|| {
        crate::book::skin(mesh, palette, &mut p, &mut nn, &mut tt);
        black_box(&p);
    });
    (Some(bp), Some(bs))
}
