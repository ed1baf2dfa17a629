//! The benchmark's report: every figure as one JSON object (the field names are the
//! interface scripts read), or as text.

use serde_json::{Value, json};

use super::baseline::Baselines;
use super::cpu_name;
use super::crowd::CrowdFigures;
use super::graph::GraphFigures;
use super::pose::PoseFigures;
use super::skinning::SkinningFigures;
use crate::bench_snw::Figures as SnwFigures;

/// Every figure of one run.
pub(crate) struct Figures {
    /// The model's name as given.
    pub model: String,
    /// Its bones.
    pub bones: usize,
    /// Vertices moved by their nodes, not skinned.
    pub rigid_vertices: usize,
    /// Characters in the crowd.
    pub instances: usize,
    /// The load, ns.
    pub load_ns: f64,
    /// For an FBX: sinew's load and ufbx's parse alone, from memory, ns.
    pub fbx: Option<(f64, f64)>,
    /// Pose figures.
    pub pose: PoseFigures,
    /// Skinning figures.
    pub skinning: SkinningFigures,
    /// The baselines.
    pub baseline: Baselines,
    /// The crowd.
    pub crowd: CrowdFigures,
    /// The animation graph.
    pub graph: GraphFigures,
    /// Compression and the `.snw` file.
    pub snw: SnwFigures,
}

/// The figures as the JSON object `sinew bench --json` prints.
pub(crate) fn json(f: &Figures) -> Value {
    let (p, s, b, snw) = (&f.pose, &f.skinning, &f.baseline, &f.snw);
    let n = s.vertices;
    let ratio = |a: Option<f64>, b: f64| a.map(|a| a / b);
    json!({
        "model": f.model,
        "cpu": cpu_name(),
        "bones": f.bones,
        "vertices": n,
        "skinned_meshes": s.meshes,
        "rigid_vertices": f.rigid_vertices,
        "deform_mesh_vertices": s.deform_vertices,
        "instances": f.instances,
        "threads": s.threads,
        "load_ns": f.load_ns,
        "fbx_load_ns": f.fbx.map(|x| x.0),
        "fbx_ufbx_parse_ns": f.fbx.map(|x| x.1),
        "fbx_load_over_parse": f.fbx.map(|x| x.0 / x.1),
        "pose_ns": p.pose_ns,
        "pose_sample_ns": p.sample_ns,
        "pose_to_root_ns": p.to_root_ns,
        "pose_palette_ns": p.palette_ns,
        "blend2_ns": p.blend2_ns,
        "blend2_over_pose": p.blend2_ns / p.pose_ns,
        "ik_ns": p.ik_ns,
        "graph_clip_ns": f.graph.clip.ns,
        "graph_clip_over_pose": f.graph.clip.over_pose,
        "graph_cross_fade_ns": f.graph.cross_fade.ns,
        "graph_cross_fade_over_pose": f.graph.cross_fade.over_pose,
        "graph_inertialize_ns": f.graph.inertialize.ns,
        "graph_inertialize_over_pose": f.graph.inertialize.over_pose,
        "graph_space_ns": f.graph.space.map(|x| x.ns),
        "graph_space_over_pose": f.graph.space.map(|x| x.over_pose),
        "graph_eval_ns": f.graph.eval_ns,
        "skin_positions_ns": s.positions_ns,
        "deform_lbs_ns": s.lbs_ns,
        "deform_dq_ns": s.dq_ns,
        "deform_dq_over_lbs": s.dq_ns / s.lbs_ns,
        "deform_morph_targets": s.morph_targets,
        "deform_morph_lbs_ns": s.morph_ns,
        "deform_morph_over_lbs": s.morph_ns / s.lbs_ns,
        "skin_full_ns": s.full_ns,
        "skin_full_threads_ns": s.full_threads_ns,
        "crowd_ns": f.crowd.parallel_ns,
        "crowd_serial_ns": f.crowd.serial_ns,
        "memcpy_ns": b.memcpy_ns,
        "memcpy_bytes": b.memcpy_bytes,
        "book_pose_ns": b.book_pose_ns,
        "book_skin_full_ns": b.book_skin_full_ns,
        "skin_positions_ns_per_vertex": s.positions_ns / n as f64,
        "skin_full_ns_per_vertex": s.full_ns / n as f64,
        "skin_full_over_memcpy": s.full_ns / b.memcpy_ns,
        "pose_speedup_over_book": ratio(b.book_pose_ns, p.pose_ns),
        "skin_speedup_over_book": ratio(b.book_skin_full_ns, s.full_ns),
        "influence_groups": s.group_ends,
        "raw_bytes": snw.raw_bytes,
        "compressed_bytes": snw.compressed_bytes,
        "compression_ratio": snw.raw_bytes as f64 / snw.compressed_bytes.max(1) as f64,
        "compress_s": snw.compress_s,
        "raw_sample_ns": snw.raw_sample_ns,
        "compressed_sample_ns": snw.compressed_sample_ns,
        "compressed_backward_ns": snw.compressed_backward_ns,
        "compressed_random_ns": snw.compressed_random_ns,
        "compressed_over_raw_sample": snw.compressed_sample_ns / snw.raw_sample_ns,
        "snw_bytes": snw.snw_bytes,
        "snw_load_ns": snw.snw_load_ns,
        "snw_load_over_load": snw.snw_load_ns / f.load_ns,
    })
}

fn us(x: f64) -> String {
    format!("{:.2} µs", x / 1000.0)
}

fn opt(x: Option<f64>) -> String {
    x.map_or("n/a (not M3D-shaped)".to_string(), us)
}

fn times(x: Option<f64>) -> String {
    x.map_or(String::new(), |r| format!("  ({r:.1}x)"))
}

/// The figures as text: the pose part, then skinning, the crowd and compression.
pub(crate) fn text(f: &Figures) {
    let (p, s, b) = (&f.pose, &f.skinning, &f.baseline);
    let ratio = |a: Option<f64>, b: f64| a.map(|a| a / b);
    println!(
        "sinew bench: {} on {} ({} threads)",
        f.model,
        cpu_name(),
        s.threads
    );
    println!(
        "  bones {}, vertices {} skinned in {} meshes (and {} rigid, moved by their nodes); the largest ({} vertices) has influence groups (1/2/3/4/8) ending at {:?}",
        f.bones, s.vertices, s.meshes, f.rigid_vertices, s.deform_vertices, s.group_ends
    );
    println!("  load                      {}", us(f.load_ns));
    if let Some((load, parse)) = f.fbx {
        println!(
            "  FBX from memory: load {}, ufbx's parse alone {} ({:.2}x)",
            us(load),
            us(parse),
            load / parse
        );
    }
    println!(
        "  pose (sample+root+palette) {}   book port {}{}",
        us(p.pose_ns),
        opt(b.book_pose_ns),
        times(ratio(b.book_pose_ns, p.pose_ns))
    );
    println!(
        "    sample {} + to-root {} + palette {}",
        us(p.sample_ns),
        us(p.to_root_ns),
        us(p.palette_ns)
    );
    println!(
        "  two layers + additive pose {}   ({:.2}x the pose)",
        us(p.blend2_ns),
        p.blend2_ns / p.pose_ns
    );
    match p.ik_ns {
        Some(ns) => println!("  IK two-bone + aim          {}", us(ns)),
        None => println!("  IK two-bone + aim          n/a (no chain of three bones)"),
    }
    let g = &f.graph;
    println!(
        "  graph (ratios to the pose measured beside each): one clip {} ({:.2}x), cross-fade {} ({:.2}x), inertialized {} ({:.2}x), 2D space + fade {}, evaluation alone {:.0} ns",
        us(g.clip.ns),
        g.clip.over_pose,
        us(g.cross_fade.ns),
        g.cross_fade.over_pose,
        us(g.inertialize.ns),
        g.inertialize.over_pose,
        g.space
            .map_or("n/a (fewer than 3 clips)".into(), |x| format!(
                "{} ({:.2}x)",
                us(x.ns),
                x.over_pose
            )),
        g.eval_ns
    );

    text_skinning(f);
}

/// The skinning, crowd and compression lines of [`text`].
fn text_skinning(f: &Figures) {
    let (s, b, snw) = (&f.skinning, &f.baseline, &f.snw);
    let (n, threads) = (s.vertices as f64, s.threads);
    let ratio = |a: Option<f64>, b: f64| a.map(|a| a / b);
    println!(
        "  skin positions             {}   {:.2} ns/vertex",
        us(s.positions_ns),
        s.positions_ns / n
    );
    println!(
        "  skin full (p+n+t)          {}   {:.2} ns/vertex, {:.2}x the memcpy of its {} bytes ({})",
        us(s.full_ns),
        s.full_ns / n,
        s.full_ns / b.memcpy_ns,
        b.memcpy_bytes,
        us(b.memcpy_ns)
    );
    println!(
        "  skin full, {threads} threads       {}",
        us(s.full_threads_ns)
    );
    println!(
        "  deform (largest mesh, its order): LBS {}, dual quaternion {} ({:.2}x), LBS + {} morph targets {} ({:.2}x)",
        us(s.lbs_ns),
        us(s.dq_ns),
        s.dq_ns / s.lbs_ns,
        s.morph_targets,
        us(s.morph_ns),
        s.morph_ns / s.lbs_ns
    );
    println!(
        "  book port skin full        {}{}",
        opt(b.book_skin_full_ns),
        times(ratio(b.book_skin_full_ns, s.full_ns))
    );
    println!(
        "  crowd of {}, one frame    {} on {threads} threads, {} on one",
        f.instances,
        us(f.crowd.parallel_ns),
        us(f.crowd.serial_ns)
    );
    println!(
        "  compression (all clips)    {} -> {} bytes ({:.1}:1) in {:.3} s",
        snw.raw_bytes,
        snw.compressed_bytes,
        snw.raw_bytes as f64 / snw.compressed_bytes.max(1) as f64,
        snw.compress_s
    );
    println!(
        "  sample clip 0: raw {}, compressed {} ({:.2}x); backward {}, random {}",
        us(snw.raw_sample_ns),
        us(snw.compressed_sample_ns),
        snw.compressed_sample_ns / snw.raw_sample_ns,
        us(snw.compressed_backward_ns),
        us(snw.compressed_random_ns)
    );
    println!(
        "  .snw load ({} bytes)       {}  ({:.3}x the load above)",
        snw.snw_bytes,
        us(snw.snw_load_ns),
        snw.snw_load_ns / f.load_ns
    );
}
