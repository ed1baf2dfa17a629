// Compute skinning: bind-pose vertices and instance blocks in, deformed vertices out (the
// same morph and blend as the vertex shader, `deform.wgsl`, prepended), one invocation per
// vertex and instance; results in world space, instance-major.
struct InVertex {
    position: vec4<f32>,
    normal: vec4<f32>,
    tangent: vec4<f32>,
    joints: vec4<u32>,
    weights: vec4<f32>,
    joints1: vec4<u32>,
    weights1: vec4<f32>,
};
struct OutVertex {
    position: vec4<f32>,
    normal: vec4<f32>,
    tangent: vec4<f32>,
};
struct Params {
    count: u32,
    instances: u32,
    pad0: u32,
    pad1: u32,
};

@group(0) @binding(0) var<storage, read> vertices: array<InVertex>;
@group(0) @binding(1) var<storage, read_write> out_vertices: array<OutVertex>;
@group(0) @binding(2) var<uniform> params: Params;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let instance = id.y;
    if (i >= params.count || instance >= params.instances) { return; }
    let v = vertices[i];
    let d = deform(i, inst_base(instance), v.position.xyz, v.normal.xyz, v.tangent.xyz,
                   v.joints, v.weights, v.joints1, v.weights1);
    var o: OutVertex;
    o.position = vec4<f32>(d.p, 1.0);
    o.normal = vec4<f32>(d.n, 0.0);
    o.tangent = vec4<f32>(d.t, v.tangent.w);
    out_vertices[instance * params.count + i] = o;
}
