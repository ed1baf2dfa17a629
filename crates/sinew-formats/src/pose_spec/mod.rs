//! Pose specs (`--pose SPEC.json`): a layer stack — normal layers with masks, additive
//! layers, IK jobs — read from JSON, resolved against one model and evaluated once into a
//! [`Character`](sinew::Character).
//!
//! ```json
//! {"threshold": 0.1,
//!  "layers":   [{"clip": "Walk", "time": 0.3, "weight": 0.5,
//!                "mask": {"default": 1.0, "bones": {"b_Neck_04": 0.0}}}],
//!  "additive": [{"clip": "Survey", "time": 1.2, "weight": 0.7, "reference": 0.0}],
//!  "ik": [{"type": "two_bone", "start": "A", "mid": "B", "end": "C",
//!          "target": [0, 0, 0], "pole": [0, 0, 1], "weight": 1.0},
//!         {"type": "aim", "joint": "D", "forward": [0, 0, 1], "up": [0, 1, 0],
//!          "pole": [0, 1, 0], "target": [0, 1, 2], "weight": 1.0}]}
//! ```
//! `clip` is a name or an index; `reference` a clip time or `"rest"` (default: the clip's
//! start); targets and poles are in model space.
//!
//! ```
//! let model = sinew_offline::demo::build();
//! let mut rig = sinew::Rig::build(&model).unwrap();
//! let json = br#"{"layers": [{"clip": 0, "time": 0.25}],
//!                 "additive": [{"clip": 0, "time": 0.5, "weight": 0.5, "reference": "rest"}]}"#;
//! let mut spec = sinew_formats::pose_spec::parse("spec.json", json, &model, &mut rig).unwrap();
//! let mut character = sinew::Character::posing_only(&rig);
//! spec.evaluate(&rig, &mut character).unwrap();
//! assert!(character.palettes.iter().flatten().all(|m| m.is_finite()));
//! ```

mod evaluate;
mod json;
mod resolve;

use std::path::{Path, PathBuf};

use sinew::ik::{AimIk, TwoBoneIk};
use sinew::{Model, Rig};

/// Largest spec file read (a layer stack is a few hundred bytes).
pub const MAX_SPEC_BYTES: u64 = 1 << 20;

/// The largest sum of a spec's normal (or additive) layer weights, each times its largest
/// mask weight: beyond it a blend's sums leave f32's range.
pub const MAX_WEIGHT_SUM: f64 = 1e6;

/// Most layers (normal and additive together) and most IK jobs a spec may hold (each layer
/// holds a pose of the skeleton, each additive layer a delta clip).
pub const MAX_SPEC_LAYERS: usize = 64;

/// A pose spec that cannot be read, parsed or resolved, or whose evaluation failed; each
/// names the file and the JSON path (`layers[0].clip`) of what is wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PoseSpecError {
    /// The file could not be read (missing, not a regular file, too large).
    #[error("reading {}: {source}", file.display())]
    Io {
        /// The spec file.
        file: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON of the spec's shape.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Json {
        /// The spec file.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What serde expected there.
        message: String,
    },
    /// A value is out of range or names something the model does not have.
    #[error("{}: {path}: {message}", file.display())]
    Invalid {
        /// The spec file.
        file: PathBuf,
        /// JSON path of the value (`layers[0].clip`).
        path: String,
        /// What was found and what was expected.
        message: String,
    },
    /// A runtime job refused a layer or an IK job.
    #[error("{}: {path}: {source}", file.display())]
    Job {
        /// The spec file.
        file: PathBuf,
        /// JSON path of the layer or job (`ik[1]`).
        path: String,
        /// The job's error.
        #[source]
        source: sinew::JobError,
    },
    /// Adding an additive layer's delta clip to the rig failed.
    #[error("{}: {path}: {source}", file.display())]
    Rig {
        /// The spec file.
        file: PathBuf,
        /// JSON path of the additive layer.
        path: String,
        /// The rig's error.
        #[source]
        source: Box<sinew::RigError>,
    },
}

/// One resolved layer: an animation of the rig sampled at `time`, with its weight and
/// optional per-bone mask.
#[derive(Clone, Debug)]
struct ResolvedLayer {
    animation: usize,
    time: f32,
    weight: f32,
    mask: Option<Vec<f32>>,
}

/// One IK job, in the spec's order.
#[derive(Clone, Debug)]
enum IkJob {
    TwoBone(TwoBoneIk),
    Aim(AimIk),
}

/// A parsed spec, its names resolved against one model and its rig.
#[derive(Clone, Debug)]
pub struct PoseSpec {
    threshold: f32,
    layers: Vec<ResolvedLayer>,
    additive: Vec<ResolvedLayer>,
    ik: Vec<IkJob>,
    /// Sampled local poses, one per normal layer then one per additive layer (kept so
    /// that evaluating again does not allocate them).
    poses: Vec<Vec<sinew::Transform>>,
    /// Whether each IK job reached its target, after [`PoseSpec::evaluate`].
    pub ik_reached: Vec<bool>,
    /// The spec file, for messages.
    file: PathBuf,
}

/// Reads `path` (a regular file of at most [`MAX_SPEC_BYTES`]) and resolves it for `model`,
/// adding the additive layers' delta clips to `rig`.
pub fn load(path: &Path, model: &Model, rig: &mut Rig) -> Result<PoseSpec, PoseSpecError> {
    let bytes =
        crate::file::read_regular(path, MAX_SPEC_BYTES).map_err(|source| PoseSpecError::Io {
            file: path.to_path_buf(),
            source,
        })?;
    parse(path, &bytes, model, rig)
}

/// Parses spec `bytes` (named `file` in messages) and resolves them for `model`, adding the
/// additive layers' delta clips to `rig`.
pub fn parse(
    file: impl AsRef<Path>,
    bytes: &[u8],
    model: &Model,
    rig: &mut Rig,
) -> Result<PoseSpec, PoseSpecError> {
    let file = file.as_ref();
    let spec: json::Spec = serde_json::from_slice(bytes).map_err(|e| {
        let text = e.to_string();
        PoseSpecError::Json {
            file: file.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: text
                .rsplit_once(" at line")
                .map_or(text.clone(), |(m, _)| m.to_string()),
        }
    })?;
    resolve::Resolver { file, model }.resolve(&spec, rig)
}
