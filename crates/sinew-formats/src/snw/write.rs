//! Writing `.snw` files (see the module note of [`super`]).

use std::collections::HashMap;
use std::path::Path;

use sinew::compressed::CompressedClip;
use sinew::{Handedness, Interpolation, Material, Mesh, Model, Skeleton, Skin};

use super::{Kind, MAGIC, NONE, SnwError, SnwErrorKind, VERSION, pad};

/// Strings by first use, each stored once.
#[derive(Default)]
struct Strings {
    index: HashMap<String, u32>,
    list: Vec<String>,
}

impl Strings {
    fn add(&mut self, s: &str) -> u32 {
        if let Some(&i) = self.index.get(s) {
            return i;
        }
        let i = self.list.len() as u32;
        self.index.insert(s.to_string(), i);
        self.list.push(s.to_string());
        i
    }

    fn opt(&mut self, s: Option<&str>) -> u32 {
        s.map_or(NONE, |s| self.add(s))
    }

    /// The `Strings` section: the count, the end offset of each string, the bytes.
    fn section(&self) -> Result<Words, SnwError> {
        let mut st = Words::default();
        st.u(count(self.list.len(), "strings")?);
        let mut text: Vec<u8> = Vec::new();
        st.u(0);
        for s in &self.list {
            text.extend_from_slice(s.as_bytes());
            st.u(count(text.len(), "the string table")?);
        }
        st.bytes(&text);
        Ok(st)
    }
}

/// A section being built: 32-bit words.
#[derive(Default)]
struct Words(Vec<u32>);

impl Words {
    fn u(&mut self, v: u32) {
        self.0.push(v);
    }
    fn f(&mut self, v: &[f32]) {
        self.0.extend(v.iter().map(|x| x.to_bits()));
    }
    fn bytes(&mut self, b: &[u8]) {
        let mut v = b.to_vec();
        pad(&mut v, 4);
        self.0.extend(
            v.chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])),
        );
    }
    fn opt(&mut self, v: Option<usize>) {
        self.u(v.map_or(NONE, |v| v as u32));
    }
}

fn too_big(what: &str) -> SnwError {
    SnwError {
        file: String::new(),
        offset: 0,
        kind: SnwErrorKind::Invalid(format!(
            "{what} does not fit a .snw file (4 GiB, 2^32 - 1 items)"
        )),
    }
}

/// A plain 32-bit value (any, `u32::MAX` included).
fn value(n: usize, what: &str) -> Result<u32, SnwError> {
    u32::try_from(n).map_err(|_| too_big(what))
}

/// A count or an index that may sit beside "none": below `u32::MAX`.
fn count(n: usize, what: &str) -> Result<u32, SnwError> {
    u32::try_from(n)
        .ok()
        .filter(|&n| n != NONE)
        .ok_or_else(|| too_big(what))
}

/// The bytes of a `.snw` file holding `model` (its clips are not stored) and `clips` (each
/// with its morph-weight channels).
///
/// Deterministic: the same model and clips give the same bytes, so write → read → write
/// is byte-identical.
pub fn write_snw(model: &Model, clips: &[CompressedClip]) -> Result<Vec<u8>, SnwError> {
    let mut strings = Strings::default();
    let mut sections: Vec<(Kind, Words)> = Vec::new();
    sections.push((Kind::Meta, meta_section(model)?));
    sections.push((
        Kind::Skeleton,
        skeleton_section(&model.skeleton, &mut strings)?,
    ));
    sections.push((
        Kind::Materials,
        materials_section(&model.materials, &mut strings)?,
    ));
    for skin in &model.skins {
        sections.push((Kind::Skin, skin_section(skin, &mut strings)?));
    }
    for mesh in &model.meshes {
        sections.push((Kind::Mesh, mesh_section(mesh, &mut strings)?));
    }
    for (mi, mesh) in model.meshes.iter().enumerate() {
        if mesh.morph_targets.is_empty() && mesh.morph_weights.is_empty() {
            continue;
        }
        sections.push((Kind::Morph, morph_section(mi, mesh, &mut strings)?));
    }
    for (mi, mesh) in model.meshes.iter().enumerate() {
        if mesh.colors.is_empty() {
            continue;
        }
        let mut w = Words::default();
        w.u(value(mi, "a mesh index")?);
        w.u(count(mesh.colors.len(), "vertex colours")?);
        w.bytes(bytemuck::cast_slice(&mesh.colors));
        sections.push((Kind::Colors, w));
    }
    if let Some(unit) = model.unit_meters {
        let mut w = Words::default();
        w.f(&[unit]);
        sections.push((Kind::Units, w));
    }
    if model.asset != sinew::Asset::default() {
        let mut w = Words::default();
        for s in [&model.asset.copyright, &model.asset.extras] {
            w.u(s.as_ref().map_or(NONE, |s| strings.add(s)));
        }
        sections.push((Kind::Asset, w));
    }
    for image in &model.images {
        let mut w = Words::default();
        w.u(strings.add(&image.name));
        w.u(strings.add(&image.mime));
        w.u(count(image.bytes.len(), "an image")?);
        w.bytes(&image.bytes);
        sections.push((Kind::Image, w));
    }
    for clip in clips {
        let mut w = Words::default();
        w.u(strings.add(&clip.name));
        w.0.extend_from_slice(clip.block());
        sections.push((Kind::Clip, w));
    }
    for (ci, clip) in clips.iter().enumerate() {
        if clip.morph.is_empty() {
            continue;
        }
        sections.push((Kind::ClipMorph, clip_morph_section(ci, clip)?));
    }
    for (ci, clip) in clips.iter().enumerate() {
        let Some(rate) = clip.frame_rate else {
            continue;
        };
        let mut w = Words::default();
        w.u(value(ci, "a clip index")?);
        w.f(&[rate]);
        sections.push((Kind::ClipRate, w));
    }
    // The string table goes first (readers resolve names as they go).
    sections.insert(0, (Kind::Strings, strings.section()?));
    file_bytes(&sections)
}

/// The `Meta` section: handedness and each bone's glTF node.
fn meta_section(model: &Model) -> Result<Words, SnwError> {
    let mut meta = Words::default();
    meta.u(match model.handedness {
        Handedness::Left => 0,
        Handedness::Right => 1,
    });
    meta.u(count(model.bone_nodes.len(), "bone nodes")?);
    for &n in &model.bone_nodes {
        meta.u(value(n, "a bone node")?);
    }
    Ok(meta)
}

/// The `Skeleton` section: per bone its parent, name and rest transform.
fn skeleton_section(sk: &Skeleton, strings: &mut Strings) -> Result<Words, SnwError> {
    let mut s = Words::default();
    s.u(count(sk.len(), "bones")?);
    for b in 0..sk.len() {
        s.opt(sk.parents[b]);
        s.u(strings.add(&sk.names[b]));
        let r = &sk.rest[b];
        s.f(&r.translation.to_array());
        s.f(&r.rotation.to_array());
        s.f(&r.scale.to_array());
    }
    Ok(s)
}

/// The `Materials` section: every material.
fn materials_section(materials: &[Material], strings: &mut Strings) -> Result<Words, SnwError> {
    let mut m = Words::default();
    m.u(count(materials.len(), "materials")?);
    for mat in materials {
        m.u(strings.add(&mat.name));
        m.f(&mat.diffuse.to_array());
        m.f(&mat.fresnel_r0.to_array());
        m.f(&[mat.roughness]);
        m.u(mat.alpha_clip as u32);
        m.u(strings.add(&mat.kind));
        m.u(strings.opt(mat.diffuse_map.as_deref()));
        m.u(strings.opt(mat.normal_map.as_deref()));
        m.f(&[mat.metallic]);
        m.u(strings.opt(mat.metallic_roughness_map.as_deref()));
        m.f(&[mat.alpha_cutoff]);
        m.u(mat.alpha_blend as u32);
        m.u(mat.double_sided as u32);
    }
    Ok(m)
}

/// A `Skin` section: name, joints and their inverse binds.
fn skin_section(skin: &Skin, strings: &mut Strings) -> Result<Words, SnwError> {
    let mut w = Words::default();
    w.u(strings.add(&skin.name));
    w.u(count(skin.joints.len(), "skin joints")?);
    for &j in &skin.joints {
        w.u(value(j, "a joint")?);
    }
    for ib in &skin.inverse_binds {
        w.f(&ib.to_cols_array());
    }
    Ok(w)
}

/// A `Mesh` section: name, skin, node, source, the array counts, then the arrays.
fn mesh_section(mesh: &Mesh, strings: &mut Strings) -> Result<Words, SnwError> {
    let mut w = Words::default();
    w.u(strings.add(&mesh.name));
    w.opt(mesh.skin);
    w.opt(mesh.node);
    match mesh.source {
        Some(src) => {
            w.u(1);
            for s in src {
                w.u(value(s, "a source index")?);
            }
        }
        None => w.0.extend([0, 0, 0, 0]),
    }
    for n in [
        mesh.positions.len(),
        mesh.normals.len(),
        mesh.tangents.len(),
        mesh.uvs.len(),
        mesh.joints.len(),
        mesh.weights.len(),
        mesh.extra_joints.len(),
        mesh.extra_weights.len(),
        mesh.indices.len(),
        mesh.subsets.len(),
    ] {
        w.u(count(n, "a mesh array")?);
    }
    w.bytes(bytemuck::cast_slice(&mesh.positions));
    w.bytes(bytemuck::cast_slice(&mesh.normals));
    w.bytes(bytemuck::cast_slice(&mesh.tangents));
    w.bytes(bytemuck::cast_slice(&mesh.uvs));
    w.bytes(bytemuck::cast_slice(&mesh.joints));
    w.bytes(bytemuck::cast_slice(&mesh.weights));
    w.bytes(bytemuck::cast_slice(&mesh.extra_joints));
    w.bytes(bytemuck::cast_slice(&mesh.extra_weights));
    w.bytes(bytemuck::cast_slice(&mesh.indices));
    for s in &mesh.subsets {
        w.0.extend([
            s.id,
            s.vertex_start,
            s.vertex_count,
            s.face_start,
            s.face_count,
        ]);
        w.u(value(s.material, "a subset material")?);
    }
    Ok(w)
}

/// The `Morph` section of mesh `mi`: its default weights and morph targets.
fn morph_section(mi: usize, mesh: &Mesh, strings: &mut Strings) -> Result<Words, SnwError> {
    let mut w = Words::default();
    w.u(value(mi, "a mesh index")?);
    w.u(count(mesh.morph_weights.len(), "morph weights")?);
    w.f(&mesh.morph_weights);
    w.u(count(mesh.morph_targets.len(), "morph targets")?);
    for t in &mesh.morph_targets {
        w.u(strings.add(&t.name));
        for a in [&t.positions, &t.normals, &t.tangents] {
            w.u(count(a.len(), "morph offsets")?);
        }
        for a in [&t.positions, &t.normals, &t.tangents] {
            w.bytes(bytemuck::cast_slice(a));
        }
    }
    Ok(w)
}

/// The `ClipMorph` section of clip `ci`: its morph-weight channels.
fn clip_morph_section(ci: usize, clip: &CompressedClip) -> Result<Words, SnwError> {
    let mut w = Words::default();
    w.u(value(ci, "a clip index")?);
    w.u(count(clip.morph.len(), "morph channels")?);
    for c in &clip.morph {
        w.u(value(c.node, "a morph node")?);
        w.u(count(c.targets, "morph targets")?);
        w.u(match c.interpolation {
            Interpolation::Linear => 0,
            Interpolation::Step => 1,
            Interpolation::CubicSpline => 2,
        });
        w.u(count(c.times.len(), "morph keys")?);
        w.u(count(c.values.len(), "morph values")?);
        w.f(&c.times);
        w.f(&c.values);
    }
    Ok(w)
}

/// The file: header, section table, then each section on a 16-byte boundary.
fn file_bytes(sections: &[(Kind, Words)]) -> Result<Vec<u8>, SnwError> {
    let table = 16 + 16 * sections.len();
    let mut out: Vec<u8> = Vec::with_capacity(table);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&count(sections.len(), "sections")?.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.resize(table, 0);
    pad(&mut out, 16);
    for (i, (kind, words)) in sections.iter().enumerate() {
        let start = out.len();
        // Words are written as little-endian bytes whatever the host.
        out.extend(words.0.iter().flat_map(|w| w.to_le_bytes()));
        let crc = crc32fast::hash(&out[start..]);
        let (offset, len) = (
            count(start, "the file")?,
            count(out.len() - start, "a section")?,
        );
        let row = 16 + 16 * i;
        for (j, v) in [*kind as u32, offset, len, crc].into_iter().enumerate() {
            out[row + 4 * j..row + 4 * j + 4].copy_from_slice(&v.to_le_bytes());
        }
        pad(&mut out, 16);
    }
    Ok(out)
}

/// Writes a `.snw` file through a temporary file renamed over `path`.
pub fn write_snw_file(
    model: &Model,
    clips: &[CompressedClip],
    path: &Path,
) -> Result<(), SnwError> {
    let file = path.display().to_string();
    let bytes = write_snw(model, clips).map_err(|e| SnwError {
        file: file.clone(),
        ..e
    })?;
    crate::file::write_atomic(path, &bytes).map_err(|e| SnwError {
        file,
        offset: 0,
        kind: SnwErrorKind::Io(e.into()),
    })
}
