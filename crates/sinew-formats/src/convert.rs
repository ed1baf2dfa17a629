//! Conversions between the M3D and glTF conventions, and fitting a model into what M3D holds.
//!
//! **Handedness.** An M3D file's raw numbers are, as soldier.m3d shows (`m3d-format.md` §6),
//! a right-handed +Y-up export whose triangles are wound for Direct3D: the book draws them
//! through a world matrix with scale z = −1, which takes them into left-handed space, with
//! clockwise front faces. The architecture's rule for left → right (negate z of positions,
//! normals, tangents, negate x, y of quaternions, conjugate matrices by diag(1, 1, −1), flip
//! the winding), applied to that left-handed space, undoes the book's mirror exactly. Composed
//! on the raw numbers it leaves positions, normals, tangents, quaternions and matrices as
//! they are and only **flips the triangle winding**.
//!
//! **Facing.** M3D characters face −Z in those numbers (the book's camera looks at the
//! soldier's front from −Z), while the front of a glTF asset faces +Z (glTF 2.0, §3.4). So
//! a conversion also **turns the model 180° about +Y**: x and z of positions, normals,
//! tangents and translations negated, x and z of quaternions negated, matrices conjugated
//! by diag(−1, 1, −1). That is a rotation (no mirror: left stays left), exact in f32 (sign
//! flips only), and its own inverse, so M3D → glTF → M3D gives the same numbers back. The
//! converted character is drawn from the front by sinew, three.js and any glTF viewer.

use std::borrow::Cow;

use glam::{Mat4, Vec3, Vec4};
use sinew::interpolate::sample_channel;
use sinew::pose::local_to_model;
use sinew::{Channel, Clip, Handedness, Interpolation, Material, Mesh, Model, Skin, Subset, Track};

/// Reverses the winding of every triangle (swaps each triangle's last two indices).
fn flip_winding(model: &mut Model) {
    for m in &mut model.meshes {
        for t in m.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
}

/// Turns the whole model 180° about +Y (see the module note): every local transform,
/// key, inverse bind matrix, vertex and morph offset conjugated by `D = diag(−1, 1, −1)`, so
/// that model-space results become `D · M · D` and skinned vertices `D · v`.
pub fn turn_half(model: &mut Model) {
    let v = |p: Vec3| Vec3::new(-p.x, p.y, -p.z);
    let q = |r: glam::Quat| glam::Quat::from_xyzw(-r.x, r.y, -r.z, r.w);
    let d = Mat4::from_diagonal(Vec4::new(-1.0, 1.0, -1.0, 1.0));
    for r in &mut model.skeleton.rest {
        r.translation = v(r.translation);
        r.rotation = q(r.rotation);
    }
    for c in &mut model.clips {
        for t in &mut c.tracks {
            t.translation.values.iter_mut().for_each(|x| *x = v(*x));
            t.rotation.values.iter_mut().for_each(|x| *x = q(*x));
        }
    }
    for s in &mut model.skins {
        s.inverse_binds.iter_mut().for_each(|m| *m = d * *m * d);
    }
    for m in &mut model.meshes {
        m.positions.iter_mut().for_each(|x| *x = v(*x));
        m.normals.iter_mut().for_each(|x| *x = v(*x));
        m.tangents
            .iter_mut()
            .for_each(|t| *t = v(t.truncate()).extend(t.w));
        for t in &mut m.morph_targets {
            t.positions.iter_mut().for_each(|x| *x = v(*x));
            t.normals.iter_mut().for_each(|x| *x = v(*x));
            t.tangents.iter_mut().for_each(|x| *x = v(*x));
        }
    }
}

/// An M3D-convention model in glTF's convention (see the module note: flips the winding and
/// turns the model to face +Z).
pub fn to_right_handed(model: &Model) -> Model {
    let mut m = model.clone();
    if m.handedness == Handedness::Left {
        flip_winding(&mut m);
        turn_half(&mut m);
        m.handedness = Handedness::Right;
    }
    m
}

/// A glTF-convention model in M3D's convention (the inverse of [`to_right_handed`]).
pub fn to_left_handed(model: &Model) -> Model {
    let mut m = model.clone();
    if m.handedness == Handedness::Right {
        flip_winding(&mut m);
        turn_half(&mut m);
        m.handedness = Handedness::Left;
    }
    m
}

fn token(s: &str, fallback: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    if t.is_empty() {
        fallback.to_string()
    } else {
        t
    }
}

/// Resamples a track so translation, rotation and scale share key times, linearly: the
/// union of linear keys (exact), plus 30 Hz samples over STEP and CUBICSPLINE channels.
fn key_together(track: &Track, rest: &sinew::Transform, start: f32) -> (Track, bool) {
    let mut times: Vec<f32> = Vec::new();
    let mut resampled = false;
    let mut add = |interp: Interpolation, ts: &[f32]| {
        times.extend_from_slice(ts);
        if interp != Interpolation::Linear && ts.len() > 1 {
            resampled = true;
            let (a, b) = (ts[0], ts[ts.len() - 1]);
            let n = ((b - a) * 30.0).ceil().max(1.0) as usize;
            times.extend((0..=n).map(|i| a + (b - a) * i as f32 / n as f32));
            // STEP: hold the old value right up to the next key.
            if interp == Interpolation::Step {
                times.extend(ts[1..].iter().map(|t| t - (t.abs() * 1e-6).max(1e-6)));
            }
        }
    };
    add(track.translation.interpolation, &track.translation.times);
    add(track.rotation.interpolation, &track.rotation.times);
    add(track.scale.interpolation, &track.scale.times);
    times.sort_by(f32::total_cmp);
    times.dedup();
    // An unanimated bone: one key at the clip's start, so that the clip keeps its range.
    if times.is_empty() {
        times.push(start);
    }
    let tr = times
        .iter()
        .map(|t| sample_channel(&track.translation, *t, rest.translation))
        .collect();
    let ro = times
        .iter()
        .map(|t| sample_channel(&track.rotation, *t, rest.rotation))
        .collect();
    let sc = times
        .iter()
        .map(|t| sample_channel(&track.scale, *t, rest.scale))
        .collect();
    (
        Track {
            translation: Channel::linear(times.clone(), tr),
            rotation: Channel::linear(times.clone(), ro),
            scale: Channel::linear(times, sc),
        },
        resampled,
    )
}

/// Why a model cannot be prepared for M3D.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConvertError {
    /// The model holds what M3D cannot store, even converted.
    #[error("{0}")]
    Unsupported(String),
    /// The source model's rest pose could not be posed.
    #[error("{0}")]
    Job(sinew::JobError),
    /// The converted model is inconsistent (a bug in the conversion; please report it).
    #[error("the converted model is inconsistent: {0}")]
    Model(Box<sinew::ModelError>),
}

/// The inverse bind matrix (offset) of every bone, and which skins fit them: bones that
/// are no joint get the inverse of their rest-pose to-root matrix.
fn offsets_and_fits(src: &Model) -> Result<(Vec<Mat4>, Vec<bool>), ConvertError> {
    let bones = src.skeleton.len();
    let mut rest_world = vec![Mat4::IDENTITY; bones];
    local_to_model(
        &src.skeleton.parents,
        &src.skeleton.rest,
        Mat4::IDENTITY,
        &mut rest_world,
    )
    .map_err(ConvertError::Job)?;
    let chosen = src.meshes.iter().find_map(|m| m.skin);
    let mut offsets: Vec<Mat4> = rest_world.iter().map(|m| m.inverse()).collect();
    // Another skin fits when its inverse binds agree with the offsets set for the same bones.
    let mut fits = vec![false; src.skins.len()];
    let mut set = vec![false; bones];
    for s in chosen.into_iter().chain(0..src.skins.len()) {
        let sk = &src.skins[s];
        let ok = sk
            .joints
            .iter()
            .zip(&sk.inverse_binds)
            .all(|(j, ib)| !set[*j] || offsets[*j].abs_diff_eq(*ib, 1e-5));
        if ok && !fits[s] {
            fits[s] = true;
            for (j, ib) in sk.joints.iter().zip(&sk.inverse_binds) {
                offsets[*j] = *ib;
                set[*j] = true;
            }
        }
    }
    Ok((offsets, fits))
}

/// `m` with its default morph weights applied (M3D has no morph targets: the bind pose is
/// written with them).
fn with_default_weights(m: &Mesh) -> Cow<'_, Mesh> {
    if !m.morph_weights.iter().any(|w| *w != 0.0) {
        return Cow::Borrowed(m);
    }
    let mut c = m.clone();
    let mut w = vec![0.0; m.morph_targets.len()];
    sinew::morph::default_weights(m, &mut w);
    let (mut p, mut nn, mut t) = (
        m.positions.to_vec(),
        m.normals.to_vec(),
        m.tangents.to_vec(),
    );
    if sinew::morph::morph_mesh(m, &w, &mut p, &mut nn, &mut t).is_ok() {
        c.positions = p.into();
        c.normals = nn.into();
        c.tangents = t.into();
    }
    Cow::Owned(c)
}

/// `m` with smooth normals and tangents where it has none (M3D stores a normal and a
/// tangent per vertex; the triangles' winding is M3D's by now: clockwise fronts).
fn with_frames(m: &Mesh) -> Cow<'_, Mesh> {
    if !(m.normals.is_empty() || m.tangents.is_empty()) {
        return Cow::Borrowed(m);
    }
    let mut c = m.clone();
    if c.normals.is_empty() {
        c.normals = sinew_offline::surface::smooth_normals(&c.positions, &c.indices, false).into();
    }
    if c.tangents.is_empty() {
        c.tangents =
            sinew_offline::surface::tangents(&c.positions, &c.normals, &c.uvs, &c.indices).into();
    }
    Cow::Owned(c)
}

/// The meshes of a model brought (in model space) under one skin, with one material per
/// subset, and what that changed: M3D writes them one after the other as its one mesh.
struct Merge<'a> {
    src: &'a Model,
    offsets: &'a [Mat4],
    fits: &'a [bool],
    /// The mesh being added.
    out: Mesh,
    /// The meshes added, in the bind pose in model space, each with its name.
    meshes: Vec<Mesh>,
    materials: Vec<Material>,
    /// Meshes left out: their skin does not fit the offsets.
    dropped: usize,
    /// Vertices with more than 4 influences (reduced to the 4 largest).
    over4: usize,
    /// Names of the meshes without normals, tangents and texture coordinates.
    filled: [Vec<String>; 3],
    /// Bones that rigid meshes are bound to.
    used: Vec<bool>,
}

impl<'a> Merge<'a> {
    /// An empty merge into `src`'s bones, bound by `offsets`, of the meshes whose skin fits.
    fn new(src: &'a Model, offsets: &'a [Mat4], fits: &'a [bool]) -> Self {
        Self {
            src,
            offsets,
            fits,
            out: Mesh::default(),
            meshes: Vec::new(),
            materials: Vec::new(),
            dropped: 0,
            over4: 0,
            filled: Default::default(),
            used: vec![false; src.skeleton.len()],
        }
    }

    /// Adds mesh `m` in the bind pose with its subsets and their materials (or drops it when
    /// its skin does not fit, or it has no vertices), noting what it lacks or loses.
    fn add(&mut self, m: &Mesh, notes: &mut Vec<String>) {
        if m.skin.is_some_and(|s| !self.fits[s]) {
            self.dropped += 1;
            return;
        }
        if m.vertex_count() == 0 {
            notes.push(format!("mesh '{}' has no vertices: left out", m.name));
            return;
        }
        if !m.morph_targets.is_empty() {
            notes.push(format!(
                "mesh '{}': {} morph targets not written (M3D has no morph targets); the bind pose is written with the default weights applied",
                m.name,
                m.morph_targets.len()
            ));
        }
        if !m.colors.is_empty() {
            notes.push(format!(
                "mesh '{}': vertex colours not written (M3D has none)",
                m.name
            ));
        }
        self.out = Mesh {
            name: m.name.clone(),
            skin: Some(0),
            ..Mesh::default()
        };
        // Rigid meshes: positions in their node's space, bound with weight 1 to it.
        let rigid = m.skin.is_none() || !m.is_skinned();
        let (to_bind, bone) = self.binding(m, rigid, notes);
        let m = with_default_weights(m);
        let lacks = [
            m.normals.is_empty(),
            m.tangents.is_empty(),
            m.uvs.is_empty(),
        ];
        let m = with_frames(&m);
        // Skinned glTF results are in the mesh node's space; model space is what M3D skins to.
        // jointWorld * IBM * v does not depend on the node, so positions stay as they are.
        for v in 0..m.vertex_count() {
            self.push_vertex(&m, v, to_bind);
            if rigid {
                self.used[bone] = true;
                self.out.joints.push([bone as u16; 4]);
                self.out.weights.push([1.0, 0.0, 0.0, 0.0]);
            } else {
                self.push_influences(&m, v);
            }
        }
        for (k, missing) in lacks.into_iter().enumerate() {
            if missing {
                self.filled[k].push(m.name.clone());
            }
        }
        self.push_subsets(&m);
        self.meshes.push(std::mem::take(&mut self.out));
    }

    /// The matrix taking `m`'s vertices to the bind pose, and the bone a rigid mesh is bound
    /// to (its node's, or bone 0 for a rigid mesh in model space).
    fn binding(&self, m: &Mesh, rigid: bool, notes: &mut Vec<String>) -> (Mat4, usize) {
        // `to_root[b] * offset[b] * v_bind == to_root[b] * v_local` needs v_bind = offset⁻¹ v.
        match (rigid, m.node) {
            (true, Some(b)) => (self.offsets[b].inverse(), b),
            (true, None) => {
                notes.push(format!(
                    "rigid mesh '{}' in model space is bound to bone 0 (M3D skins everything)",
                    m.name
                ));
                (self.offsets[0].inverse(), 0)
            }
            _ => (Mat4::IDENTITY, 0),
        }
    }

    /// Vertex `v` of `m` in the bind pose: position, normal, tangent and uv (zero where `m`
    /// has none).
    fn push_vertex(&mut self, m: &Mesh, v: usize, to_bind: Mat4) {
        let out = &mut self.out;
        out.positions.push(to_bind.transform_point3(m.positions[v]));
        out.normals.push(
            m.normals
                .get(v)
                .map_or(Vec3::ZERO, |x| to_bind.transform_vector3(*x)),
        );
        out.tangents.push(
            m.tangents
                .get(v)
                .map_or(Vec4::new(0.0, 0.0, 0.0, 1.0), |t| {
                    to_bind.transform_vector3(t.truncate()).extend(t.w)
                }),
        );
        out.uvs.push(m.uvs.get(v).copied().unwrap_or_default());
    }

    /// Vertex `v`'s influences as bones of the merged skin: the 4 largest, renormalised,
    /// when it has more.
    fn push_influences(&mut self, m: &Mesh, v: usize) {
        let joints = &self.src.skins[m.skin.unwrap_or(0)].joints;
        let mut inf: Vec<(u16, f32)> = m.joints[v]
            .iter()
            .zip(&m.weights[v])
            .map(|(j, w)| (joints[*j as usize] as u16, *w))
            .collect();
        if let (Some(ej), Some(ew)) = (m.extra_joints.get(v), m.extra_weights.get(v)) {
            inf.extend(
                ej.iter()
                    .zip(ew)
                    .map(|(j, w)| (joints[*j as usize] as u16, *w)),
            );
            if ew.iter().any(|w| *w != 0.0) {
                self.over4 += 1;
                inf.sort_by(|a, b| b.1.total_cmp(&a.1));
                let sum: f32 = inf[..4].iter().map(|x| x.1).sum();
                for x in &mut inf[..4] {
                    x.1 /= sum.max(f32::MIN_POSITIVE);
                }
            }
        }
        self.out
            .joints
            .push([inf[0].0, inf[1].0, inf[2].0, inf[3].0]);
        self.out
            .weights
            .push([inf[0].1, inf[1].1, inf[2].1, inf[3].1]);
    }

    /// `m`'s triangles and one subset and material per subset it draws (the kinds and
    /// texture names made M3D tokens).
    fn push_subsets(&mut self, m: &Mesh) {
        let out = &mut self.out;
        out.indices.extend(m.indices.iter().copied());
        for s in m.draw_subsets().iter() {
            let mut mat = self
                .src
                .materials
                .get(s.material)
                .cloned()
                .unwrap_or_default();
            // The name stays whole: the M3D writer makes it a token, the asset file keeps it.
            mat.kind = token(&mat.kind, "Skinned");
            for map in [&mut mat.diffuse_map, &mut mat.normal_map] {
                *map = map.as_ref().map(|s| token(s, "texture"));
            }
            out.subsets.push(Subset {
                id: out.subsets.len() as u32,
                material: self.materials.len(),
                ..*s
            });
            self.materials.push(mat);
        }
    }

    /// What the merge dropped, reduced or computed, one note each.
    fn notes(&self, notes: &mut Vec<String>) {
        let (dropped, over4) = (self.dropped, self.over4);
        if dropped > 0 {
            notes.push(format!("{dropped} meshes dropped: their skins bind shared bones differently (M3D has one offset per bone)"));
        }
        if over4 > 0 {
            notes.push(format!(
                "{over4} vertices had more than 4 influences: kept the 4 largest, renormalised"
            ));
        }
        for (names, what) in self.filled.iter().zip([
            "normals, computed smooth ones (angle-weighted, shared where positions meet)",
            "tangents, computed from the texture coordinates",
            "texture coordinates, written as zeros",
        ]) {
            if !names.is_empty() {
                let shown: Vec<&str> = names.iter().take(4).map(String::as_str).collect();
                let more = if names.len() > 4 {
                    format!(" and {} more", names.len() - 4)
                } else {
                    String::new()
                };
                notes.push(format!(
                    "{} meshes have no {what}: {}{more}",
                    names.len(),
                    shown.join(", ")
                ));
            }
        }
    }
}

/// `src`'s clips with each bone's channels keyed together, linearly (noting the clips
/// resampled), their names made M3D tokens; morph channels left out.
fn key_clips(src: &Model, notes: &mut Vec<String>) -> Vec<Clip> {
    let mut clips = Vec::new();
    for c in &src.clips {
        let mut resampled = false;
        let start = c.start_time();
        let tracks = c
            .tracks
            .iter()
            .zip(&src.skeleton.rest)
            .map(|(t, r)| {
                let (t, re) = key_together(t, r, start);
                resampled |= re;
                t
            })
            .collect();
        if resampled {
            notes.push(format!(
                "clip '{}': STEP/CUBICSPLINE channels resampled to linear keys at 30 Hz",
                c.name
            ));
        }
        clips.push(Clip {
            frame_rate: c.frame_rate,
            morph: Vec::new(),
            name: token(&c.name, "clip"),
            tracks,
        });
    }
    clips
}

/// The bones to keep, in order: those in `used` and their ancestors (all bones when none is).
fn kept_bones(skeleton: &sinew::Skeleton, used: &[bool]) -> Vec<usize> {
    let bones = skeleton.len();
    let mut keep = used.to_vec();
    for b in (0..bones).rev() {
        if keep[b]
            && let Some(p) = skeleton.parents[b]
        {
            keep[p] = true;
        }
    }
    if keep.iter().all(|k| !k) {
        keep.fill(true);
    }
    (0..bones).filter(|b| keep[*b]).collect()
}

/// The M3D model of the `kept` bones of `src`: the `meshes` (in the bind pose in model
/// space), their `materials` and the `clips` renumbered to them, one skin binding all of them
/// by their `offsets`.
fn assemble(
    src: &Model,
    kept: &[usize],
    offsets: &[Mat4],
    mut meshes: Vec<Mesh>,
    materials: Vec<Material>,
    mut clips: Vec<Clip>,
    notes: &mut Vec<String>,
) -> Model {
    let bones = src.skeleton.len();
    let mut new_index = vec![usize::MAX; bones];
    for (n, b) in kept.iter().enumerate() {
        new_index[*b] = n;
    }
    if kept.len() < bones {
        notes.push(format!(
            "{} nodes that no vertex depends on dropped (M3D bones are joints)",
            bones - kept.len()
        ));
    }
    for out in &mut meshes {
        for j in out.joints.iter_mut().flatten() {
            *j = new_index[*j as usize] as u16;
        }
    }
    let parents: Vec<Option<usize>> = kept
        .iter()
        .map(|b| src.skeleton.parents[*b].map(|p| new_index[p]))
        .collect();
    let offsets: Vec<Mat4> = kept.iter().map(|b| offsets[*b]).collect();
    let rest: Vec<sinew::Transform> = kept.iter().map(|b| src.skeleton.rest[*b]).collect();
    for c in &mut clips {
        c.tracks = kept.iter().map(|b| c.tracks[*b].clone()).collect();
    }
    let bones = kept.len();
    let bind = sinew::Skeleton::rest_from_inverse_binds(&parents, &offsets);
    if bind
        .iter()
        .zip(&rest)
        .any(|(a, b)| !a.to_mat4().abs_diff_eq(b.to_mat4(), 1e-4))
    {
        notes.push("the rest pose differs from the bind pose: M3D keeps only the bind pose (sampling without a clip shows it)".into());
    }
    let skeleton = sinew::Skeleton {
        names: kept
            .iter()
            .map(|b| src.skeleton.names[*b].clone())
            .collect(),
        parents,
        rest: bind,
    };
    let skin = Skin {
        name: "skin".into(),
        joints: (0..bones).collect(),
        inverse_binds: offsets,
    };
    Model {
        handedness: Handedness::Left,
        skeleton,
        skins: vec![skin],
        meshes,
        materials,
        clips,
        images: src.images.clone(),
        asset: src.asset.clone(),
        unit_meters: src.unit_meters,
        ..Model::default()
    }
}

/// Fits any model into what M3D holds, saying what changed: one left-handed mesh skinned by
/// one skin over all bones, one material per subset, 4 influences, clips keyed together.
///
/// Meshes are brought under one skin (in model space, each still its own mesh, which the M3D
/// writer writes one after the other) when their skins agree on the inverse binds of shared
/// bones (meshes of a skin that disagrees are dropped); rigid meshes are bound with weight 1
/// to their node's bone. Bones that are no joint get the inverse of their rest-pose to-root
/// matrix as offset; nodes no vertex depends on are dropped.
pub fn prepare_for_m3d(model: &Model) -> Result<(Model, Vec<String>), ConvertError> {
    let mut notes = Vec::new();
    let src = to_left_handed(model);
    let bones = src.skeleton.len();
    let (offsets, fits) = offsets_and_fits(&src)?;
    if bones > u16::MAX as usize + 1 {
        return Err(ConvertError::Unsupported(format!(
            "{bones} bones: M3D blend indices address at most {} bones in sinew (16-bit joint indices); nothing written",
            u16::MAX as usize + 1
        )));
    }
    let mut merge = Merge::new(&src, &offsets, &fits);
    for m in &src.meshes {
        merge.add(m, &mut notes);
    }
    merge.notes(&mut notes);
    let Merge {
        mut meshes,
        materials,
        mut used,
        ..
    } = merge;
    if meshes.is_empty() {
        // A skeleton and its motion: M3D still has its one mesh, empty.
        meshes.push(Mesh {
            name: "mesh".into(),
            skin: Some(0),
            ..Mesh::default()
        });
    }
    let vertices: usize = meshes.iter().map(Mesh::vertex_count).sum();
    if vertices > u16::MAX as usize + 1 {
        return Err(ConvertError::Unsupported(format!(
            "vertex index {} does not fit M3D's 16-bit triangle indices ({vertices} vertices)",
            vertices - 1
        )));
    }

    let clips = key_clips(&src, &mut notes);
    // Keep joints of the skin, bones rigid meshes hang on, and their ancestors; drop the rest
    // (e.g. glTF's mesh-holder nodes), renumbering everything that refers to bones.
    for (sk, _) in src.skins.iter().zip(&fits).filter(|x| *x.1) {
        for j in &sk.joints {
            used[*j] = true;
        }
    }
    let kept = kept_bones(&src.skeleton, &used);
    let model = assemble(&src, &kept, &offsets, meshes, materials, clips, &mut notes);
    model
        .validate()
        .map_err(|e| ConvertError::Model(Box::new(e)))?;
    Ok((model, notes))
}
