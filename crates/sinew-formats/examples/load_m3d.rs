//! Loads an M3D file N times (for profiling the reader): `load_m3d FILE [N]`.
fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: load_m3d FILE [N]");
    let n: usize = args.next().map_or(1, |s| s.parse().unwrap());
    let bytes = std::fs::read(&path).unwrap();
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(sinew_formats::read_m3d(&path, &bytes).unwrap());
    }
    println!(
        "{:.2} ms per load",
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
}
