//! Reading an FBX file: ufbx's options, the scene's limits, and the model put together from
//! its nodes, materials, meshes and animation stacks.

use std::path::Path;

use sinew::{Handedness, Model};

use super::{FbxError, FbxErrorKind, MAX_FBX_NODES};

/// How an FBX file is read.
#[derive(Clone, Debug, PartialEq)]
pub struct FbxOptions {
    /// Turn the scene to sinew's convention (right-handed, Y up) on its root node; `false`
    /// keeps the file's own axes (as the tool that made it exports them).
    pub convert_axes: bool,
}

impl Default for FbxOptions {
    fn default() -> Self {
        Self { convert_axes: true }
    }
}

/// Reads an `.fbx` file (binary or ASCII); external textures resolve beside it.
pub fn read_fbx_file(path: &Path) -> Result<Model, FbxError> {
    let name = super::display(path);
    let bytes = crate::file::read_regular(path, crate::file::MAX_MODEL_BYTES)
        .map_err(|e| FbxError::of(&name, "", FbxErrorKind::Io(e.into())))?;
    read_fbx(&name, &bytes)
}

/// Reads FBX bytes (`name` is used in errors), turned to sinew's convention.
pub fn read_fbx(name: &str, bytes: &[u8]) -> Result<Model, FbxError> {
    read_fbx_with(name, bytes, &FbxOptions::default())
}

/// Reads FBX bytes (`name` is used in errors) as `options` say.
pub fn read_fbx_with(name: &str, bytes: &[u8], options: &FbxOptions) -> Result<Model, FbxError> {
    let scene = parse(name, bytes, options)?;
    let mut warnings = Vec::new();
    let nodes = super::nodes::read_nodes(name, &scene)?;
    let (mut materials, images, material_of) =
        super::materials::read_materials(&scene, &mut warnings);
    let built = super::mesh::read_meshes(name, &scene, &nodes, &material_of, &mut warnings)?;
    if built.needs_default_material {
        materials.push(super::materials::default_material());
    }
    let clips =
        super::animation::read_clips(name, &scene, &nodes, &built.morph_nodes, &mut warnings)?;
    describe(&scene, options, &mut warnings);
    let model = Model {
        handedness: Handedness::Right,
        skeleton: nodes.skeleton,
        skins: built.skins,
        meshes: built.meshes,
        materials,
        clips,
        images,
        bone_nodes: Vec::new(),
        warnings,
        asset: sinew::Asset::default(),
        unit_meters: unit_meters(&scene),
    };
    model
        .validate()
        .map_err(|e| FbxError::of(name, "", FbxErrorKind::Model(Box::new(e))))?;
    Ok(model)
}

/// Parses FBX bytes with the options [`read_fbx_with`] uses and drops the scene: ufbx's share
/// of a load, for benchmarks that compare the two.
pub fn parse_fbx_only(name: &str, bytes: &[u8], options: &FbxOptions) -> Result<(), FbxError> {
    parse(name, bytes, options).map(drop)
}

/// ufbx's options: bounded memory, geometry and scale inheritance as plain TRS nodes, and
/// (by default) the axes turned to right-handed Y up on the root.
pub(super) fn load_options(bytes: &[u8], options: &FbxOptions) -> ufbx::LoadOpts<'static> {
    // A scene takes some multiple of its file; past this the file is refused, not loaded.
    let limit = (bytes.len().saturating_mul(32)).clamp(64 << 20, 8 << 30);
    let mut opts = ufbx::LoadOpts {
        generate_missing_normals: true,
        inherit_mode_handling: ufbx::InheritModeHandling::HelperNodes,
        space_conversion: ufbx::SpaceConversion::TransformRoot,
        node_depth_limit: MAX_FBX_NODES as u32,
        index_error_handling: ufbx::IndexErrorHandling::AbortLoading,
        ..Default::default()
    };
    opts.temp_allocator.memory_limit = limit;
    opts.result_allocator.memory_limit = limit;
    if options.convert_axes {
        opts.target_axes = ufbx::CoordinateAxes {
            right: ufbx::CoordinateAxis::PositiveX,
            up: ufbx::CoordinateAxis::PositiveY,
            front: ufbx::CoordinateAxis::PositiveZ,
        };
    }
    opts
}

/// The parsed scene, or ufbx's error, located where ufbx's is not: a truncated file at its
/// end, broken geometry at its mesh's node ([`super::locate`]).
fn parse(name: &str, bytes: &[u8], options: &FbxOptions) -> Result<ufbx::SceneRoot, FbxError> {
    let scene = ufbx::load_memory(bytes, load_options(bytes, options)).map_err(|e| {
        let message = format!("{e:?}").trim().to_string();
        match e.type_ {
            ufbx::ErrorType::MemoryLimit | ufbx::ErrorType::AllocationLimit => {
                FbxError::of(name, "", FbxErrorKind::Limit(message))
            }
            ufbx::ErrorType::TruncatedFile => FbxError::of(
                name,
                format!("byte {}", bytes.len()),
                FbxErrorKind::Parse(format!(
                    "{message}: the file ends before the data it announces"
                )),
            ),
            ufbx::ErrorType::Unknown => super::locate::in_geometry(name, bytes, options, &message)
                .unwrap_or_else(|| FbxError::of(name, "", FbxErrorKind::Parse(message))),
            _ => FbxError::of(name, "", FbxErrorKind::Parse(message)),
        }
    })?;
    if scene.nodes.len() > MAX_FBX_NODES {
        return Err(FbxError::limit(
            name,
            "",
            format!(
                "{} nodes: at most {MAX_FBX_NODES} are read",
                scene.nodes.len()
            ),
        ));
    }
    Ok(scene)
}

/// Metres per unit of the file's lengths (kept as they are), where it says a usable one.
fn unit_meters(scene: &ufbx::Scene) -> Option<f32> {
    let u = scene.settings.original_unit_meters as f32;
    (u.is_finite() && u > 0.0).then_some(u)
}

/// The file's unit, axes and frame rate, said once.
fn describe(scene: &ufbx::Scene, options: &FbxOptions, warnings: &mut Vec<String>) {
    let s = &scene.settings;
    let unit = s.original_unit_meters;
    let unit_name = match unit {
        u if (u - 0.01).abs() < 1e-9 => " (centimetres)".to_string(),
        u if (u - 1.0).abs() < 1e-9 => " (metres)".to_string(),
        u if (u - 0.0254).abs() < 1e-9 => " (inches)".to_string(),
        _ => String::new(),
    };
    let up = file_up(scene, options);
    let turned = if options.convert_axes && up != "+Y" {
        ", turned to +Y up on the root node"
    } else {
        ""
    };
    warnings.push(format!(
        "FBX units: 1 unit = {unit} m{unit_name}, kept; up axis {up}{turned}; {} frames per second",
        s.frames_per_second
    ));
}

/// The file's up axis: as its header says; else (files that say none, where ufbx takes the
/// tool's convention) the axis the root node's conversion turns to +Y, or the axes read.
fn file_up(scene: &ufbx::Scene, options: &FbxOptions) -> &'static str {
    let s = &scene.settings;
    if !matches!(s.original_axis_up, ufbx::CoordinateAxis::Unknown) {
        return axis_name(s.original_axis_up);
    }
    if !options.convert_axes {
        return axis_name(s.axes.up);
    }
    let turn = quat(scene.root_node.local_transform.rotation);
    let up = turn.inverse() * glam::Vec3::Y;
    let axes = [
        (glam::Vec3::X, "+X"),
        (glam::Vec3::NEG_X, "-X"),
        (glam::Vec3::Y, "+Y"),
        (glam::Vec3::NEG_Y, "-Y"),
        (glam::Vec3::Z, "+Z"),
        (glam::Vec3::NEG_Z, "-Z"),
    ];
    axes.iter()
        .find(|(a, _)| a.dot(up) > 0.99)
        .map_or("unknown", |(_, n)| n)
}

/// `+X`, `-Z`, ... for an axis.
fn axis_name(a: ufbx::CoordinateAxis) -> &'static str {
    match a {
        ufbx::CoordinateAxis::PositiveX => "+X",
        ufbx::CoordinateAxis::NegativeX => "-X",
        ufbx::CoordinateAxis::PositiveY => "+Y",
        ufbx::CoordinateAxis::NegativeY => "-Y",
        ufbx::CoordinateAxis::PositiveZ => "+Z",
        ufbx::CoordinateAxis::NegativeZ => "-Z",
        _ => "unknown",
    }
}

/// ufbx's column-major 3×4 matrix as a glam 4×4 one.
pub(super) fn mat4(m: &ufbx::Matrix) -> glam::Mat4 {
    glam::Mat4::from_cols_array(&[
        m.m00 as f32,
        m.m10 as f32,
        m.m20 as f32,
        0.0,
        m.m01 as f32,
        m.m11 as f32,
        m.m21 as f32,
        0.0,
        m.m02 as f32,
        m.m12 as f32,
        m.m22 as f32,
        0.0,
        m.m03 as f32,
        m.m13 as f32,
        m.m23 as f32,
        1.0,
    ])
}

/// A ufbx vector as a glam one.
pub(super) fn vec3(v: ufbx::Vec3) -> glam::Vec3 {
    glam::Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A ufbx quaternion as a glam one.
pub(super) fn quat(q: ufbx::Quat) -> glam::Quat {
    glam::Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32)
}
