//! `sinew retarget SOURCE TARGET OUT [--clip C] [--map MAP.json]`: the source's clips put
//! onto the target model and written with it.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use sinew_offline::retarget::{BoneMap, retarget};

use crate::load::{load, model_name, save};

/// What `sinew retarget` was asked for.
pub struct Args<'a> {
    pub source: &'a Path,
    pub target: &'a Path,
    pub output: &'a Path,
    pub clip: Option<&'a str>,
    pub map: Option<&'a Path>,
    pub force: bool,
}

/// `sinew retarget`.
pub fn run(a: &Args) -> Result<()> {
    crate::load::check_output(a.output, true, a.force)?;
    let source = load(Some(a.source))?;
    let mut target = load(Some(a.target))?;
    if source.clips.is_empty() {
        bail!("{} has no clip to retarget", model_name(Some(a.source)));
    }
    let clips: Vec<usize> = match a.clip {
        Some(c) => vec![source.find_clip(c).ok_or_else(|| {
            let names: Vec<_> = source.clips.iter().map(|c| c.name.as_str()).collect();
            anyhow!(
                "no clip '{c}' in {} (clips: {})",
                model_name(Some(a.source)),
                names.join(", ")
            )
        })?],
        None => (0..source.clips.len()).collect(),
    };
    let map = match a.map {
        Some(p) => {
            let text = crate::load::read_text(p)?;
            let MapPairs(json) = serde_json::from_str(&text).with_context(|| {
                format!(
                    "{}: expected {{\"target bone\": \"source bone\", …}}, each target bone once",
                    p.display()
                )
            })?;
            let mut names = Vec::new();
            for (t, s) in json {
                let s = s.as_str().ok_or_else(|| {
                    anyhow!(
                        "{}: \"{t}\": expected the source bone's name as a string",
                        p.display()
                    )
                })?;
                names.push((t, s.to_string()));
            }
            BoneMap::from_names(&source, &target, &names)
                .map_err(|e| anyhow!("{}: {e}", p.display()))?
        }
        None => {
            let map = BoneMap::automatic(&source, &target);
            let canon = |m: &sinew::Model| -> Vec<&'static str> {
                m.skeleton
                    .names
                    .iter()
                    .filter_map(|n| sinew_offline::humanoid::canonical(n))
                    .collect()
            };
            let (ct, cs) = (canon(&target), canon(&source));
            let missing: Vec<&str> = ct.iter().filter(|c| !cs.contains(c)).copied().collect();
            if map.pairs.is_empty() || !ct.contains(&"hips") || !cs.contains(&"hips") {
                bail!(
                    "could not map the skeletons by their names: the target has humanoid bones [{}], the source [{}]; pass --map MAP.json ({{\"target bone\": \"source bone\"}})",
                    ct.join(", "),
                    cs.join(", ")
                );
            }
            if !missing.is_empty() {
                eprintln!(
                    "note: no source bone for the target's {}: they keep their rest pose",
                    missing.join(", ")
                );
            }
            map
        }
    };
    eprintln!("bone map (target <- source):");
    for (t, s) in &map.pairs {
        eprintln!(
            "  {} <- {}",
            target.skeleton.names[*t], source.skeleton.names[*s]
        );
    }
    let mut out = Vec::new();
    for &c in &clips {
        out.push(retarget(&source, &target, c, &map, None).map_err(|e| anyhow!("{e}"))?);
    }
    target.clips = out;
    let w = save(&target, a.output)?;
    eprintln!(
        "wrote {} ({} clips retargeted from {} onto {}; {} vertices, {} bones)",
        a.output.display(),
        w.clips,
        model_name(Some(a.source)),
        model_name(Some(a.target)),
        w.vertices,
        w.bones
    );
    Ok(())
}

/// A bone map's JSON object as its pairs in file order; a key given twice is an error at its
/// place (a plain map would keep the last silently).
struct MapPairs(Vec<(String, serde_json::Value)>);

impl<'de> serde::Deserialize<'de> for MapPairs {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Pairs;
        impl<'de> serde::de::Visitor<'de> for Pairs {
            type Value = MapPairs;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of target bone names to source bone names")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<MapPairs, A::Error> {
                let mut pairs: Vec<(String, serde_json::Value)> = Vec::new();
                let mut seen = std::collections::HashSet::new();
                while let Some(k) = map.next_key::<String>()? {
                    if !seen.insert(k.clone()) {
                        return Err(serde::de::Error::custom(format!(
                            "target bone \"{k}\" is mapped twice"
                        )));
                    }
                    pairs.push((k, map.next_value()?));
                }

                Ok(MapPairs(pairs))
            }
        }
        d.deserialize_map(Pairs)
    }
}
