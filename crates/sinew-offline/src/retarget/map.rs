//! Bone maps: which source bone each target bone follows, from names given by the user or
//! from the humanoids recognised in both skeletons.

use super::RetargetError;
use crate::humanoid::{self, Humanoid};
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

    /// The map pairing the bones that fill the same humanoid slot in both skeletons
    /// ([`crate::humanoid::recognise`]: structure, with names as hints), whatever is found
    /// on both sides; empty where either is not recognised as a humanoid.
    pub fn automatic(source: &Model, target: &Model) -> Self {
        match (humanoid::recognise(source), humanoid::recognise(target)) {
            (Ok(s), Ok(t)) => Self::of_humanoids(&s, &t),
            _ => Self::default(),
        }
    }

    /// The map pairing the bones that fill the same slot in humanoids `source` and
    /// `target`, in slot order.
    pub fn of_humanoids(source: &Humanoid, target: &Humanoid) -> Self {
        let pairs = (target.bones.iter())
            .filter_map(|t| Some((t.bone, source.bone(t.slot)?)))
            .collect();
        Self { pairs }
    }

    /// Both skeletons recognised as humanoids and mapped slot to slot, refusing what a
    /// retarget cannot do well: a skeleton that is not a humanoid, or one that lacks a
    /// [`humanoid::REQUIRED`] slot (unless `allow_partial`, where the missing bones keep
    /// their rest pose).
    pub fn humanoid(
        source: &Model,
        target: &Model,
        allow_partial: bool,
    ) -> Result<(Self, Humanoid, Humanoid), RetargetError> {
        let recognise = |m: &Model, side: &'static str| {
            humanoid::recognise(m).map_err(|e| RetargetError::NotHumanoid {
                side,
                reason: e.to_string(),
            })
        };
        let (s, t) = (recognise(source, "source")?, recognise(target, "target")?);
        if !allow_partial {
            for (side, h) in [("source", &s), ("target", &t)] {
                let missing = h.missing();
                if !missing.is_empty() {
                    return Err(RetargetError::Missing {
                        side,
                        slots: missing.iter().map(|m| m.to_string()).collect(),
                    });
                }
            }
        }
        let map = Self::of_humanoids(&s, &t).with_same_paths(source, target);
        if map.pairs.is_empty() {
            return Err(RetargetError::Empty);
        }
        Ok((map, s, t))
    }

    /// `self` with each unmapped target bone paired with the source bone at the same path
    /// of names from the root, where the two skeletons are of one convention (nine in ten
    /// of the target's paths are the source's: a character onto itself, or onto another
    /// of its rig), so that fingers, twist bones and controls follow too.
    pub fn with_same_paths(mut self, source: &Model, target: &Model) -> Self {
        let (ps, pt) = (name_paths(source), name_paths(target));
        let by_path: std::collections::HashMap<&str, usize> = (ps.iter().enumerate())
            .filter(|(_, p)| ps.iter().filter(|q| q == p).count() == 1)
            .map(|(b, p)| (p.as_str(), b))
            .collect();
        let shared = pt
            .iter()
            .filter(|p| by_path.contains_key(p.as_str()))
            .count();
        if pt.is_empty() || shared * 10 < pt.len() * 9 {
            return self;
        }
        for (t, p) in pt.iter().enumerate() {
            if let Some(&s) = by_path.get(p.as_str())
                && self.source_of(t).is_none()
                && !self.pairs.iter().any(|x| x.1 == s)
            {
                self.pairs.push((t, s));
            }
        }
        self
    }

    /// The source bone target bone `t` follows, if mapped.
    pub fn source_of(&self, t: usize) -> Option<usize> {
        self.pairs.iter().find(|p| p.0 == t).map(|p| p.1)
    }
}

/// Each bone's humanoid slot: from [`humanoid::recognise`] where `m` is recognised, else
/// from the bone's name where it is a skin joint (glTF mesh nodes are bones too, often named
/// like the joints they hang from) or the model has no skins.
pub(crate) fn canonical_joints(m: &Model) -> Vec<Option<&'static str>> {
    if let Ok(h) = humanoid::recognise(m) {
        let mut out = vec![None; m.skeleton.len()];
        for b in &h.bones {
            out[b.bone] = Some(b.slot);
        }
        return out;
    }
    let joint = |b: usize| m.skins.is_empty() || m.skins.iter().any(|s| s.joints.contains(&b));
    m.skeleton
        .names
        .iter()
        .enumerate()
        .map(|(b, n)| humanoid::canonical(n).filter(|_| joint(b)))
        .collect()
}

/// Each bone's names from the root down, joined by `/`.
fn name_paths(m: &Model) -> Vec<String> {
    let sk = &m.skeleton;
    let mut out: Vec<String> = Vec::with_capacity(sk.len());
    for b in 0..sk.len() {
        let path = match sk.parents[b] {
            Some(p) if p < b => format!("{}/{}", out[p], sk.names[b]),
            _ => sk.names[b].clone(),
        };
        out.push(path);
    }
    out
}

/// The bone named `name`, preferring a skin joint where several bones have the name.
fn find_joint(m: &Model, name: &str) -> Option<usize> {
    let named = |b: &usize| m.skeleton.names[*b] == name;
    let joint = (0..m.skeleton.len())
        .filter(named)
        .find(|b| m.skins.iter().any(|s| s.joints.contains(b)));
    joint.or_else(|| (0..m.skeleton.len()).find(named))
}
