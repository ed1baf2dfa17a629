// Compute skinning: bind-pose vertices and a palette in, skinned vertices out (the same
// blend as the vertex shader), one invocation per vertex.
struct InVertex {
    position: vec4<f32>,
    normal: vec4<f32>,
    tangent: vec4<f32>,
    joints: vec4<u32>,
    weights: vec4<f32>,
};
struct OutVertex {
    position: vec4<f32>,
    normal: vec4<f32>,
    tangent: vec4<f32>,
};
struct Params {
    count: u32,
    palette_stride: u32,   // joints per instance
    instances: u32,
    pad: u32,
};

@group(0) @binding(0) var<storage, read> vertices: array<InVertex>;
@group(0) @binding(1) var<storage, read> palette: array<mat4x4<f32>>;
@group(0) @binding(2) var<storage, read_write> out_vertices: array<OutVertex>;
@group(0) @binding(3) var<uniform> params: Params;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let instance = id.y;
    if (i >= params.count || instance >= params.instances) { return; }
    let v = vertices[i];
    let base = instance * params.palette_stride;
    let w = v.weights;
    let sum = w.x + w.y + w.z + w.w;
    var ww = w;
    if (abs(sum - 1.0) > 1e-5) {
        if (sum > 0.0) { ww = w / sum; } else { ww = vec4<f32>(1.0, 0.0, 0.0, 0.0); }
    }
    let m = palette[base + v.joints.x] * ww.x + palette[base + v.joints.y] * ww.y
          + palette[base + v.joints.z] * ww.z + palette[base + v.joints.w] * ww.w;
    var o: OutVertex;
    o.position = m * vec4<f32>(v.position.xyz, 1.0);
    o.normal = m * vec4<f32>(v.normal.xyz, 0.0);
    o.tangent = vec4<f32>((m * vec4<f32>(v.tangent.xyz, 0.0)).xyz, v.tangent.w);
    out_vertices[instance * params.count + i] = o;
}
