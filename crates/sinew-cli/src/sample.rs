//! `sinew sample`: matrices and skinned vertices at given times, as stable JSON.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use serde::Serialize;
use sinew::Frame;

use crate::load::{load, model_name};

#[derive(Serialize)]
struct Output<'a> {
    model: String,
    clip: Option<&'a str>,
    frames: Vec<FrameOut<'a>>,
}

#[derive(Serialize)]
struct FrameOut<'a> {
    time: f32,
    bones: Vec<BoneOut<'a>>,
    skins: Vec<SkinOut<'a>>,
    meshes: Vec<MeshOut<'a>>,
}

#[derive(Serialize)]
struct BoneOut<'a> {
    name: &'a str,
    parent: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    node: Option<usize>,
    model: [f32; 16],
}

#[derive(Serialize)]
struct SkinOut<'a> {
    name: &'a str,
    matrices: Vec<[f32; 16]>,
}

#[derive(Serialize)]
struct MeshOut<'a> {
    name: &'a str,
    skin: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    node: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mesh: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    primitive: Option<usize>,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    tangents: Vec<[f32; 4]>,
}

/// `sinew sample [MODEL] [--clip C] --time T...`.
pub fn run(path: Option<&Path>, clip: Option<&str>, times: &[f32]) -> Result<()> {
    let model = load(path)?;
    let clip_index = match clip {
        None => None,
        Some(c) => Some(model.find_clip(c).ok_or_else(|| {
            let names: Vec<_> = model.clips.iter().map(|c| c.name.as_str()).collect();
            anyhow!(
                "no clip '{c}' in {} (clips: {})",
                model_name(path),
                names.join(", ")
            )
        })?),
    };
    let mut frame = Frame::new(&model);
    let frame_rig = sinew::Rig::new(&model);
    let mut frames = Vec::with_capacity(times.len());
    for &t in times {
        frame
            .evaluate(&model, &frame_rig, clip_index, t, true)
            .context("evaluating the pose")?;
        let s = &model.skeleton;
        frames.push(FrameOut {
            time: t,
            bones: (0..s.len())
                .map(|b| BoneOut {
                    name: &s.names[b],
                    parent: s.parents[b],
                    node: model.bone_nodes.get(b).copied(),
                    model: frame.model[b].to_cols_array(),
                })
                .collect(),
            skins: model
                .skins
                .iter()
                .zip(&frame.palettes)
                .map(|(sk, p)| SkinOut {
                    name: &sk.name,
                    matrices: p.iter().map(|m| m.to_cols_array()).collect(),
                })
                .collect(),
            meshes: model
                .meshes
                .iter()
                .zip(&frame.skinned)
                .map(|(m, v)| MeshOut {
                    name: &m.name,
                    skin: m.skin,
                    node: m.source.map(|s| s[0]),
                    mesh: m.source.map(|s| s[1]),
                    primitive: m.source.map(|s| s[2]),
                    positions: v.positions.iter().map(|p| p.to_array()).collect(),
                    normals: v.normals.iter().map(|p| p.to_array()).collect(),
                    tangents: v.tangents.iter().map(|p| p.to_array()).collect(),
                })
                .collect(),
        });
    }
    let out = Output {
        model: model_name(path),
        clip: clip_index.map(|c| model.clips[c].name.as_str()),
        frames,
    };
    let stdout = std::io::stdout();
    let mut lock = std::io::BufWriter::new(stdout.lock());
    serde_json::to_writer(&mut lock, &out)?;
    writeln!(lock)?;
    Ok(())
}
