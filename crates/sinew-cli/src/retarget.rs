//! `sinew retarget SOURCE TARGET OUT [--clip C] [--map MAP.json] [--allow-partial]` and
//! `sinew retarget --print-map SOURCE TARGET`: the source's clips put onto the target model
//! and written with it, through the humanoids recognised in both (or a given map).

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use serde_json::{Value, json};
use sinew::Model;
use sinew_offline::humanoid::{self, Humanoid};
use sinew_offline::retarget::{
    BoneMap, Options, RetargetError, Retargeted, RootScale, retarget_with,
};

use crate::load::{load, model_name, save};

/// What `sinew retarget` was asked for.
pub struct Args<'a> {
    pub source: &'a Path,
    pub target: &'a Path,
    pub output: Option<&'a Path>,
    pub clip: Option<&'a str>,
    pub map: Option<&'a Path>,
    pub print_map: bool,
    pub allow_partial: bool,
    pub source_rest_frame: Option<u32>,
    /// No root motion across the floor.
    pub in_place: bool,
    /// The root motion's scale instead of the leg-length ratio.
    pub root_scale: Option<f32>,
    /// `None`: pinned unless the target's skeleton is the source's.
    pub foot_lock: Option<bool>,
    /// Where to write the JSON report.
    pub report: Option<&'a Path>,
    /// Metres per unit of a BVH source or target.
    pub units: Option<f32>,
    pub force: bool,
}

/// `sinew retarget`.
pub fn run(a: &Args) -> Result<()> {
    if let Some(out) = a.output.filter(|_| !a.print_map) {
        crate::load::check_output(out, true, a.force)?;
    }
    if let Some(r) = a.report {
        crate::load::check_output(r, false, true)?;
    }
    let mut source = load(Some(a.source))?;
    let mut target = load(Some(a.target))?;
    if let Some(u) = a.units {
        let bvh = |p: &Path| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
        if !bvh(a.source) && !bvh(a.target) {
            bail!(
                "--units is for BVH files, which carry no unit; neither the source nor the target is one"
            );
        }
        for (m, p) in [(&mut source, a.source), (&mut target, a.target)] {
            if bvh(p) {
                crate::units::apply(m, p, u)?;
            }
        }
    }
    let source = reference_pose(source, a)?;
    if source.clips.is_empty() && !a.print_map {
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
    let (map, found) = match a.map {
        Some(p) => (given_map(p, &source, &target)?, Found::Given),
        None => {
            let (map, hs, ht) =
                BoneMap::humanoid(&source, &target, a.allow_partial).map_err(|e| refusal(e, a))?;
            for (side, h) in [("source", &hs), ("target", &ht)] {
                let missing = h.missing();
                if !missing.is_empty() {
                    eprintln!(
                        "warning: the {side} has no {}: the target's bones there keep their rest pose (--allow-partial)",
                        missing.join(", ")
                    );
                }
            }
            (map, Found::Recognised(Box::new((hs, ht))))
        }
    };
    if a.print_map {
        println!(
            "{}",
            serde_json::to_string_pretty(&map_json(&map, &found, &source, &target))?
        );
        return Ok(());
    }
    let Some(output) = a.output else {
        bail!("give the output file (or --print-map)");
    };
    eprintln!("bone map (target <- source):");
    for (t, s) in &map.pairs {
        eprintln!(
            "  {} <- {}",
            target.skeleton.names[*t], source.skeleton.names[*s]
        );
    }
    let options = Options {
        root: a.root_scale.map(|f| RootScale {
            horizontal: f,
            vertical: f,
        }),
        in_place: a.in_place,
        foot_lock: a.foot_lock,
    };
    let mut done = Vec::new();
    for &c in &clips {
        let r = retarget_with(&source, &target, c, &map, &options).map_err(|e| anyhow!("{e}"))?;
        let most = |f: fn(&sinew_offline::retarget::Slide) -> f32| {
            r.slides.iter().map(f).fold(0.0f32, f32::max)
        };
        eprintln!(
            "clip '{}': {} foot contacts{}",
            r.clip.name,
            r.contacts.len(),
            if r.foot_lock {
                format!(
                    ", the feet pinned through them (sliding at most {:.4} before, {:.4} after, target units)",
                    most(|s| s.before),
                    most(|s| s.after)
                )
            } else {
                String::new()
            }
        );
        done.push(r);
    }
    if let Some(path) = a.report {
        let v = report_json(a, &map, &source, &target, &done);
        let text = serde_json::to_string_pretty(&v)? + "\n";
        sinew_formats::file::write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    target.clips = done.into_iter().map(|r| r.clip).collect();
    let w = save(&target, output)?;
    eprintln!(
        "wrote {} ({} clips retargeted from {} onto {}; {} vertices, {} bones)",
        output.display(),
        w.clips,
        model_name(Some(a.source)),
        model_name(Some(a.target)),
        w.vertices,
        w.bones
    );
    Ok(())
}

/// What `--report` writes: the files, their units, the map and, per clip, the root
/// scale, whether the feet were pinned, and each foot contact (times, keys, and how far
/// the target's foot slid across the floor before and after pinning, target units).
fn report_json(
    a: &Args,
    map: &BoneMap,
    source: &Model,
    target: &Model,
    done: &[Retargeted],
) -> Value {
    let clips: Vec<Value> = (done.iter())
        .map(|r| {
            let contacts: Vec<Value> = (r.contacts.iter().enumerate())
                .map(|(k, c)| {
                    let mut v = json!({
                        "foot": if c.foot == 0 { "left" } else { "right" },
                        "start": c.start,
                        "end": c.end,
                        "first_key": c.first,
                        "last_key": c.last,
                    });
                    if let Some(s) = r.slides.get(k) {
                        v["slide_before"] = json!(s.before);
                        v["slide_after"] = json!(s.after);
                    }
                    v
                })
                .collect();
            json!({
                "name": r.clip.name,
                "root_scale": {"horizontal": r.root.horizontal, "vertical": r.root.vertical},
                "foot_lock": r.foot_lock,
                "contacts": contacts,
            })
        })
        .collect();
    let pairs: Vec<Value> = (map.pairs.iter())
        .map(|&(t, s)| json!({"target": target.skeleton.names[t], "source": source.skeleton.names[s]}))
        .collect();
    json!({
        "source": a.source.display().to_string(),
        "target": a.target.display().to_string(),
        "unit_meters": {"source": source.unit_meters, "target": target.unit_meters},
        "map": pairs,
        "clips": clips,
    })
}

/// The source with the rest pose retargeting measures from: frame `--source-rest-frame N`
/// of its first clip, or that clip's first frame where the file's rest pose is not a pose
/// (every bone pointing one way); else its own.
fn reference_pose(source: Model, a: &Args) -> Result<Model> {
    let name = model_name(Some(a.source));
    let frame = match a.source_rest_frame {
        Some(n) => Some(n),
        None if humanoid::rest_is_degenerate(&source) && !source.clips.is_empty() => {
            eprintln!(
                "note: {name}: the rest pose has every bone pointing one way: frame 0 of its first clip is taken as the rest (--source-rest-frame N to choose)"
            );
            Some(0)
        }
        None => None,
    };
    let Some(n) = frame else {
        return Ok(source);
    };
    let Some(clip) = source.clips.first() else {
        bail!("{name} has no clip to take frame {n} from");
    };
    let rate = clip.frame_rate.unwrap_or(30.0);
    let time = clip.start_time() + n as f32 / rate;
    if time > clip.end_time() + 0.5 / rate {
        bail!(
            "--source-rest-frame {n}: {name}'s first clip has frames 0 to {}",
            ((clip.end_time() - clip.start_time()) * rate).round()
        );
    }
    Ok(sinew_offline::retarget::rest_at(&source, 0, time)?)
}

/// How the map in use was made.
enum Found {
    /// Read from `--map`.
    Given,
    /// From the humanoids of the source and the target.
    Recognised(Box<(Humanoid, Humanoid)>),
}

/// A refused automatic map as the user sees it: which file, what is wrong and what to do.
fn refusal(e: RetargetError, a: &Args) -> anyhow::Error {
    let file = |side: &str| model_name(Some(if side == "source" { a.source } else { a.target }));
    let how = format!(
        "write the map with `sinew retarget --print-map {} {} > map.json`, edit it and pass `--map map.json`",
        a.source.display(),
        a.target.display()
    );
    match e {
        RetargetError::NotHumanoid { side, reason } => {
            anyhow!("the {side} {} is {reason}; {how}", file(side))
        }
        RetargetError::Missing { side, slots } => anyhow!(
            "the {side} {} has no humanoid {} (found neither by its shape nor by name); {how}, or pass --allow-partial to write the rest",
            file(side),
            slots.join(", ")
        ),
        e => anyhow!("{e}; {how}"),
    }
}

/// The map as `--print-map` writes it: `{"target bone": {"source": "source bone", "slot":
/// ..., "found": {"target": ..., "source": ...}}}` in slot order, read back by `--map`.
fn map_json(map: &BoneMap, found: &Found, source: &Model, target: &Model) -> Value {
    let mut out = serde_json::Map::new();
    for &(t, s) in &map.pairs {
        let entry = match found {
            Found::Given => json!({"source": source.skeleton.names[s], "found": "given"}),
            Found::Recognised(h) => {
                let (hs, ht) = (&h.0, &h.1);
                let how = |h: &Humanoid, b: usize| {
                    h.bones
                        .iter()
                        .find(|x| x.bone == b)
                        .map_or("given", |x| x.found.as_str())
                };
                json!({
                    "source": source.skeleton.names[s],
                    "slot": ht.slot_of(t),
                    "found": {"target": how(ht, t), "source": how(hs, s)},
                })
            }
        };
        out.insert(target.skeleton.names[t].clone(), entry);
    }
    Value::Object(out)
}

/// The map read from `path`: `{"target bone": "source bone"}`, or the objects `--print-map`
/// writes (`{"target bone": {"source": "source bone", ...}}`).
fn given_map(path: &Path, source: &Model, target: &Model) -> Result<BoneMap> {
    let text = crate::load::read_text(path)?;
    let MapPairs(json) = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: expected {{\"target bone\": \"source bone\", …}}, each target bone once",
            path.display()
        )
    })?;
    let mut names = Vec::new();
    for (t, v) in json {
        let s = match &v {
            Value::String(s) => s.as_str(),
            Value::Object(o) => o.get("source").and_then(Value::as_str).ok_or_else(|| {
                anyhow!(
                    "{}: \"{t}\": expected \"source\": the source bone's name",
                    path.display()
                )
            })?,
            _ => bail!(
                "{}: \"{t}\": expected the source bone's name as a string",
                path.display()
            ),
        };
        names.push((t, s.to_string()));
    }
    BoneMap::from_names(source, target, &names).map_err(|e| anyhow!("{}: {e}", path.display()))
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
