//! M3D reader: text to [`Model`], every section checked.

use std::path::Path;

use glam::{Mat4, Quat, Vec2, Vec3};
use sinew::clip::MAX_KEY_TIME;
use sinew::{Channel, Clip, Handedness, Material, Mesh, Model, Skeleton, Skin, Subset, Track};

use super::lexer::{Lexer, Token};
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
    let n = read_header(&mut lx)?;
    let materials = read_materials(&mut lx, n.materials)?;
    let subsets = read_subsets(&mut lx, &n)?;
    let mut mesh = read_vertices(&mut lx, &n, subsets)?;
    read_triangles(&mut lx, &n, &mut mesh)?;
    let (offsets, offset_tokens) = read_bone_offsets(&mut lx, n.bones)?;
    let parents = read_hierarchy(&mut lx, n.bones)?;
    let clips = read_clips(&mut lx, &n)?;
    if let Some(t) = lx.next() {
        return Err(lx.error_at(
            &t,
            format!(
                "expected end of file after {} clips, found '{}'",
                n.clips,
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
        names: (0..n.bones).map(|k| format!("bone{k}")).collect(),
        parents,
        rest,
    };
    let skin = Skin {
        name: "skin".into(),
        joints: (0..n.bones).collect(),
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

/// The header's counts.
struct Counts {
    materials: usize,
    vertices: usize,
    triangles: usize,
    bones: usize,
    clips: usize,
}

/// The `m3d-File-Header` banner and its counts.
fn read_header(lx: &mut Lexer) -> Result<Counts, M3dError> {
    lx.banner("m3d-File-Header")?;
    Ok(Counts {
        materials: count(lx, "#Materials")?,
        vertices: count(lx, "#Vertices")?,
        triangles: count(lx, "#Triangles")?,
        bones: count(lx, "#Bones")?,
        clips: count(lx, "#AnimationClips")?,
    })
}

/// The `Materials` section: `n` materials.
fn read_materials(lx: &mut Lexer, n: usize) -> Result<Vec<Material>, M3dError> {
    lx.banner("Materials")?;
    let mut materials = Vec::with_capacity(capacity(n, lx.remaining(), MIN_ITEM_BYTES));
    for _ in 0..n {
        lx.label("Name:")?;
        let name = lx.name("a material name")?;
        lx.label("Diffuse:")?;
        let diffuse = vec3(lx, "a diffuse colour component")?.extend(1.0);
        lx.label("Fresnel0:")?;
        let fresnel_r0 = vec3(lx, "a Fresnel R0 component")?;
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
    Ok(materials)
}

/// The `SubsetTable` section: one subset per material, each within the vertices and
/// triangles the header counts.
fn read_subsets(lx: &mut Lexer, n: &Counts) -> Result<Vec<Subset>, M3dError> {
    let (n_vertices, n_triangles) = (n.vertices, n.triangles);
    lx.banner("SubsetTable")?;
    let mut subsets = Vec::with_capacity(capacity(n.materials, lx.remaining(), MIN_ITEM_BYTES));
    for material in 0..n.materials {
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
    Ok(subsets)
}

/// The `Vertices` section, into the mesh (with `subsets`) that holds them.
fn read_vertices(lx: &mut Lexer, n: &Counts, subsets: Vec<Subset>) -> Result<Mesh, M3dError> {
    lx.banner("Vertices")?;
    let cap = capacity(n.vertices, lx.remaining(), MIN_VERTEX_BYTES);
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
    for _ in 0..n.vertices {
        lx.label("Position:")?;
        mesh.positions.push(vec3(lx, "a position coordinate")?);
        lx.label("Tangent:")?;
        let t = vec3(lx, "a tangent component")?;
        mesh.tangents
            .push(t.extend(lx.f32("the tangent's handedness w")?));
        lx.label("Normal:")?;
        mesh.normals.push(vec3(lx, "a normal component")?);
        lx.label("Tex-Coords:")?;
        mesh.uvs.push(Vec2::new(
            lx.f32("a texture coordinate")?,
            lx.f32("a texture coordinate")?,
        ));
        mesh.weights.push(read_blend_weights(lx)?);
        mesh.joints.push(read_blend_indices(lx, n.bones)?);
    }
    Ok(mesh)
}

/// A vertex's `BlendWeights:`, each at least 0 with a finite sum.
fn read_blend_weights(lx: &mut Lexer) -> Result<[f32; 4], M3dError> {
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
    Ok(w)
}

/// A vertex's `BlendIndices:`, each a bone of the `n_bones`.
fn read_blend_indices(lx: &mut Lexer, n_bones: usize) -> Result<[u16; 4], M3dError> {
    let max_bone = n_bones as i64 - 1;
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
    Ok(j)
}

/// The `Triangles` section, into `mesh`'s indices.
fn read_triangles(lx: &mut Lexer, n: &Counts, mesh: &mut Mesh) -> Result<(), M3dError> {
    let n_vertices = n.vertices;
    lx.banner("Triangles")?;
    mesh.indices
        .reserve(3 * capacity(n.triangles, lx.remaining(), MIN_ITEM_BYTES));
    for _ in 0..n.triangles {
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
    Ok(())
}

/// The `BoneOffsets` section: each bone's offset matrix, and the token of its label (for
/// errors about the bind pose it implies).
fn read_bone_offsets<'a>(
    lx: &mut Lexer<'a>,
    n_bones: usize,
) -> Result<(Vec<Mat4>, Vec<Token<'a>>), M3dError> {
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
    Ok((offsets, offset_tokens))
}

/// The `BoneHierarchy` section: each bone's parent, which comes before it.
fn read_hierarchy(lx: &mut Lexer, n_bones: usize) -> Result<Vec<Option<usize>>, M3dError> {
    lx.banner("BoneHierarchy")?;
    // All `n_bones` offsets were read: the count is bounded by the file.
    let mut parents = Vec::with_capacity(n_bones);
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
    Ok(parents)
}

/// The `AnimationClips` section: each clip with a track per bone.
fn read_clips(lx: &mut Lexer, n: &Counts) -> Result<Vec<Clip>, M3dError> {
    lx.banner("AnimationClips")?;
    let mut clips = Vec::with_capacity(capacity(n.clips, lx.remaining(), 4 * MIN_ITEM_BYTES));
    for _ in 0..n.clips {
        lx.label("AnimationClip")?;
        let name = lx.name("a clip name")?;
        lx.label("{")?;
        // Every bone's parent was read: the count is bounded by the file.
        let mut tracks = Vec::with_capacity(n.bones);
        for k in 0..n.bones {
            tracks.push(read_track(lx, &name, k)?);
        }
        lx.label("}")?;
        clips.push(Clip {
            frame_rate: None,
            name,
            tracks,
            morph: Vec::new(),
        });
    }
    Ok(clips)
}

/// Bone `k`'s track in clip `clip`: its keys, in time order, within [`MAX_KEY_TIME`].
fn read_track(lx: &mut Lexer, clip: &str, k: usize) -> Result<Track, M3dError> {
    lx.indexed_label("Bone", "", k)?;
    let n_keys = count(lx, "#Keyframes:")?;
    if n_keys == 0 {
        return Err(lx.error_here(format!(
            "bone {k} of clip '{clip}' has no keyframes (at least one is needed)"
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
            return Err(lx.error_at(
                &tok,
                format!(
                    "key time {t} is not after the previous key's time {prev} (keys must be sorted)"
                ),
            ));
        }
        times.push(t);
        lx.label("Pos:")?;
        tr.push(vec3(lx, "a translation component")?);
        lx.label("Scale:")?;
        sc.push(vec3(lx, "a scale component")?);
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
    Ok(Track {
        translation: Channel::linear(times.clone(), tr),
        rotation: Channel::linear(times.clone(), ro),
        scale: Channel::linear(times, sc),
    })
}

/// `none` in a map slot means "no texture" (what the writer puts there for a missing map).
fn map_name(s: String) -> Option<String> {
    if s == "none" { None } else { Some(s) }
}
