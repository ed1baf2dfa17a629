// Bone overlay: segments and joint squares of a fixed width in pixels, drawn over
// everything. Each vertex carries its end of the segment, the other end and a corner
// (side across the segment, and along it for squares); the quad is widened in screen space.
struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: array<vec4<f32>, 3>,
    light_strength: array<vec4<f32>, 3>,
    ambient: vec4<f32>,
    ground: vec4<f32>,
    center: vec4<f32>,
    shadow: mat4x4<f32>,
    viewport: vec4<f32>,                 // xy: picture size in pixels
};
@group(0) @binding(0) var<uniform> camera: Camera;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(
    @location(0) p: vec3<f32>,
    @location(1) width: f32,
    @location(2) other: vec3<f32>,
    @location(3) side: vec2<f32>,
    @location(4) color: vec4<f32>,
) -> Out {
    var o: Out;
    let a = camera.view_proj * vec4<f32>(p, 1.0);
    let b = camera.view_proj * vec4<f32>(other, 1.0);
    let px = max(camera.viewport.xy, vec2<f32>(1.0, 1.0));
    // Screen positions in pixels (w kept positive: points behind the eye stay put).
    let sa = a.xy / max(a.w, 1e-6) * px * 0.5;
    let sb = b.xy / max(b.w, 1e-6) * px * 0.5;
    var along = sb - sa;
    var square = dot(along, along) < 1e-6;
    if (square) {
        along = vec2<f32>(1.0, 0.0);
    }
    let d = normalize(along);
    let n = vec2<f32>(-d.y, d.x);
    var off = n * side.x * width * 0.5;
    if (square) {
        off = off + d * side.y * width * 0.5;
    }
    o.clip = vec4<f32>(a.xy + off / (px * 0.5) * a.w, a.z, a.w);
    o.color = color;
    return o;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    return in.color;
}
