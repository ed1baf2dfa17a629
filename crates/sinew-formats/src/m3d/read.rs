//! M3D reader: text to [`Model`], every section checked.

use std::path::Path;

use glam::{Mat4, Quat, Vec2, Vec3};
use sinew::clip::MAX_KEY_TIME;
use sinew::{Channel, Clip, Handedness, Material, Mesh, Model, Skeleton, Skin, Subset, Track};

use super::lexer::Lexer;
use super::{M3dError, M3dErrorKind};

/// Smallest number of bytes one item of each kind takes in a valid file (tokens and
/// separators); used so that a header count never reserves more than the file could hold.
const MIN_VERTEX_BYTES: usize = 80;
const MIN_ITEM_BYTES: usize = 6;

fn capacity(count: usize, remaining: usize, min_bytes: usize) -> usize {
    count.min(remaining / min_bytes + 1)
}

/// Reads an M3D file from disk (the file name appears in error messages), with the copyright
/// and extras of `<stem>.asset.json` beside it where present ([`super::asset_path`]), and
/// the PNG and JPEG files its materials name, from its folder, as the model's images.
pub fn read_m3d_file(path: &Path) -> Result<Model, M3dError> {
    let name = path.display().to_string();
    let bytes = crate::file::read_regular(path, crate::file::MAX_MODEL_BYTES)
        .map_err(|e| M3dError::whole(&name, M3dErrorKind::Io(e.into())))?;
    let mut model = read_m3d(&name, &bytes)?;
    super::sidecar::read_asset(path, &mut model);
    super::sidecar::read_textures(path, &mut model);
    Ok(model)
}

fn vec3(lx: &mut Lexer, what: &str) -> Result<Vec3, M3dError> {
    Ok(Vec3::new(lx.f32(what)?, lx.f32(what)?, lx.f32(what)?))
}

fn count(lx: &mut Lexer, label: &str) -> Result<usize, M3dError> {
    lx.label(label)?;
    let what = format!("a count after '{label}'");
    let t = lx.expect(&what)?;
    let s = String::from_utf8_lossy(t.text);
    match s.parse::<i64>() {
        Ok(v) if v < 0 => Err(lx.error_at(&t, format!("expected {what}, found negative {v}"))),
        Ok(v) if v > u32::MAX as i64 => Err(lx.error_at(
            &t,
            format!("expected {what} (at most {}), found {v}", u32::MAX),
        )),
        Ok(v) => Ok(v as usize),
        Err(_) => Err(lx.error_at(
            &t,
            format!("expected {what} (an integer), found '{}'", t.show()),
        )),
    }
}

/// Reads M3D text (`name` is used in error messages). The model is left-handed
/// ([`Handedness::Left`]), has one mesh and one skin over every bone (the file's offsets),
/// and its rest pose is the bind pose implied by the offsets.
pub fn read_m3d(name: &str, src: &[u8]) -> Result<Model, M3dError> {
    let mut lx = Lexer::new(name, src);

    lx.banner("m3d-File-Header")?;
    let n_materials = count(&mut lx, "#Materials")?;
    let n_vertices = count(&mut lx, "#Vertices")?;
    let n_triangles = count(&mut lx, "#Triangles")?;
    let n_bones = count(&mut lx, "#Bones")?;
    let n_clips = count(&mut lx, "#AnimationClips")?;

    lx.banner("Materials")?;
    let mut materials = Vec::with_capacity(capacity(n_materials, lx.remaining(), MIN_ITEM_BYTES));
    for _ in 0..n_materials {
        lx.label("Name:")?;
        let name = lx.name("a material name")?;
        lx.label("Diffuse:")?;
        let diffuse = vec3(&mut lx, "a diffuse colour component")?.extend(1.0);
        lx.label("Fresnel0:")?;
        let fresnel_r0 = vec3(&mut lx, "a Fresnel R0 component")?;
        lx.label("Roughness:")?;
        let roughness = lx.f32("a roughness")?;
        lx.label("AlphaClip:")?;
        let alpha_clip = lx.int("AlphaClip 0 or 1", 0, 1)?.0 == 1;
        lx.label("MaterialTypeName:")?;
        let kind = lx.name("a material type name")?;
        lx.label("DiffuseMap:")?;
        let diffuse_map = map_name(lx.name("a diffuse map file name")?);
        lx.label("NormalMap:")?;
        let normal_map = map_name(lx.name("a normal map file name")?);
        materials.push(Material {
            name,
            diffuse,
            fresnel_r0,
            roughness,
            alpha_clip,
            kind,
            diffuse_map,
            normal_map,
            ..Material::default()
        });
    }

    lx.banner("SubsetTable")?;
    let mut subsets = Vec::with_capacity(capacity(n_materials, lx.remaining(), MIN_ITEM_BYTES));
    for material in 0..n_materials {
        lx.label("SubsetID:")?;
        let id = lx.int("a subset id", 0, u32::MAX as i64)?.0 as u32;
        lx.label("VertexStart:")?;
        let (vs, vs_tok) = lx.int("a vertex start", 0, u32::MAX as i64)?;
        lx.label("VertexCount:")?;
        let (vc, vc_tok) = lx.int("a vertex count", 0, u32::MAX as i64)?;
        if vs + vc > n_vertices as i64 {
            let _ = vs_tok;
            return Err(lx.error_at(
                &vc_tok,
                format!("subset vertices {vs}+{vc} exceed #Vertices {n_vertices}"),
            ));
        }
        lx.label("FaceStart:")?;
        let (fs, _) = lx.int("a face start", 0, u32::MAX as i64)?;
        lx.label("FaceCount:")?;
        let (fc, fc_tok) = lx.int("a face count", 0, u32::MAX as i64)?;
        if fs + fc > n_triangles as i64 {
            return Err(lx.error_at(
                &fc_tok,
                format!("subset faces {fs}+{fc} exceed #Triangles {n_triangles}"),
            ));
        }
        subsets.push(Subset {
            id,
            vertex_start: vs as u32,
            vertex_count: vc as u32,
            face_start: fs as u32,
            face_count: fc as u32,
            material,
        });
    }

    lx.banner("Vertices")?;
    let cap = capacity(n_vertices, lx.remaining(), MIN_VERTEX_BYTES);
    let mut mesh = Mesh {
        name: "mesh".into(),
        skin: Some(0),
        positions: Vec::with_capacity(cap).into(),
        normals: Vec::with_capacity(cap).into(),
        tangents: Vec::with_capacity(cap).into(),
        uvs: Vec::with_capacity(cap).into(),
        joints: Vec::with_capacity(cap).into(),
        weights: Vec::with_capacity(cap).into(),
        indices: Vec::new().into(),
        subsets,
        ..Mesh::default()
    };
    let max_bone = n_bones as i64 - 1;
    for _ in 0..n_vertices {
        lx.label("Position:")?;
        mesh.positions.push(vec3(&mut lx, "a position coordinate")?);
        lx.label("Tangent:")?;
        let t = vec3(&mut lx, "a tangent component")?;
        mesh.tangents
            .push(t.extend(lx.f32("the tangent's handedness w")?));
        lx.label("Normal:")?;
        mesh.normals.push(vec3(&mut lx, "a normal component")?);
        lx.label("Tex-Coords:")?;
        mesh.uvs.push(Vec2::new(
            lx.f32("a texture coordinate")?,
            lx.f32("a texture coordinate")?,
        ));
        let wtok = lx.label_token("BlendWeights:")?;
        let mut w = [0f32; 4];
        for x in &mut w {
            *x = lx.f32("a blend weight")?;
        }
        if let Some(bad) = w.iter().find(|x| **x < 0.0) {
            return Err(lx.error_at(&wtok, format!("expected blend weights >= 0, found {bad}")));
        }
        let sum: f32 = w.iter().sum();
        if !sum.is_finite() {
            return Err(lx.error_at(
                &wtok,
                format!("expected blend weights with a finite sum, found {w:?} (sum {sum})"),
            ));
        }
        mesh.weights.push(w);
        lx.label("BlendIndices:")?;
        let mut j = [0u16; 4];
        for x in &mut j {
            let (v, tok) = lx.int("a blend index", i64::MIN, i64::MAX)?;
            if !(0..=max_bone).contains(&v) {
                return Err(lx.error_at(
                    &tok,
                    format!("blend index {v} out of range: the model has {n_bones} bones"),
                ));
            }
            *x = u16::try_from(v).map_err(|_| {
                lx.error_at(
                    &tok,
                    format!(
                        "blend index {v} does not fit sinew's 16-bit joint indices (at most {} bones can carry vertices)",
                        u16::MAX as usize + 1
                    ),
                )
            })?;
        }
        mesh.joints.push(j);
    }

    lx.banner("Triangles")?;
    mesh.indices
        .reserve(3 * capacity(n_triangles, lx.remaining(), MIN_ITEM_BYTES));
    for _ in 0..n_triangles {
        for _ in 0..3 {
            let (v, tok) = lx.int("a triangle vertex index", 0, u16::MAX as i64)?;
            if v as usize >= n_vertices {
                return Err(lx.error_at(
                    &tok,
                    format!("triangle vertex index {v} >= #Vertices {n_vertices}"),
                ));
            }
            mesh.indices.push(v as u32);
        }
    }

    lx.banner("BoneOffsets")?;
    let mut offsets = Vec::with_capacity(capacity(n_bones, lx.remaining(), 4 * MIN_ITEM_BYTES));
    let mut offset_tokens = Vec::with_capacity(offsets.capacity());
    for k in 0..n_bones {
        offset_tokens.push(lx.indexed_label("BoneOffset", "", k)?);
        let mut m = [0f32; 16];
        for x in &mut m {
            *x = lx.f32("a bone offset matrix element")?;
        }
        offsets.push(Mat4::from_cols_array(&m));
    }

    lx.banner("BoneHierarchy")?;
    let mut parents = Vec::with_capacity(offsets.len());
    for k in 0..n_bones {
        lx.indexed_label("ParentIndexOfBone", ":", k)?;
        let (p, tok) = lx.int("a parent index", -1, i64::MAX)?;
        if p >= n_bones as i64 {
            return Err(lx.error_at(
                &tok,
                format!("parent index {p} out of range: the model has {n_bones} bones"),
            ));
        }
        if p >= k as i64 {
            return Err(lx.error_at(
                &tok,
                format!("bone {k}: parent {p} does not come before it (parents must precede children; a cycle or a bone order the book cannot evaluate)"),
            ));
        }
        parents.push(if p < 0 { None } else { Some(p as usize) });
    }

    lx.banner("AnimationClips")?;
    let mut clips = Vec::with_capacity(capacity(n_clips, lx.remaining(), 4 * MIN_ITEM_BYTES));
    for _ in 0..n_clips {
        lx.label("AnimationClip")?;
        let name = lx.name("a clip name")?;
        lx.label("{")?;
        let mut tracks = Vec::with_capacity(parents.len());
        for k in 0..n_bones {
            lx.indexed_label("Bone", "", k)?;
            let n_keys = count(&mut lx, "#Keyframes:")?;
            if n_keys == 0 {
                return Err(lx.error_here(format!(
                    "bone {k} of clip '{name}' has no keyframes (at least one is needed)"
                )));
            }
            lx.label("{")?;
            let cap = capacity(n_keys, lx.remaining(), 12 * MIN_ITEM_BYTES);
            let mut times = Vec::with_capacity(cap);
            let (mut tr, mut sc, mut ro) = (
                Vec::with_capacity(cap),
                Vec::with_capacity(cap),
                Vec::with_capacity(cap),
            );
            for _ in 0..n_keys {
                let tok = lx.label_token("Time:")?;
                let t = lx.f32("a key time")?;
                if t.abs() > MAX_KEY_TIME {
                    return Err(lx.error_at(
                        &tok,
                        format!("expected a key time within ±{MAX_KEY_TIME} s, found {t}"),
                    ));
                }
                if let Some(&prev) = times.last()
                    && t <= prev
                {
                    return Err(lx.error_at(&tok, format!("key time {t} is not after the previous key's time {prev} (keys must be sorted)")));
                }
                times.push(t);
                lx.label("Pos:")?;
                tr.push(vec3(&mut lx, "a translation component")?);
                lx.label("Scale:")?;
                sc.push(vec3(&mut lx, "a scale component")?);
                lx.label("Quat:")?;
                let q = [
                    lx.f32("a quaternion component")?,
                    lx.f32("a quaternion component")?,
                    lx.f32("a quaternion component")?,
                    lx.f32("a quaternion component")?,
                ];
                ro.push(Quat::from_xyzw(q[0], q[1], q[2], q[3]));
            }
            lx.label("}")?;
            tracks.push(Track {
                translation: Channel::linear(times.clone(), tr),
                rotation: Channel::linear(times.clone(), ro),
                scale: Channel::linear(times, sc),
            });
        }
        lx.label("}")?;
        clips.push(Clip {
            name,
            tracks,
            morph: Vec::new(),
        });
    }
    if let Some(t) = lx.next() {
        return Err(lx.error_at(
            &t,
            format!(
                "expected end of file after {n_clips} clips, found '{}'",
                t.show()
            ),
        ));
    }

    let rest = Skeleton::rest_from_inverse_binds(&parents, &offsets);
    if let Some(k) = rest.iter().position(|r| !r.is_finite()) {
        return Err(lx.error_at(
            &offset_tokens[k],
            format!("bone {k}: the bind pose implied by this offset matrix is not finite (expected an invertible offset of moderate scale)"),
        ));
    }
    let skeleton = Skeleton {
        names: (0..n_bones).map(|k| format!("bone{k}")).collect(),
        parents,
        rest,
    };
    let skin = Skin {
        name: "skin".into(),
        joints: (0..n_bones).collect(),
        inverse_binds: offsets,
    };
    let model = Model {
        handedness: Handedness::Left,
        skeleton,
        skins: vec![skin],
        meshes: vec![mesh],
        materials,
        clips,
        ..Model::default()
    };
    model
        .validate()
        .map_err(|e| M3dError::whole(name, M3dErrorKind::Invalid(Box::new(e))))?;
    Ok(model)
}

/// `none` in a map slot means "no texture" (what the writer puts there for a missing map).
fn map_name(s: String) -> Option<String> {
    if s == "none" { None } else { Some(s) }
}
