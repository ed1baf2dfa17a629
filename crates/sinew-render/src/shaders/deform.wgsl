// Shared by the skinning vertex shader and the compute pass: morph targets, then linear or
// dual-quaternion blending of up to 8 influences, then the instance's world transform.
// Column vectors. Each instance owns a block of vec4s (see `instances.rs`):
//   [0..4) world matrix columns, [4] flags (x: 1 = dual quaternions, y: 1 = normals by the
//   inverse transpose, z: 1 = some joint has a stretch),
//   then per skin 5 vec4s a joint: linear: the skinning matrix's 4 columns (5th unused);
//   dual quaternion: real, dual, stretch columns 0..2 (xyz),
//   then per rigid mesh one such slot (always the node's matrix),
//   then per morphed mesh: [count, -, -, -] and (target, weight) pairs, two per vec4.

struct MeshInfo {
    stride: u32,         // vec4s per instance block
    palette_base: u32,   // this mesh's first joint slot in the block
    morph_base: u32,     // this mesh's morph list in the block
    flags: u32,          // bit 0: rigid (one matrix, linear), bit 1: morphed
    vertex_count: u32,
    tex_width: u32,      // width of the morph texture in texels
    pad0: u32,
    pad1: u32,
};

//BLOCK_DECL
@group(2) @binding(1) var<uniform> mesh_info: MeshInfo;
@group(2) @binding(2) var morph_tex: texture_2d<f32>;

struct Deformed {
    p: vec3<f32>,
    n: vec3<f32>,
    t: vec3<f32>,
};

fn world_of(b: u32) -> mat4x4<f32> {
    return mat4x4<f32>(blk(b), blk(b + 1u), blk(b + 2u), blk(b + 3u));
}

fn joint_matrix(b: u32, j: u32) -> mat4x4<f32> {
    let o = b + mesh_info.palette_base + 5u * j;
    return mat4x4<f32>(blk(o), blk(o + 1u), blk(o + 2u), blk(o + 3u));
}

fn morph_texel(i: u32) -> vec3<f32> {
    let w = max(mesh_info.tex_width, 1u);
    return textureLoad(morph_tex, vec2<i32>(i32(i % w), i32(i / w)), 0).xyz;
}

// The bind pose plus the weighted offsets of the instance's non-zero morph weights.
fn morph(vertex: u32, b: u32, d: Deformed) -> Deformed {
    var o = d;
    if ((mesh_info.flags & 2u) == 0u) { return o; }
    let list = b + mesh_info.morph_base;
    let count = u32(blk(list).x);
    for (var k = 0u; k < count; k = k + 1u) {
        let pair = blk(list + 1u + k / 2u);
        var tw = pair.xy;
        if ((k & 1u) == 1u) { tw = pair.zw; }
        let base = (u32(tw.x) * mesh_info.vertex_count + vertex) * 3u;
        o.p = o.p + tw.y * morph_texel(base);
        o.n = o.n + tw.y * morph_texel(base + 1u);
        o.t = o.t + tw.y * morph_texel(base + 2u);
    }
    return o;
}

// The matrix normals go by under `a`: its inverse transpose scaled by cbrt(det)^2 (the
// matrix itself for a rotation times a uniform scale), `a` when singular.
fn normal_matrix(a: mat3x3<f32>) -> mat3x3<f32> {
    let c = mat3x3<f32>(cross(a[1], a[2]), cross(a[2], a[0]), cross(a[0], a[1]));
    let det = dot(a[0], c[0]);
    if (abs(det) < 1e-30) { return a; }
    let cb = sign(det) * pow(abs(det), 1.0 / 3.0);
    return c * (1.0 / cb);
}

fn mat3_of(m: mat4x4<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz);
}

// Weights as the CPU uses them: as stored when the 8 sum to 1, else L1-normalised; an
// all-zero set binds to the first joint.
fn effective(w0: vec4<f32>, w1: vec4<f32>) -> array<vec4<f32>, 2> {
    let sum = dot(w0, vec4<f32>(1.0)) + dot(w1, vec4<f32>(1.0));
    if (abs(sum - 1.0) <= 1e-5) { return array<vec4<f32>, 2>(w0, w1); }
    if (sum > 0.0) { return array<vec4<f32>, 2>(w0 / sum, w1 / sum); }
    return array<vec4<f32>, 2>(vec4<f32>(1.0, 0.0, 0.0, 0.0), vec4<f32>(0.0));
}

fn blend_matrix(b: u32, j0: vec4<u32>, j1: vec4<u32>, w: array<vec4<f32>, 2>) -> mat4x4<f32> {
    var m = joint_matrix(b, j0.x) * w[0].x;
    if (w[0].y != 0.0) { m = m + joint_matrix(b, j0.y) * w[0].y; }
    if (w[0].z != 0.0) { m = m + joint_matrix(b, j0.z) * w[0].z; }
    if (w[0].w != 0.0) { m = m + joint_matrix(b, j0.w) * w[0].w; }
    if (any(w[1] != vec4<f32>(0.0))) {
        m = m + joint_matrix(b, j1.x) * w[1].x + joint_matrix(b, j1.y) * w[1].y
              + joint_matrix(b, j1.z) * w[1].z + joint_matrix(b, j1.w) * w[1].w;
    }
    return m;
}

fn qrot(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

struct DqAcc {
    real: vec4<f32>,
    dual: vec4<f32>,
    s: mat3x3<f32>,
};

fn dq_add(acc: DqAcc, b: u32, j: u32, w: f32, q0: vec4<f32>) -> DqAcc {
    let o = b + mesh_info.palette_base + 5u * j;
    let r = blk(o);
    var sw = w;
    if (dot(r, q0) < 0.0) { sw = -w; }
    var a = acc;
    a.real = a.real + r * sw;
    a.dual = a.dual + blk(o + 1u) * sw;
    a.s = a.s + mat3x3<f32>(blk(o + 2u).xyz, blk(o + 3u).xyz, blk(o + 4u).xyz) * w;
    return a;
}

fn skin_dq(b: u32, j0: vec4<u32>, j1: vec4<u32>, w: array<vec4<f32>, 2>, d: Deformed, stretched: bool) -> Deformed {
    let q0 = blk(b + mesh_info.palette_base + 5u * j0.x);
    var a = DqAcc(vec4<f32>(0.0), vec4<f32>(0.0), mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0)));
    a = dq_add(a, b, j0.x, w[0].x, q0);
    if (w[0].y != 0.0) { a = dq_add(a, b, j0.y, w[0].y, q0); }
    if (w[0].z != 0.0) { a = dq_add(a, b, j0.z, w[0].z, q0); }
    if (w[0].w != 0.0) { a = dq_add(a, b, j0.w, w[0].w, q0); }
    if (any(w[1] != vec4<f32>(0.0))) {
        a = dq_add(a, b, j1.x, w[1].x, q0);
        a = dq_add(a, b, j1.y, w[1].y, q0);
        a = dq_add(a, b, j1.z, w[1].z, q0);
        a = dq_add(a, b, j1.w, w[1].w, q0);
    }
    let len = length(a.real);
    var q = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    var e = vec4<f32>(0.0);
    if (len > 0.0) { q = a.real / len; e = a.dual / len; }
    let tr = 2.0 * (q.w * e.xyz - e.w * q.xyz + cross(q.xyz, e.xyz));
    var o: Deformed;
    if (stretched) {
        o.p = qrot(q, a.s * d.p) + tr;
        o.n = qrot(q, normal_matrix(a.s) * d.n);
        o.t = qrot(q, a.s * d.t);
    } else {
        o.p = qrot(q, d.p) + tr;
        o.n = qrot(q, d.n);
        o.t = qrot(q, d.t);
    }
    return o;
}

// Vertex `vertex` of this mesh for the instance whose block starts at `b`, in world space.
fn deform(vertex: u32, b: u32, p: vec3<f32>, n: vec3<f32>, t: vec3<f32>,
          j0: vec4<u32>, w0: vec4<f32>, j1: vec4<u32>, w1: vec4<f32>) -> Deformed {
    let flags = blk(b + 4u);
    let d = morph(vertex, b, Deformed(p, n, t));
    let world = world_of(b);
    let w3 = mat3_of(world);
    var o: Deformed;
    if ((mesh_info.flags & 1u) == 1u) {
        // Rigid: the node's matrix.
        let m = world * joint_matrix(b, 0u);
        o.p = (m * vec4<f32>(d.p, 1.0)).xyz;
        o.n = normal_matrix(mat3_of(m)) * d.n;
        o.t = mat3_of(m) * d.t;
        return o;
    }
    let w = effective(w0, w1);
    if (flags.x > 0.5) {
        let s = skin_dq(b, j0, j1, w, d, flags.z > 0.5);
        o.p = (world * vec4<f32>(s.p, 1.0)).xyz;
        o.n = normal_matrix(w3) * s.n;
        o.t = w3 * s.t;
        return o;
    }
    let m = world * blend_matrix(b, j0, j1, w);
    let m3 = mat3_of(m);
    o.p = (m * vec4<f32>(d.p, 1.0)).xyz;
    if (flags.y > 0.5) { o.n = normal_matrix(m3) * d.n; } else { o.n = m3 * d.n; }
    o.t = m3 * d.t;
    return o;
}
