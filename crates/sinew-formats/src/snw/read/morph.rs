//! Reading the `Morph` and `ClipMorph` sections (version 2).

use glam::Vec3;
use sinew::compressed::CompressedClip;
use sinew::morph::{MAX_MORPH_TARGETS, MorphChannel, MorphTarget};
use sinew::{Interpolation, Mesh};

use super::{Section, SnwError, floats};

/// A `Morph` section: the targets and default weights of an earlier mesh.
pub(super) fn read_morph_targets(w: &mut Section, meshes: &mut [Mesh]) -> Result<(), SnwError> {
    let mi = w.u("morph mesh")? as usize;
    let Some(n) = meshes.get(mi).map(Mesh::vertex_count) else {
        return Err(w.err(format!("morph mesh {mi} of {} read so far", meshes.len())));
    };
    if !meshes[mi].morph_targets.is_empty() {
        return Err(w.err(format!("mesh {mi}: a second morph section")));
    }
    let nw = w.count("morph weights", 1)?;
    let weights = w.f(nw, "morph weights")?;
    let nt = w.count("morph targets", 4)?;
    if nt > MAX_MORPH_TARGETS {
        return Err(w.err(format!("{nt} morph targets (at most {MAX_MORPH_TARGETS})")));
    }
    let mut targets = Vec::with_capacity(nt);
    for _ in 0..nt {
        let name = w.string("morph target name")?;
        let c = w.take(3, "morph offset counts")?;
        let (cp, cn, ct) = (c[0] as usize, c[1] as usize, c[2] as usize);
        for k in [cp, cn, ct] {
            if k != 0 && k != n {
                return Err(w.err(format!("morph offsets: {k} for {n} vertices")));
            }
        }
        let positions: Vec<Vec3> = floats(w, cp, 3, "morph positions")?;
        let normals: Vec<Vec3> = floats(w, cn, 3, "morph normals")?;
        let tangents: Vec<Vec3> = floats(w, ct, 3, "morph tangents")?;
        targets.push(MorphTarget {
            name,
            positions: positions.into(),
            normals: normals.into(),
            tangents: tangents.into(),
        });
    }
    meshes[mi].morph_targets = targets;
    meshes[mi].morph_weights = weights;
    Ok(())
}

/// A `ClipMorph` section: the morph-weight channels of an earlier clip.
pub(super) fn read_clip_morph(
    w: &mut Section,
    clips: &mut [CompressedClip],
) -> Result<(), SnwError> {
    let ci = w.u("morph clip")? as usize;
    if ci >= clips.len() {
        return Err(w.err(format!("morph clip {ci} of {} read so far", clips.len())));
    }
    if !clips[ci].morph.is_empty() {
        return Err(w.err(format!("clip {ci}: a second morph section")));
    }
    let n = w.count("morph channels", 5)?;
    let mut channels = Vec::with_capacity(n);
    for _ in 0..n {
        let h = w.take(5, "morph channel")?;
        let (node, targets, interp) = (h[0] as usize, h[1] as usize, h[2]);
        let (keys, values) = (h[3] as usize, h[4] as usize);
        let interpolation = match interp {
            0 => Interpolation::Linear,
            1 => Interpolation::Step,
            2 => Interpolation::CubicSpline,
            i => return Err(w.err(format!("morph interpolation {i} (0, 1 or 2)"))),
        };
        if keys.saturating_add(values) > w.w.len() - w.pos {
            return Err(w.err(format!(
                "morph channel: {keys} keys and {values} values do not fit the section"
            )));
        }
        let times = w.f(keys, "morph key times")?;
        let values = w.f(values, "morph weights")?;
        channels.push(MorphChannel {
            node,
            targets,
            interpolation,
            times,
            values,
        });
    }
    clips[ci].morph = channels;
    Ok(())
}
