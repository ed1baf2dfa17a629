//! Bone maps: which source bone each target bone follows, from names given by the user or
//! from the humanoid name table.

use super::RetargetError;
use sinew::model::Model;

/// A bone map: `(target bone, source bone)` index pairs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoneMap {
    /// Target bone index and the source bone index it follows.
    pub pairs: Vec<(usize, usize)>,
}

impl BoneMap {
    /// The map from `{target name: source name}` pairs, checked against both skeletons (a
    /// name that several bones share means the one that is a skin joint, as glTF mesh nodes
    /// are often named like their joints).
    pub fn from_names(
        source: &Model,
        target: &Model,
        names: &[(String, String)],
    ) -> Result<Self, RetargetError> {
        let mut pairs = Vec::new();
        for (t, s) in names {
            let ti = find_joint(target, t).ok_or_else(|| RetargetError::NoBone {
                side: "target",
                name: t.clone(),
            })?;
            let si = find_joint(source, s).ok_or_else(|| RetargetError::NoBone {
                side: "source",
                name: s.clone(),
            })?;
            pairs.push((ti, si));
        }
        Ok(Self { pairs })
    }

    /// The map pairing bones whose names are the same after [`crate::humanoid::canonical`]
    /// (a built-in table of humanoid naming schemes).
    pub fn automatic(source: &Model, target: &Model) -> Self {
        let (cs, ct) = (canonical_joints(source), canonical_joints(target));
        let mut pairs = Vec::new();
        for (ti, c) in ct.iter().enumerate() {
            let Some(c) = c else { continue };
            if let Some(si) = cs.iter().position(|x| x.as_ref() == Some(c)) {
                pairs.push((ti, si));
            }
        }
        Self { pairs }
    }

    /// The source bone target bone `t` follows, if mapped.
    pub fn source_of(&self, t: usize) -> Option<usize> {
        self.pairs.iter().find(|p| p.0 == t).map(|p| p.1)
    }
}

/// Each bone's canonical humanoid name, where it is a skin joint (glTF mesh nodes are bones
/// too, often named like the joints they hang from) or the model has no skins.
pub(crate) fn canonical_joints(m: &Model) -> Vec<Option<&'static str>> {
    let joint = |b: usize| m.skins.is_empty() || m.skins.iter().any(|s| s.joints.contains(&b));
    m.skeleton
        .names
        .iter()
        .enumerate()
        .map(|(b, n)| crate::humanoid::canonical(n).filter(|_| joint(b)))
        .collect()
}

/// The bone named `name`, preferring a skin joint where several bones have the name.
fn find_joint(m: &Model, name: &str) -> Option<usize> {
    let named = |b: &usize| m.skeleton.names[*b] == name;
    let joint = (0..m.skeleton.len())
        .filter(named)
        .find(|b| m.skins.iter().any(|s| s.joints.contains(b)));
    joint.or_else(|| (0..m.skeleton.len()).find(named))
}
