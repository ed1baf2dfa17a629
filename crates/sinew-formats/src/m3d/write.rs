//! M3D writer: [`Model`] to text, floats in shortest round-trip form.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::Path;

use sinew::{Clip, Handedness, Material, Mesh, Model, Skin, Subset};

use super::{M3dError, M3dErrorKind};

/// Shortest text that parses back to exactly `v` (plain decimal for ordinary magnitudes,
/// exponent form for very small or large ones).
pub fn format_f32(out: &mut String, v: f32) {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e9).contains(&a) {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

fn unsupported(message: impl Into<String>) -> M3dError {
    M3dError::whole("<m3d writer>", M3dErrorKind::Unsupported(message.into()))
}

fn token(what: &str, s: &str) -> Result<(), M3dError> {
    if s.is_empty() || s.bytes().any(|b| b.is_ascii_whitespace()) {
        return Err(unsupported(format!(
            "{what} '{s}' cannot be written to M3D: it must be one non-empty token without spaces"
        )));
    }
    Ok(())
}

/// `name` as one M3D token: white space made `_`, `fallback` for an empty name.
pub(super) fn name_token(name: &str, fallback: &str) -> String {
    if name.is_empty() {
        return fallback.to_string();
    }
    name.chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect()
}

/// Writes `model` as M3D text.
///
/// M3D holds one left-handed skinned mesh over one skin whose joints are the bones in
/// order, one material per subset, and clips whose tracks key translation, scale and
/// rotation together (linear). Several meshes in model space over that skin are written one
/// after the other as the one mesh (their names go in the asset file,
/// [`super::write_m3d_with_files`]). Names are written as tokens (white space made `_`).
/// Anything else is refused with a message saying what does not fit; convert first.
pub fn write_m3d(model: &Model) -> Result<String, M3dError> {
    let (mesh, skin) = mesh_and_skin(model)?;
    let mesh = &*mesh;
    check_clips(&model.clips)?;
    let n = mesh.vertex_count();
    let mut s = String::with_capacity(256 * n + 1024);
    s.push_str("***************m3d-File-Header***************\n");
    let _ = writeln!(s, "#Materials {}", model.materials.len());
    let _ = writeln!(s, "#Vertices {n}");
    let _ = writeln!(s, "#Triangles {}", mesh.triangle_count());
    let _ = writeln!(s, "#Bones {}", model.skeleton.len());
    let _ = writeln!(s, "#AnimationClips {}", model.clips.len());
    write_materials(&mut s, &model.materials)?;
    write_subsets(&mut s, mesh);
    write_vertices(&mut s, mesh);
    s.push_str("***************Triangles*********************\n");
    for t in mesh.indices.chunks_exact(3) {
        let _ = writeln!(s, "{} {} {}", t[0], t[1], t[2]);
    }
    s.push_str("\n***************BoneOffsets*******************\n");
    for (k, m) in skin.inverse_binds.iter().enumerate() {
        let _ = write!(s, "BoneOffset{k}");
        numbers(&mut s, m.to_cols_array());
        s.push('\n');
    }
    s.push_str("\n***************BoneHierarchy*****************\n");
    for (k, p) in model.skeleton.parents.iter().enumerate() {
        let _ = writeln!(s, "ParentIndexOfBone{k}: {}", p.map_or(-1, |p| p as i64));
    }
    write_clips(&mut s, &model.clips);
    Ok(s)
}

/// The model's meshes one after the other (in model space over skin 0): the mesh M3D
/// writes.
pub(super) fn one_mesh(meshes: &[Mesh]) -> Result<Cow<'_, Mesh>, M3dError> {
    match meshes {
        [] => Err(unsupported("M3D holds exactly one mesh, the model has 0")),
        [mesh] => Ok(Cow::Borrowed(mesh)),
        _ => {
            if meshes.iter().any(|m| m.node.is_some() || m.skin != Some(0)) {
                return Err(unsupported(format!(
                    "M3D holds one mesh: the model's {} meshes can be written as one only in model space over skin 0",
                    meshes.len()
                )));
            }
            let mut out = Mesh {
                name: "mesh".into(),
                skin: Some(0),
                ..Mesh::default()
            };
            for m in meshes {
                append(&mut out, m);
            }
            Ok(Cow::Owned(out))
        }
    }
}

/// Appends mesh `m`'s vertices, triangles and subsets to `out`.
fn append(out: &mut Mesh, m: &Mesh) {
    let base = out.vertex_count() as u32;
    let face_base = out.triangle_count() as u32;
    out.positions.extend(m.positions.iter().copied());
    out.normals.extend(m.normals.iter().copied());
    out.tangents.extend(m.tangents.iter().copied());
    out.uvs.extend(m.uvs.iter().copied());
    out.joints.extend(m.joints.iter().copied());
    out.weights.extend(m.weights.iter().copied());
    out.indices.extend(m.indices.iter().map(|i| i + base));
    for s in m.draw_subsets().iter() {
        out.subsets.push(Subset {
            id: out.subsets.len() as u32,
            vertex_start: base + s.vertex_start,
            face_start: face_base + s.face_start,
            ..*s
        });
    }
}

/// The model's one mesh (its meshes one after the other) and one skin, checked to be what
/// M3D holds (everything but the clips).
fn mesh_and_skin(model: &Model) -> Result<(Cow<'_, Mesh>, &Skin), M3dError> {
    model
        .validate()
        .map_err(|e| M3dError::whole("<m3d writer>", M3dErrorKind::Invalid(Box::new(e))))?;
    if model.handedness != Handedness::Left {
        return Err(unsupported(
            "M3D is left-handed: convert the model to left-handed first",
        ));
    }
    let mesh = one_mesh(&model.meshes)?;

    let [skin] = model.skins.as_slice() else {
        return Err(unsupported(format!(
            "M3D holds exactly one skin, the model has {}",
            model.skins.len()
        )));
    };
    let bones = model.skeleton.len();
    if mesh.skin != Some(0) || skin.joints.iter().copied().ne(0..bones) {
        return Err(unsupported(
            "M3D needs the mesh skinned by one skin whose joints are all bones in order",
        ));
    }
    if mesh.subsets.len() != model.materials.len()
        || mesh
            .subsets
            .iter()
            .enumerate()
            .any(|(i, s)| s.material != i)
    {
        return Err(unsupported(
            "M3D needs subset i drawn with material i, one subset per material",
        ));
    }
    let n = mesh.vertex_count();
    if mesh.normals.len() != n
        || mesh.tangents.len() != n
        || mesh.uvs.len() != n
        || mesh.joints.len() != n
    {
        return Err(unsupported(
            "M3D needs normals, tangents, texture coordinates and blend indices on every vertex",
        ));
    }
    if n > u16::MAX as usize + 1 {
        return Err(unsupported(format!(
            "M3D triangle indices are 16-bit: {n} vertices do not fit"
        )));
    }
    Ok((mesh, skin))
}

/// Checks that each clip's name is one token and each track keys translation, scale and
/// rotation together.
fn check_clips(clips: &[Clip]) -> Result<(), M3dError> {
    for c in clips {
        token("clip name", &c.name)?;
        for (b, t) in c.tracks.iter().enumerate() {
            if !t.is_keyframed_together() || t.translation.is_empty() {
                return Err(unsupported(format!(
                    "clip '{}', bone {b}: M3D keys translation, scale and rotation together (linear, at least one key); resample first",
                    c.name
                )));
            }
        }
    }
    Ok(())
}

/// A space and `v` (see [`format_f32`]).
fn number(s: &mut String, v: f32) {
    s.push(' ');
    format_f32(s, v);
}

/// A space before each of `vs` (see [`format_f32`]).
fn numbers(s: &mut String, vs: impl IntoIterator<Item = f32>) {
    for v in vs {
        number(s, v);
    }
}

/// The `Materials` section (names checked to be one token each).
fn write_materials(s: &mut String, materials: &[Material]) -> Result<(), M3dError> {
    s.push_str("\n***************Materials*********************\n");
    for m in materials {
        token("material type name", &m.kind)?;
        let _ = writeln!(s, "Name: {}", name_token(&m.name, "material"));
        s.push_str("Diffuse:");
        numbers(s, m.diffuse.truncate().to_array());
        s.push_str("\nFresnel0:");
        numbers(s, m.fresnel_r0.to_array());
        s.push_str("\nRoughness:");
        number(s, m.roughness);
        let _ = writeln!(s, "\nAlphaClip: {}", m.alpha_clip as u8);
        let _ = writeln!(s, "MaterialTypeName: {}", m.kind);
        for (label, map) in [("DiffuseMap", &m.diffuse_map), ("NormalMap", &m.normal_map)] {
            let name = map.as_deref().unwrap_or("none");
            token("texture file name", name)?;
            let _ = writeln!(s, "{label}: {name}");
        }
        s.push('\n');
    }
    Ok(())
}

/// The `SubsetTable` section.
fn write_subsets(s: &mut String, mesh: &Mesh) {
    s.push_str("***************SubsetTable*******************\n");
    for sub in &mesh.subsets {
        let _ = writeln!(
            s,
            "SubsetID: {} VertexStart: {} VertexCount: {} FaceStart: {} FaceCount: {}",
            sub.id, sub.vertex_start, sub.vertex_count, sub.face_start, sub.face_count
        );
    }
}

/// The `Vertices` section.
fn write_vertices(s: &mut String, mesh: &Mesh) {
    s.push_str("\n***************Vertices**********************\n");
    for v in 0..mesh.vertex_count() {
        s.push_str("Position:");
        numbers(s, mesh.positions[v].to_array());
        s.push_str("\nTangent:");
        numbers(s, mesh.tangents[v].to_array());
        s.push_str("\nNormal:");
        numbers(s, mesh.normals[v].to_array());
        s.push_str("\nTex-Coords:");
        numbers(s, mesh.uvs[v].to_array());
        s.push_str("\nBlendWeights:");
        numbers(s, mesh.weights[v]);
        let j = mesh.joints[v];
        let _ = writeln!(s, "\nBlendIndices: {} {} {} {}\n", j[0], j[1], j[2], j[3]);
    }
}

/// The `AnimationClips` section: per clip, per bone, its keys.
fn write_clips(s: &mut String, clips: &[Clip]) {
    s.push_str("\n***************AnimationClips****************\n");
    for c in clips {
        let _ = writeln!(s, "AnimationClip {}\n{{", c.name);
        for (b, t) in c.tracks.iter().enumerate() {
            let _ = writeln!(s, "\tBone{b} #Keyframes: {}\n\t{{", t.translation.len());
            for i in 0..t.translation.len() {
                s.push_str("\t\tTime:");
                number(s, t.translation.times[i]);
                s.push_str(" Pos:");
                numbers(s, t.translation.values[i].to_array());
                s.push_str(" Scale:");
                numbers(s, t.scale.values[i].to_array());
                s.push_str(" Quat:");
                numbers(s, t.rotation.values[i].to_array());
                s.push('\n');
            }
            s.push_str("\t}\n\n");
        }
        s.push_str("}\n");
    }
}

/// Writes `model` as an M3D file.
pub fn write_m3d_file(model: &Model, path: &Path) -> Result<(), M3dError> {
    let text = write_m3d(model)?;
    crate::file::write_atomic(path, text.as_bytes())
        .map_err(|e| M3dError::whole(path.display().to_string(), M3dErrorKind::Io(e.into())))
}
