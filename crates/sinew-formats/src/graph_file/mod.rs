//! Animation graph files (`--graph G.json`): parameters, layers of state machines, blend
//! spaces and transitions, read from JSON and built into a [`sinew::graph::Graph`] for one
//! model; and drive files (`--drive D.json`), timelines of parameter changes. The format is
//! documented in `docs/graph.md`.
//!
//! ```json
//! {"parameters": {"speed": "float", "jump": "trigger"},
//!  "entry": "move",
//!  "states": {
//!    "move": {"blend_space": {"type": "1d", "parameter": "speed",
//!             "points": [{"at": 0, "clip": "idle"}, {"at": 1.4, "clip": "walk"}]}},
//!    "jump": {"clip": "jump", "loop": false}},
//!  "transitions": [
//!    {"from": "*", "to": "jump", "when": ["jump"], "blend": "inertialize", "duration": 0.15},
//!    {"from": "jump", "to": "move", "exit_time": 0.9, "duration": 0.25}]}
//! ```
//!
//! ```
//! let model = sinew_offline::demo::build();
//! let mut rig = sinew::Rig::build(&model).unwrap();
//! let json = br#"{"parameters": {"wave": "trigger"}, "entry": "walk",
//!   "states": {"walk": {"clip": "walk"}, "wave": {"clip": "wave", "loop": false}},
//!   "transitions": [{"from": "walk", "to": "wave", "when": ["wave"]},
//!                   {"from": "wave", "to": "walk", "exit_time": 1.0}]}"#;
//! let graph = sinew_formats::graph_file::parse("g.json", json, &model, &mut rig).unwrap();
//! assert_eq!(graph.layers()[0].states.len(), 2);
//! ```

mod drive;
mod json;
mod resolve;

use std::path::{Path, PathBuf};

use sinew::graph::{Graph, GraphError};
use sinew::{Model, Rig};

pub use drive::{Drive, DriveStep, load_drive, parse_drive};
pub use resolve::DEFAULT_DURATION;

/// The locomotion graph of the built-in demo character (idle, walk, run and strafes in a 2D
/// space of strafe × speed; jump and wave on triggers), as JSON.
pub const DEMO_LOCOMOTION: &str = include_str!("../../graphs/demo_locomotion.json");

/// A drive for [`DEMO_LOCOMOTION`]: stand, walk, run, jump, strafe, stop, wave (8 s).
pub const DEMO_DRIVE: &str = include_str!("../../graphs/demo_drive.json");

/// Largest graph or drive file read.
pub const MAX_GRAPH_BYTES: u64 = 4 << 20;

/// Most parameters a graph declares.
pub const MAX_PARAMS: usize = 1024;

/// Most points of one blend space.
pub const MAX_POINTS: usize = sinew_offline::triangulate::MAX_POINTS;

/// Most transitions of one machine.
pub const MAX_TRANSITIONS: usize = 4096;

/// Most conditions of one transition.
pub const MAX_CONDITIONS: usize = 64;

/// Deepest nesting of state machines.
pub const MAX_DEPTH: usize = 8;

/// A graph or drive file that cannot be read, parsed or resolved; each names the file and
/// the JSON path (`states.run.blend_space.points[2].clip`) of what is wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraphFileError {
    /// The file could not be read (missing, not a regular file, too large).
    #[error("reading {}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON of the expected shape.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Json {
        /// The file.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What serde expected there.
        message: String,
    },
    /// A value is out of range or names something the model or graph does not have.
    #[error("{}: {path}: {message}", file.display())]
    Invalid {
        /// The file.
        file: PathBuf,
        /// JSON path of the value.
        path: String,
        /// What was found and what was expected.
        message: String,
    },
    /// Adding an additive layer's delta clip to the rig failed.
    #[error("{}: {path}: {source}", file.display())]
    Rig {
        /// The file.
        file: PathBuf,
        /// JSON path of the clip.
        path: String,
        /// The rig's error.
        #[source]
        source: Box<sinew::RigError>,
    },
    /// The runtime refused the resolved graph.
    #[error("{}: {source}", file.display())]
    Graph {
        /// The file.
        file: PathBuf,
        /// The runtime's error.
        #[source]
        source: GraphError,
    },
}

/// Reads `path` (a regular file of at most [`MAX_GRAPH_BYTES`]) and builds its graph for
/// `model`, adding additive layers' delta clips to `rig`.
pub fn load(path: &Path, model: &Model, rig: &mut Rig) -> Result<Graph, GraphFileError> {
    parse(path, &read(path)?, model, rig)
}

/// Parses graph `bytes` (named `file` in messages) and builds the graph for `model`, adding
/// additive layers' delta clips to `rig`.
pub fn parse(
    file: impl AsRef<Path>,
    bytes: &[u8],
    model: &Model,
    rig: &mut Rig,
) -> Result<Graph, GraphFileError> {
    let file = file.as_ref();
    let spec: json::GraphSpec = from_json(file, bytes)?;
    let parts = resolve::Resolver::new(file, model).resolve(&spec, rig)?;
    Graph::new(parts, rig).map_err(|source| GraphFileError::Graph {
        file: file.to_path_buf(),
        source,
    })
}

fn read(path: &Path) -> Result<Vec<u8>, GraphFileError> {
    crate::file::read_regular(path, MAX_GRAPH_BYTES).map_err(|source| GraphFileError::Io {
        file: path.to_path_buf(),
        source,
    })
}

fn from_json<T: serde::de::DeserializeOwned>(
    file: &Path,
    bytes: &[u8],
) -> Result<T, GraphFileError> {
    serde_json::from_slice(bytes).map_err(|e| {
        let text = e.to_string();
        GraphFileError::Json {
            file: file.to_path_buf(),
            line: e.line(),
            // serde counts from 0 for an error at a value's first character.
            column: e.column().max(1),

            message: text
                .rsplit_once(" at line")
                .map_or(text.clone(), |(m, _)| m.to_string()),
        }
    })
}
