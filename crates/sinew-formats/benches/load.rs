//! Criterion benches of loading: soldier.m3d when `../shared/data` is there, and the demo
//! character's M3D text (always).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    let text = sinew_formats::write_m3d(&sinew_offline::demo::build()).unwrap();
    c.bench_function("load/demo m3d text", |b| {
        b.iter(|| sinew_formats::read_m3d("demo.m3d", black_box(text.as_bytes())).unwrap())
    });
    let soldier = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/soldier/soldier.m3d");
    match std::fs::read(&soldier) {
        Ok(bytes) => {
            c.bench_function("load/soldier.m3d", |b| {
                b.iter(|| sinew_formats::read_m3d("soldier.m3d", black_box(&bytes)).unwrap())
            });
        }
        Err(_) => eprintln!("SKIPPED load/soldier.m3d: {} not found", soldier.display()),
    }
}

criterion_group!(load, benches);
criterion_main!(load);
