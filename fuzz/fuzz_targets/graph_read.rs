//! Fuzzes graph files against the demo character: any bytes must give a graph or a located
//! error, never a panic; a graph it accepts must play (with its parameters pushed about and
//! every trigger fired) into finite poses.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use sinew::graph::{GraphInstance, ParamKind};

fn demo() -> &'static (sinew::Model, sinew::Rig) {
    static DEMO: OnceLock<(sinew::Model, sinew::Rig)> = OnceLock::new();
    DEMO.get_or_init(|| {
        let model = sinew_offline::demo::build();
        let rig = sinew::Rig::build(&model).unwrap();
        (model, rig)
    })
}

fuzz_target!(|data: &[u8]| {
    let (model, rig) = demo();
    // Additive layers add clips to the rig: each input gets its own copy.
    let mut rig = rig.clone();
    let Ok(graph) = sinew_formats::graph_file::parse("fuzz.json", data, model, &mut rig) else { return };
    let _ = sinew_formats::graph_file::parse_drive("fuzz-drive.json", data, &graph);
    let mut inst = GraphInstance::new(&graph, &rig);
    let mut pose = model.skeleton.rest.clone();
    for k in 0..40u32 {
        for (i, p) in graph.params().iter().enumerate() {
            let v = match p.kind {
                ParamKind::Float => ((k * 7 + i as u32) % 9) as f32 * 0.5 - 1.0,
                _ => ((k + i as u32) % 3 == 0) as u8 as f32,
            };
            inst.set(&graph, i, v).unwrap();
        }
        inst.update(&graph, &rig, [0.0, 1.0 / 60.0, 0.25][k as usize % 3], &mut pose).unwrap();
        assert!(pose.iter().all(|t| t.translation.is_finite() && t.rotation.is_finite()), "a non-finite pose");
    }
});
