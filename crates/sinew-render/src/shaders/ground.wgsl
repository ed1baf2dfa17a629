// Ground plane: a soft checkerboard lit by the first light and the ambient term.
struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: array<vec4<f32>, 3>,
    light_strength: array<vec4<f32>, 3>,
    ambient: vec4<f32>,
    ground: vec4<f32>,                   // x: height, w: half size
    center: vec4<f32>,                   // xz: ground centre
    shadow: mat4x4<f32>,
};
@group(0) @binding(0) var<uniform> camera: Camera;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Out {
    var corners = array<vec2<f32>, 6>(vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0));
    let c = corners[i] * camera.ground.w;
    let world = vec3<f32>(c.x, camera.ground.x, c.y) + vec3<f32>(camera.center.x, 0.0, camera.center.z);
    var o: Out;
    o.clip = camera.view_proj * vec4<f32>(world, 1.0);
    o.world = world;
    return o;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    let cell = camera.ground.w / 6.0;
    let k = (i32(floor(in.world.x / cell)) + i32(floor(in.world.z / cell))) & 1;
    let base = select(vec3<f32>(0.62, 0.63, 0.66), vec3<f32>(0.54, 0.55, 0.58), k == 1);
    let l = max(-camera.light_dir[0].y, 0.0);
    let color = base * (camera.ambient.rgb + camera.light_strength[0].rgb * l);
    // Fade to the background colour towards the edge.
    let d = length(in.world.xz - camera.center.xz) / camera.ground.w;
    return vec4<f32>(mix(color, vec3<f32>(0.16, 0.17, 0.2), smoothstep(0.55, 1.0, d)), 1.0);
}
