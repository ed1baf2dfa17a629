// Skinned, lit mesh: morph targets and vertex blending (linear or dual quaternion, up to 8
// influences; `deform.wgsl`, prepended) for each instance, and Blinn-Phong lighting with
// Schlick Fresnel, three directional lights and ambient, and normal mapping.
// Column vectors: world = instance world * blended skinning matrix * morphed bind pose.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: array<vec4<f32>, 3>,      // direction the light travels (world space)
    light_strength: array<vec4<f32>, 3>,
    ambient: vec4<f32>,
    ground: vec4<f32>,                   // x: ground height, y: shadow lift, z: flags
    center: vec4<f32>,                   // xz: ground centre
    shadow: mat4x4<f32>,                 // projects world points onto the ground along light 0
};

struct Material {
    diffuse: vec4<f32>,
    fresnel_r0: vec4<f32>,               // w: roughness
    flags: vec4<f32>,                    // x: has diffuse map, y: normal map (1 rgb, 2 two-channel), z: tangent sign from w, w: alpha cutoff
    model: mat4x4<f32>,                  // unused (kept for the layout)
};

@group(0) @binding(0) var<uniform> camera: Camera;
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var diffuse_map: texture_2d<f32>;
@group(1) @binding(2) var normal_map: texture_2d<f32>;
@group(1) @binding(3) var map_sampler: sampler;

struct VertexIn {
    @builtin(vertex_index) index: u32,
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) joints: vec4<u32>,
    @location(5) weights: vec4<f32>,
    @location(6) joints1: vec4<u32>,
    @location(7) weights1: vec4<f32>,
    @location(8) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) color: vec4<f32>,
};

fn deformed(v: VertexIn) -> Deformed {
    return deform(v.index, inst_base(v.instance), v.position, v.normal, v.tangent.xyz,
                  v.joints, v.weights, v.joints1, v.weights1);
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let d = deformed(v);
    var out: VertexOut;
    out.clip = camera.view_proj * vec4<f32>(d.p, 1.0);
    out.world = d.p;
    out.normal = d.n;
    out.tangent = vec4<f32>(d.t, v.tangent.w);
    out.uv = v.uv;
    out.color = v.color;
    return out;
}

// The shadow: deformed vertices projected onto the ground along light 0.
@vertex
fn vs_shadow(v: VertexIn) -> @builtin(position) vec4<f32> {
    let d = deformed(v);
    let p = camera.shadow * vec4<f32>(d.p, 1.0);
    return camera.view_proj * vec4<f32>(p.xyz / p.w + vec3<f32>(0.0, camera.ground.y, 0.0), 1.0);
}

@fragment
fn fs_shadow() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, 0.45);
}

fn schlick(r0: vec3<f32>, n: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    let f0 = 1.0 - clamp(dot(n, l), 0.0, 1.0);
    return r0 + (1.0 - r0) * (f0 * f0 * f0 * f0 * f0);
}

fn blinn_phong(strength: vec3<f32>, l: vec3<f32>, n: vec3<f32>, to_eye: vec3<f32>, albedo: vec3<f32>, r0: vec3<f32>, shininess: f32) -> vec3<f32> {
    let m = shininess * 256.0;
    let h = normalize(to_eye + l);
    let roughness_factor = (m + 8.0) * pow(max(dot(h, n), 0.0), m) / 8.0;
    var spec = schlick(r0, h, l) * roughness_factor;
    spec = spec / (spec + 1.0);
    return (albedo + spec) * strength;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var albedo = material.diffuse * in.color;
    if (material.flags.x > 0.5) {
        albedo = albedo * textureSample(diffuse_map, map_sampler, in.uv);
    }
    if (material.flags.w > 0.0 && albedo.a < material.flags.w) {
        discard;
    }
    var n = normalize(in.normal);
    if (material.flags.y > 0.5 && dot(in.tangent.xyz, in.tangent.xyz) > 1e-12) {
        let t = normalize(in.tangent.xyz - dot(in.tangent.xyz, n) * n);
        var b = cross(n, t);
        if (material.flags.z > 0.5) { b = b * in.tangent.w; }
        var s = textureSample(normal_map, map_sampler, in.uv).xyz * 2.0 - 1.0;
        if (material.flags.y > 1.5) {
            // Two-channel (BC5) normal map: rebuild z.
            s.z = sqrt(max(1.0 - s.x * s.x - s.y * s.y, 0.0));
        }
        n = normalize(s.x * t + s.y * b + s.z * n);
    }
    let to_eye = normalize(camera.eye.xyz - in.world);
    if (camera.ground.z > 0.5) {
        // Facing debug: green where the visible surface faces the eye, red where it does not.
        if (front && dot(normalize(in.normal), to_eye) > 0.0) { return vec4<f32>(0.0, 1.0, 0.0, 1.0); }
        return vec4<f32>(1.0, 0.0, 0.0, 1.0);
    }
    let shininess = 1.0 - material.fresnel_r0.w;
    var color = camera.ambient.rgb * albedo.rgb;
    for (var i = 0u; i < 3u; i = i + 1u) {
        let l = -camera.light_dir[i].xyz;
        let ndotl = max(dot(l, n), 0.0);
        color = color + blinn_phong(camera.light_strength[i].rgb * ndotl, l, n, to_eye, albedo.rgb, material.fresnel_r0.rgb, shininess);
    }
    return vec4<f32>(color, 1.0);
}
