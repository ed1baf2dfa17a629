//! Reading the sections of version 4: `Colors` (the vertex colours of a mesh read before),
//! `ClipRate` (the frame rate of a clip read before) and `Units` (metres per model unit).

use glam::Vec4;
use sinew::Mesh;
use sinew::compressed::CompressedClip;

use super::{Section, SnwError, floats};

/// A `Colors` section: the vertex colours (RGBA) of an earlier mesh, one per vertex.
pub(super) fn read_colors(w: &mut Section, meshes: &mut [Mesh]) -> Result<(), SnwError> {
    let mi = w.u("colour mesh")? as usize;
    let Some(n) = meshes.get(mi).map(Mesh::vertex_count) else {
        return Err(w.err(format!("colour mesh {mi} of {} read so far", meshes.len())));
    };
    if !meshes[mi].colors.is_empty() {
        return Err(w.err(format!("mesh {mi}: a second colour section")));
    }
    let count = w.u("colour count")? as usize;
    if count != n {
        return Err(w.err(format!("{count} vertex colours for {n} vertices")));
    }
    let colors: Vec<Vec4> = floats(w, count, 4, "vertex colours")?;
    meshes[mi].colors = colors.into();
    Ok(())
}

/// A `ClipRate` section: the frames per second of an earlier clip (positive, finite).
pub(super) fn read_clip_rate(
    w: &mut Section,
    clips: &mut [CompressedClip],
) -> Result<(), SnwError> {
    let ci = w.u("rate clip")? as usize;
    if ci >= clips.len() {
        return Err(w.err(format!("rate clip {ci} of {} read so far", clips.len())));
    }
    if clips[ci].frame_rate.is_some() {
        return Err(w.err(format!("clip {ci}: a second frame rate")));
    }
    let rate = w.f(1, "frame rate")?[0];
    if rate <= 0.0 {
        return Err(w.err(format!("frame rate {rate}: a positive number")));
    }
    clips[ci].frame_rate = Some(rate);
    Ok(())
}

/// The `Units` section: metres per model unit (positive, finite), once.
pub(super) fn read_units(w: &mut Section, earlier: Option<f32>) -> Result<f32, SnwError> {
    if earlier.is_some() {
        return Err(w.err("a second units section"));
    }
    let unit = w.f(1, "metres per unit")?[0];
    if unit <= 0.0 {
        return Err(w.err(format!("{unit} metres per unit: a positive number")));
    }
    Ok(unit)
}
