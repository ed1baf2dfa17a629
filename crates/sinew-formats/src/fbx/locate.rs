//! Where in the scene a failure that ufbx does not locate lies: ufbx says only "Failed to
//! load" when a mesh's polygon indices or layers are broken, so the file is parsed again
//! without geometry; if that loads, the fault is in the geometry of its meshes, named by
//! node path.

use super::scene::load_options;
use super::{FbxError, FbxErrorKind, FbxOptions};

/// Most meshes named in one message.
const MAX_NAMED: usize = 8;

/// The located error for a file ufbx refused without saying where (`message` is ufbx's);
/// `None` when the fault is not in the geometry or the file has no mesh.
pub(super) fn in_geometry(
    name: &str,
    bytes: &[u8],
    options: &FbxOptions,
    message: &str,
) -> Option<FbxError> {
    let mut opts = load_options(bytes, options);
    opts.ignore_geometry = true;
    let scene = ufbx::load_memory(bytes, opts).ok()?;
    let places: Vec<String> = (scene.meshes.iter())
        .map(|m| match m.element.instances.first() {
            Some(node) => node_path(node),
            None => format!("mesh '{}'", m.element.name),
        })
        .collect();
    let (place, what) = match places.as_slice() {
        [] => return None,
        [one] => (
            one.clone(),
            format!("{message}: the mesh's geometry (polygon indices or layers) is broken"),
        ),
        many => {
            let named: Vec<&str> = many.iter().take(MAX_NAMED).map(String::as_str).collect();
            let more = many.len().saturating_sub(MAX_NAMED);
            let more = if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            };
            (
                String::new(),
                format!(
                    "{message}: the geometry (polygon indices or layers) of one of the meshes {}{more} is broken",
                    named.join(", ")
                ),
            )
        }
    };
    Some(FbxError::of(name, place, FbxErrorKind::Parse(what)))
}

/// The names of `node` and its ancestors, the scene's root first (`RootNode` where it has
/// no name).
fn node_path(node: &ufbx::Node) -> String {
    let mut names = vec![node.element.name.to_string()];
    let mut at = node.parent.as_ref();
    while let Some(p) = at {
        // ufbx refuses files deeper than the node limit; this bounds the walk all the same.
        if names.len() > super::MAX_FBX_NODES {
            break;
        }
        names.push(if p.is_root && p.element.name.is_empty() {
            "RootNode".to_string()
        } else {
            p.element.name.to_string()
        });
        at = p.parent.as_ref();
    }
    names.reverse();
    names.join("/")
}
