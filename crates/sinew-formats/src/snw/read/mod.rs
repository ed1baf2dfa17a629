//! Reading `.snw` files (see the module note of [`super`]).

use std::io::Read;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use sinew::compressed::CompressedClip;
use sinew::{Handedness, Image, Material, Mesh, Model, Skeleton, Skin, Subset, Transform};

use super::{Kind, NONE, SnwError, SnwErrorKind};
use crate::file::MAX_MODEL_BYTES;

mod attached;
mod morph;
mod table;
use attached::{read_clip_rate, read_colors, read_units};
use morph::{read_clip_morph, read_morph_targets};
use table::{Entry, read_header, read_table};

/// What a `.snw` file holds: the model (its `clips` empty: the clips are compressed) and
/// the compressed clips, which sample the file's buffer in place.
#[derive(Clone, Debug)]
pub struct Snw {
    /// Skeleton, skins, meshes, materials and images.
    pub model: Model,
    /// One compressed clip per clip, in file order (with its morph-weight channels).
    pub clips: Vec<CompressedClip>,
}

impl Snw {
    /// The model with editable clips decoded from the compressed ones
    /// ([`CompressedClip::to_clip`]), for tools that edit or convert.
    pub fn model_with_clips(&self) -> Model {
        let mut m = self.model.clone();
        m.clips = self.clips.iter().map(CompressedClip::to_clip).collect();
        m
    }
}

/// Reads a `.snw` file from bytes (copied once into an aligned buffer); `file` names it in
/// errors.
pub fn read_snw(file: &str, bytes: &[u8]) -> Result<Snw, SnwError> {
    let mut words = vec![0u32; bytes.len().div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
    read_words(Arc::new(words), bytes.len(), file)
}

/// Reads a `.snw` file with one read into an aligned buffer (refusing files over
/// [`MAX_MODEL_BYTES`] and anything but a regular file).
pub fn read_snw_file(path: &Path) -> Result<Snw, SnwError> {
    let file = path.display().to_string();
    let io = |e: std::io::Error| SnwError {
        file: file.clone(),
        offset: 0,
        kind: SnwErrorKind::Io(e.into()),
    };
    // Checked before opening: opening a FIFO would block.
    let (mut f, len) = crate::file::open_regular(path).map_err(io)?;
    if len > MAX_MODEL_BYTES {
        return Err(io(std::io::Error::other(format!(
            "{len} bytes is over the {MAX_MODEL_BYTES}-byte limit"
        ))));
    }
    let n = len as usize;
    let mut words = vec![0u32; n.div_ceil(4)];
    f.read_exact(&mut bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..n])
        .map_err(io)?;
    read_words(Arc::new(words), n, &file)
}

/// Reads the words of one section in order, every read checked.
struct Section<'a> {
    w: &'a [u32],
    pos: usize,
    byte: usize,
    file: &'a str,
    strings: &'a [String],
}

impl<'a> Section<'a> {
    fn err(&self, what: impl Into<String>) -> SnwError {
        SnwError {
            file: self.file.to_string(),
            offset: self.byte + 4 * self.pos,
            kind: SnwErrorKind::Invalid(what.into()),
        }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u32], SnwError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.w.len());
        let Some(end) = end else {
            return Err(SnwError {
                file: self.file.to_string(),
                offset: self.byte + 4 * self.pos,
                kind: SnwErrorKind::Truncated(format!(
                    "{what}: {n} words, {} left in the section",
                    self.w.len() - self.pos
                )),
            });
        };
        let out = &self.w[self.pos..end];
        self.pos = end;
        Ok(out)
    }

    fn u(&mut self, what: &str) -> Result<u32, SnwError> {
        Ok(self.take(1, what)?[0])
    }

    /// A count of items of `words_each` words that must fit in what is left.
    fn count(&mut self, what: &str, words_each: usize) -> Result<usize, SnwError> {
        let n = self.u(what)? as usize;
        if n.saturating_mul(words_each) > self.w.len() - self.pos {
            return Err(self.err(format!("{what}: {n} does not fit the section")));
        }
        Ok(n)
    }

    fn f(&mut self, n: usize, what: &str) -> Result<Vec<f32>, SnwError> {
        let v: Vec<f32> = bytemuck::cast_slice(self.take(n, what)?).to_vec();
        if v.iter().any(|x| !x.is_finite()) {
            return Err(self.err(format!("{what}: finite numbers")));
        }
        Ok(v)
    }

    fn string(&mut self, what: &str) -> Result<String, SnwError> {
        let i = self.u(what)? as usize;
        self.strings
            .get(i)
            .cloned()
            .ok_or_else(|| self.err(format!("{what}: string {i} of {}", self.strings.len())))
    }

    fn opt_string(&mut self, what: &str) -> Result<Option<String>, SnwError> {
        if self.w.get(self.pos) == Some(&NONE) {
            self.pos += 1;
            return Ok(None);
        }
        self.string(what).map(Some)
    }

    fn opt(&mut self, what: &str) -> Result<Option<usize>, SnwError> {
        let v = self.u(what)?;
        Ok((v != NONE).then_some(v as usize))
    }

    /// `n` items of type `T` (`bytes_each` bytes each) from the next words, padded to 4.
    fn pod<T: bytemuck::Pod>(
        &mut self,
        n: usize,
        bytes_each: usize,
        what: &str,
    ) -> Result<Vec<T>, SnwError> {
        let words = n.saturating_mul(bytes_each).div_ceil(4);
        let w = self.take(words, what)?;
        let bytes: &[u8] = bytemuck::cast_slice(w);
        Ok(bytemuck::pod_collect_to_vec(&bytes[..n * bytes_each]))
    }
}

/// An error at byte `offset` of `file`.
fn at(file: &str, offset: usize, kind: SnwErrorKind) -> SnwError {
    SnwError {
        file: file.to_string(),
        offset,
        kind,
    }
}

fn read_words(words: Arc<Vec<u32>>, len: usize, file: &str) -> Result<Snw, SnwError> {
    let count = read_header(&words, len, file)?;
    let sections = read_table(&words, len, count, file)?;
    let view = |(_, offset, size): Entry| &words[offset / 4..(offset + size) / 4];
    let strings = read_strings(&mut Section {
        w: view(sections[0]),
        pos: 0,
        byte: sections[0].1,
        file,
        strings: &[],
    })?;
    let open = |i: usize| Section {
        w: view(sections[i]),
        pos: 0,
        byte: sections[i].1,
        file,
        strings: &strings,
    };
    let (handedness, bone_nodes) = read_meta(&mut open(1))?;
    let skeleton = read_skeleton(&mut open(2))?;
    let materials = read_materials(&mut open(3))?;
    let mut model = Model {
        handedness,
        skeleton,
        materials,
        bone_nodes,
        ..Default::default()
    };
    let mut clips = Vec::new();
    #[allow(clippy::needless_range_loop)] // `open(i)` needs the index too
    for i in 4..sections.len() {
        let mut w = open(i);
        match sections[i].0 {
            Kind::Skin => model.skins.push(read_skin(&mut w)?),
            Kind::Mesh => model.meshes.push(read_mesh(&mut w)?),
            Kind::Morph => read_morph_targets(&mut w, &mut model.meshes)?,
            Kind::ClipMorph => read_clip_morph(&mut w, &mut clips)?,
            Kind::Colors => read_colors(&mut w, &mut model.meshes)?,
            Kind::ClipRate => read_clip_rate(&mut w, &mut clips)?,
            Kind::Units => model.unit_meters = Some(read_units(&mut w, model.unit_meters)?),
            Kind::Asset => {
                model.asset.copyright = w.opt_string("copyright")?;
                model.asset.extras = w.opt_string("extras")?;
            }
            Kind::Image => model.images.push(read_image(&mut w)?),
            Kind::Clip => {
                let bones = model.skeleton.len();
                clips.push(read_clip(&mut w, &words, sections[i], bones)?);
            }
            k => return Err(w.err(format!("section {i}: a second {k:?} section"))),
        }
        if !matches!(sections[i].0, Kind::Clip) && w.pos != w.w.len() {
            return Err(w.err(format!(
                "section {i}: {} words left over",
                w.w.len() - w.pos
            )));
        }
    }
    model
        .validate()
        .map_err(|e| at(file, 0, SnwErrorKind::Model(Box::new(e))))?;
    for (ci, clip) in clips.iter().enumerate() {
        for (k, c) in clip.morph.iter().enumerate() {
            c.validate(model.skeleton.len()).map_err(|e| {
                at(
                    file,
                    0,
                    SnwErrorKind::Invalid(format!("clip {ci}, morph channel {k}: {e}")),
                )
            })?;
        }
    }
    Ok(Snw { model, clips })
}

/// The `Strings` section: the string table the other sections index.
fn read_strings(s: &mut Section) -> Result<Vec<String>, SnwError> {
    let n = s.count("string count", 1)?;
    let offsets = s.take(n + 1, "string offsets")?;
    let text: &[u8] = bytemuck::cast_slice(&s.w[s.pos..]);
    let mut strings = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
        if a > b || b > text.len() {
            return Err(s.err(format!("string {i}: bytes {a}..{b} of {}", text.len())));
        }
        let st =
            std::str::from_utf8(&text[a..b]).map_err(|_| s.err(format!("string {i}: UTF-8")))?;
        strings.push(st.to_string());
    }
    Ok(strings)
}

/// The `Meta` section: handedness and each bone's glTF node.
fn read_meta(m: &mut Section) -> Result<(Handedness, Vec<usize>), SnwError> {
    let handedness = match m.u("handedness")? {
        0 => Handedness::Left,
        1 => Handedness::Right,
        h => return Err(m.err(format!("handedness {h} (0 left, 1 right)"))),
    };
    let n = m.count("bone nodes", 1)?;
    let bone_nodes: Vec<usize> = m
        .take(n, "bone nodes")?
        .iter()
        .map(|&x| x as usize)
        .collect();
    Ok((handedness, bone_nodes))
}

/// The `Skeleton` section: per bone its parent (an earlier bone), name and rest transform.
fn read_skeleton(k: &mut Section) -> Result<Skeleton, SnwError> {
    let bones = k.count("bones", 12)?;
    let (mut names, mut parents, mut rest) = (
        Vec::with_capacity(bones),
        Vec::with_capacity(bones),
        Vec::with_capacity(bones),
    );
    for b in 0..bones {
        let p = k.opt("parent")?;
        if p.is_some_and(|p| p >= b) {
            return Err(k.err(format!(
                "bone {b}: parent {} (parents come first)",
                p.unwrap_or(0)
            )));
        }
        parents.push(p);
        names.push(k.string("bone name")?);
        let v = k.f(10, "rest transform")?;
        rest.push(Transform {
            translation: Vec3::new(v[0], v[1], v[2]),
            rotation: Quat::from_xyzw(v[3], v[4], v[5], v[6]),
            scale: Vec3::new(v[7], v[8], v[9]),
        });
    }
    Ok(Skeleton {
        names,
        parents,
        rest,
    })
}

/// The `Materials` section: every material.
fn read_materials(mt: &mut Section) -> Result<Vec<Material>, SnwError> {
    let n = mt.count("materials", 18)?;
    let mut materials = Vec::with_capacity(n);
    for _ in 0..n {
        let name = mt.string("material name")?;
        let d = mt.f(4, "diffuse")?;
        let r0 = mt.f(3, "fresnel")?;
        let roughness = mt.f(1, "roughness")?[0];
        let alpha_clip = mt.u("alpha clip")? != 0;
        let kind = mt.string("material kind")?;
        let diffuse_map = mt.opt_string("diffuse map")?;
        let normal_map = mt.opt_string("normal map")?;
        let metallic = mt.f(1, "metallic")?[0];
        let metallic_roughness_map = mt.opt_string("metallic-roughness map")?;
        let alpha_cutoff = mt.f(1, "alpha cutoff")?[0];
        let alpha_blend = mt.u("alpha blend")? != 0;
        let double_sided = mt.u("double sided")? != 0;
        materials.push(Material {
            name,
            diffuse: Vec4::from_slice(&d),
            fresnel_r0: Vec3::from_slice(&r0),
            roughness,
            alpha_clip,
            kind,
            diffuse_map,
            normal_map,
            metallic,
            metallic_roughness_map,
            alpha_cutoff,
            alpha_blend,
            double_sided,
        });
    }
    Ok(materials)
}

/// A `Skin` section: name, joints and their inverse binds.
fn read_skin(w: &mut Section) -> Result<Skin, SnwError> {
    let name = w.string("skin name")?;
    let n = w.count("joints", 17)?;
    let joints = w.take(n, "joints")?.iter().map(|&j| j as usize).collect();
    let inverse_binds: Vec<Mat4> = w
        .pod(16 * n, 4, "inverse binds")?
        .chunks_exact(16)
        .map(Mat4::from_cols_slice)
        .collect();
    Ok(Skin {
        name,
        joints,
        inverse_binds,
    })
}

/// An `Image` section: name, MIME type and bytes.
fn read_image(w: &mut Section) -> Result<Image, SnwError> {
    let name = w.string("image name")?;
    let mime = w.string("image type")?;
    let n = w.u("image bytes")? as usize;
    let bytes = w.pod::<u8>(n, 1, "image bytes")?;
    Ok(Image { name, mime, bytes })
}

/// A `Clip` section (`entry` in the table): its name, then the compressed block, sampled in
/// place from `words`; its bones must be the skeleton's `bones`.
fn read_clip(
    w: &mut Section,
    words: &Arc<Vec<u32>>,
    entry: Entry,
    bones: usize,
) -> Result<CompressedClip, SnwError> {
    let (_, offset, size) = entry;
    let name = w.string("clip name")?;
    let (first, size) = (offset / 4 + 1, size / 4 - 1);
    let clip = CompressedClip::from_block(name, words.clone(), first, size)
        .map_err(|e| at(w.file, offset + 4, SnwErrorKind::Block(e)))?;
    if clip.bone_count() != bones {
        return Err(at(
            w.file,
            offset + 4,
            SnwErrorKind::Invalid(format!(
                "clip '{}' has {} bones, the skeleton {}",
                clip.name,
                clip.bone_count(),
                bones
            )),
        ));
    }
    Ok(clip)
}

fn read_mesh(w: &mut Section) -> Result<Mesh, SnwError> {
    let name = w.string("mesh name")?;
    let skin = w.opt("mesh skin")?;
    let node = w.opt("mesh node")?;
    let has_source = w.u("mesh source flag")?;
    let src = w.take(3, "mesh source")?;
    let source = match has_source {
        0 => None,
        1 => Some([src[0] as usize, src[1] as usize, src[2] as usize]),
        f => return Err(w.err(format!("mesh source flag {f} (0 or 1)"))),
    };
    let counts = w.take(10, "mesh counts")?;
    let c = |i: usize| counts[i] as usize;
    // Each count must fit in what is left before anything is allocated.
    let need: usize = [
        (0, 12),
        (1, 12),
        (2, 16),
        (3, 8),
        (4, 8),
        (5, 16),
        (6, 8),
        (7, 16),
        (8, 4),
        (9, 24),
    ]
    .iter()
    .map(|&(i, b)| c(i).saturating_mul(b).div_ceil(4))
    .fold(0usize, |a, b| a.saturating_add(b));
    if need > w.w.len() - w.pos {
        return Err(w.err(format!(
            "mesh '{name}': its counts need {need} words, {} left",
            w.w.len() - w.pos
        )));
    }
    let positions: Vec<Vec3> = floats(w, c(0), 3, "positions")?;
    let normals: Vec<Vec3> = floats(w, c(1), 3, "normals")?;
    let tangents: Vec<Vec4> = floats(w, c(2), 4, "tangents")?;
    let uvs: Vec<Vec2> = floats(w, c(3), 2, "uvs")?;
    let joints: Vec<[u16; 4]> = w.pod(c(4), 8, "joints")?;
    let weights: Vec<[f32; 4]> = w.pod(c(5), 16, "weights")?;
    let extra_joints: Vec<[u16; 4]> = w.pod(c(6), 8, "extra joints")?;
    let extra_weights: Vec<[f32; 4]> = w.pod(c(7), 16, "extra weights")?;
    let indices: Vec<u32> = w.pod(c(8), 4, "indices")?;
    let mut subsets = Vec::with_capacity(c(9));
    for _ in 0..c(9) {
        let s = w.take(6, "subset")?;
        subsets.push(Subset {
            id: s[0],
            vertex_start: s[1],
            vertex_count: s[2],
            face_start: s[3],
            face_count: s[4],
            material: s[5] as usize,
        });
    }
    Ok(Mesh {
        morph_targets: Vec::new(),
        morph_weights: Vec::new(),
        name,
        skin,
        positions: positions.into(),
        normals: normals.into(),
        tangents: tangents.into(),
        uvs: uvs.into(),
        colors: Vec::new().into(),
        joints: joints.into(),
        weights: weights.into(),
        extra_joints: extra_joints.into(),
        extra_weights: extra_weights.into(),
        node,
        source,
        indices: indices.into(),
        subsets,
    })
}

/// `n` vectors of `k` finite floats.
fn floats<T: bytemuck::Pod>(
    w: &mut Section,
    n: usize,
    k: usize,
    what: &str,
) -> Result<Vec<T>, SnwError> {
    let start = w.pos;
    let v: Vec<T> = w.pod(n, 4 * k, what)?;
    let raw: &[f32] = bytemuck::cast_slice(&w.w[start..start + n * k]);
    if raw.iter().any(|x| !x.is_finite()) {
        w.pos = start;
        return Err(w.err(format!("{what}: finite numbers")));
    }
    Ok(v)
}
