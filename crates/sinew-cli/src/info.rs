//! `sinew info`: what a model holds.

use std::path::Path;

use anyhow::Result;
use serde_json::{Value, json};
use sinew::Model;
use sinew::compressed::CompressedClip;

use crate::load::model_name;

fn summary(name: &str, m: &Model) -> Value {
    json!({
        "model": name,
        "handedness": format!("{:?}", m.handedness),
        "unit_meters": m.unit_meters,
        "vertices": m.vertex_count(),
        "triangles": m.triangle_count(),
        "bones": m.skeleton.names.iter().zip(&m.skeleton.parents).map(|(n, p)| json!({"name": n, "parent": p})).collect::<Vec<_>>(),
        "skins": m.skins.iter().map(|s| json!({"name": s.name, "joints": s.joints.len()})).collect::<Vec<_>>(),
        "meshes": m.meshes.iter().map(|me| json!({
            "name": me.name, "skin": me.skin, "vertices": me.vertex_count(), "triangles": me.triangle_count(), "vertex_colors": !me.colors.is_empty(),
            "morph_targets": me.morph_targets.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(),
            "morph_weights": me.morph_weights,
            "subsets": me.subsets.iter().map(|s| json!({
                "id": s.id, "vertex_start": s.vertex_start, "vertex_count": s.vertex_count,
                "face_start": s.face_start, "face_count": s.face_count, "material": s.material})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "materials": m.materials.iter().map(|mat| json!({
            "name": mat.name, "diffuse": mat.diffuse.to_array(), "fresnel_r0": mat.fresnel_r0.to_array(),
            "roughness": mat.roughness, "alpha_clip": mat.alpha_clip, "type": mat.kind,
            "diffuse_map": mat.diffuse_map, "normal_map": mat.normal_map})).collect::<Vec<_>>(),
        "clips": m.clips.iter().map(|c| json!({
            "name": c.name, "start": c.start_time(), "end": c.end_time(), "keys": c.key_count(),
            "frame_rate": c.frame_rate,
            "animated_bones": c.tracks.iter().filter(|t| !t.is_empty()).count()})).collect::<Vec<_>>(),
        "images": m.images.iter().map(|i| json!({"name": i.name, "mime": i.mime, "bytes": i.bytes.len()})).collect::<Vec<_>>(),
        "warnings": m.warnings,
        "copyright": m.asset.copyright,
        "extras": m.asset.extras.as_deref().map(|e| serde_json::from_str::<Value>(e).unwrap_or_else(|_| Value::String(e.to_string()))),
    })
}

/// Deepest level drawn with indentation; deeper bones print their depth instead, so the
/// output stays linear in the bone count for any hierarchy.
const MAX_INDENT: usize = 24;

/// The bone tree, depth first, iteratively (a 50,000-bone chain must not overflow the stack).
fn tree(m: &Model, out: &mut String) {
    use std::fmt::Write as _;
    let s = &m.skeleton;
    let children = s.child_lists();
    let mut stack: Vec<(usize, usize)> = (0..s.len())
        .rev()
        .filter(|b| s.parents[*b].is_none())
        .map(|b| (b, 0))
        .collect();
    while let Some((b, depth)) = stack.pop() {
        let indent = "  ".repeat(depth.min(MAX_INDENT));
        let deep = if depth > MAX_INDENT {
            format!("(depth {depth}) ")
        } else {
            String::new()
        };
        let _ = writeln!(out, "  {indent}{deep}{} [{b}]", s.names[b]);
        stack.extend(children[b].iter().rev().map(|c| (*c, depth + 1)));
    }
}

/// The humanoid recognised in `m` as JSON: its bones (slot, name, index, how found), the
/// required slots missing and the notes; or the reason it is not one.
fn humanoid_json(m: &Model) -> Value {
    match sinew_offline::humanoid::recognise(m) {
        Ok(h) => json!({
            "bones": h.bones.iter().map(|b| json!({
                "slot": b.slot, "bone": m.skeleton.names[b.bone], "index": b.bone,
                "found": b.found.as_str(),
            })).collect::<Vec<_>>(),
            "missing": h.missing(),
            "notes": h.notes,
        }),
        Err(e) => json!({"error": e.to_string()}),
    }
}

/// The humanoid section of the text report.
fn humanoid_text(m: &Model) -> String {
    let mut o = String::from("\nhumanoid\n");
    match sinew_offline::humanoid::recognise(m) {
        Ok(h) => {
            for b in &h.bones {
                o.push_str(&format!(
                    "  {:<12} {} [{}] ({})\n",
                    b.slot,
                    m.skeleton.names[b.bone],
                    b.bone,
                    b.found.as_str()
                ));
            }
            let missing = h.missing();
            if !missing.is_empty() {
                o.push_str(&format!("  missing: {}\n", missing.join(", ")));
            }
            for n in &h.notes {
                o.push_str(&format!("  note: {n}\n"));
            }
        }
        Err(e) => o.push_str(&format!("  {e}\n")),
    }
    o
}

/// `sinew info [MODEL] [--json] [--humanoid]`.
pub fn run(path: Option<&Path>, as_json: bool, humanoid: bool, units: Option<f32>) -> Result<()> {
    let crate::load::Loaded {
        model: mut m,
        compressed,
    } = crate::load::load_runtime(path)?;
    if let Some(u) = units {
        let Some(p) = path else {
            anyhow::bail!("--units is for BVH files; the demo is in metres");
        };
        crate::units::apply(&mut m, p, u)?;
    }
    let name = model_name(path);
    // A .snw's clips are compressed: their sizes, frames and animated channels.
    let packed: Vec<serde_json::Value> = compressed
        .iter()
        .flatten()
        .map(|c| {
            serde_json::json!({"clip": c.name, "bytes": c.byte_len(), "frames": c.frame_count(),
                "animated_channels": c.animated_count()})
        })
        .collect();
    if as_json {
        let mut v = summary(&name, &m);
        if compressed.is_some() {
            v["compressed"] = serde_json::Value::Array(packed);
        }
        if humanoid {
            v["humanoid"] = humanoid_json(&m);
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    print!("{}", text(&name, &m, compressed.as_deref()));
    if humanoid {
        print!("{}", humanoid_text(&m));
    }
    Ok(())
}

/// The text report: counts, the bone tree, clips, compressed clips, materials, meshes and
/// warnings.
fn text(name: &str, m: &Model, compressed: Option<&[CompressedClip]>) -> String {
    let mut o = String::new();
    o.push_str(&format!("model      {name} ({:?}-handed)\n", m.handedness));
    o.push_str(&format!("vertices   {}\ntriangles  {}\nbones      {}\nskins      {}\nclips      {}\nmaterials  {}\n", m.vertex_count(), m.triangle_count(), m.skeleton.len(), m.skins.len(), m.clips.len(), m.materials.len()));
    if let Some(u) = m.unit_meters {
        o.push_str(&format!("unit       {u} m\n"));
    }
    if let Some(c) = &m.asset.copyright {
        o.push_str(&format!("copyright  {c}\n"));
    }
    o.push_str("\nbone tree\n");
    tree(m, &mut o);
    clips_text(m, compressed, &mut o);
    materials_text(m, &mut o);
    for (mi, mesh) in m.meshes.iter().enumerate() {
        mesh_text(mi, mesh, &mut o);
    }
    if !m.warnings.is_empty() {
        o.push_str("\nwarnings\n");
        for w in &m.warnings {
            o.push_str(&format!("  {w}\n"));
        }
    }
    o
}

/// Each clip's range and keys; a `.snw`'s compressed clips with their sizes.
fn clips_text(m: &Model, compressed: Option<&[CompressedClip]>, o: &mut String) {
    o.push_str("\nclips\n");
    for (i, c) in m.clips.iter().enumerate() {
        let rate = c.frame_rate.map_or(String::new(), |r| format!("  {r} fps"));
        o.push_str(&format!(
            "  [{i}] {:<16} {:>8.4} .. {:<8.4} s  {} keys{rate}\n",
            c.name,
            c.start_time(),
            c.end_time(),
            c.key_count()
        ));
    }
    if let Some(clips) = compressed {
        let total: usize = clips.iter().map(|c| c.byte_len()).sum();
        o.push_str(&format!(
            "\ncompressed clips ({total} bytes; keys above are the kept ones)\n"
        ));
        for (i, c) in clips.iter().enumerate() {
            o.push_str(&format!(
                "  [{i}] {:<16} {:>8} bytes  {} frames  {} animated channels\n",
                c.name,
                c.byte_len(),
                c.frame_count(),
                c.animated_count()
            ));
        }
    }
}

/// Each material's colour, roughness and maps.
fn materials_text(m: &Model, o: &mut String) {
    o.push_str("\nmaterials\n");
    for (i, mat) in m.materials.iter().enumerate() {
        let d = mat.diffuse;
        o.push_str(&format!(
            "  [{i}] {:<16} diffuse ({:.3} {:.3} {:.3}) roughness {:.2} maps: {} / {}\n",
            mat.name,
            d.x,
            d.y,
            d.z,
            mat.roughness,
            mat.diffuse_map.as_deref().unwrap_or("-"),
            mat.normal_map.as_deref().unwrap_or("-")
        ));
    }
}

/// One mesh's counts, subsets and morph targets.
fn mesh_text(mi: usize, mesh: &sinew::Mesh, o: &mut String) {
    o.push_str(&format!(
        "\nmesh [{mi}] {} ({} vertices, {} triangles) subsets\n",
        mesh.name,
        mesh.vertex_count(),
        mesh.triangle_count()
    ));
    for s in &mesh.subsets {
        o.push_str(&format!(
            "  id {:<3} vertices {:>6} +{:<6} faces {:>6} +{:<6} material {}\n",
            s.id, s.vertex_start, s.vertex_count, s.face_start, s.face_count, s.material
        ));
    }
    if !mesh.morph_targets.is_empty() {
        let names: Vec<String> = (mesh.morph_targets.iter().enumerate())
            .map(|(i, t)| {
                let w = mesh.morph_weights.get(i).copied().unwrap_or(0.0);
                let n = if t.name.is_empty() {
                    format!("target{i}")
                } else {
                    t.name.clone()
                };
                format!("{n}={w}")
            })
            .collect();
        o.push_str(&format!(
            "  morph targets ({}): {}\n",
            names.len(),
            names.join(", ")
        ));
    }
}
