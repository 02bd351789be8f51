// The 3D view: instanced unit meshes (sphere, open cylinder, box) lit by one directional light
// with a shadow map, a ground plane with a procedural grid, and a composite pass that copies
// the finished picture into egui's frame. Colours are given linear and written gamma-encoded
// (the view's texture is not sRGB, like egui's own target).

struct Globals {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    // Eye position, world, m.
    eye: vec4<f32>,
    // Unit direction toward the light, world.
    light_dir: vec4<f32>,
    // Grid spacing (m), ground half extent (m), shadow-map texel size (uv), unused.
    ground: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;
@group(1) @binding(0) var shadow_map: texture_depth_2d;
@group(1) @binding(1) var shadow_sampler: sampler_comparison;

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

// A rigid placement (rotation columns, translation in w), a scale along the mesh's axes and a
// linear RGBA colour.
struct Instance {
    @location(2) c0: vec4<f32>,
    @location(3) c1: vec4<f32>,
    @location(4) c2: vec4<f32>,
    @location(5) scale: vec4<f32>,
    @location(6) color: vec4<f32>,
};

fn world_position(v: Vertex, i: Instance) -> vec3<f32> {
    let p = v.position * i.scale.xyz;
    return i.c0.xyz * p.x + i.c1.xyz * p.y + i.c2.xyz * p.z + vec3<f32>(i.c0.w, i.c1.w, i.c2.w);
}

// Normals of a scaled mesh scale by the inverse of the scale.
fn world_normal(v: Vertex, i: Instance) -> vec3<f32> {
    let n = v.normal / i.scale.xyz;
    return normalize(i.c0.xyz * n.x + i.c1.xyz * n.y + i.c2.xyz * n.z);
}

@vertex
fn vs_shadow(v: Vertex, i: Instance) -> @builtin(position) vec4<f32> {
    return g.light_view_proj * vec4<f32>(world_position(v, i), 1.0);
}

struct Lit {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(v: Vertex, i: Instance) -> Lit {
    var out: Lit;
    let p = world_position(v, i);
    out.clip = g.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    out.normal = world_normal(v, i);
    out.color = i.color;
    return out;
}

// Fraction of the light reaching `p`: 3 × 3 comparison taps of the shadow map.
fn lit_fraction(p: vec3<f32>, n: vec3<f32>) -> f32 {
    let l = g.light_view_proj * vec4<f32>(p + n * 0.02, 1.0);
    let uv = vec2<f32>(l.x * 0.5 + 0.5, 0.5 - l.y * 0.5);
    if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0 || l.z > 1.0) {
        return 1.0;
    }
    var sum = 0.0;
    for (var dx = -1; dx <= 1; dx = dx + 1) {
        for (var dy = -1; dy <= 1; dy = dy + 1) {
            let o = vec2<f32>(f32(dx), f32(dy)) * g.ground.z;
            sum = sum + textureSampleCompareLevel(shadow_map, shadow_sampler, uv + o, l.z - 0.002);
        }
    }
    return sum / 9.0;
}

fn shade(base: vec3<f32>, n: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    let l = g.light_dir.xyz;
    let light = lit_fraction(p, n);
    let diffuse = max(dot(n, l), 0.0) * light;
    let sky = 0.5 + 0.5 * n.y;
    let v = normalize(g.eye.xyz - p);
    let h = normalize(l + v);
    let specular = pow(max(dot(n, h), 0.0), 32.0) * 0.2 * light;
    let linear = base * (0.12 + 0.22 * sky + 0.75 * diffuse) + vec3<f32>(specular);
    return pow(clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2));
}

@fragment
fn fs_main(f: Lit) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(f.color.rgb, normalize(f.normal), f.world), f.color.a);
}

// The ground: one quad on y = 0, the grid drawn from the world position.
struct Ground {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_ground(@builtin(vertex_index) k: u32) -> Ground {
    let corner = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let c = corner[k] * g.ground.y;
    var out: Ground;
    out.world = vec3<f32>(c.x, 0.0, c.y);
    out.clip = g.view_proj * vec4<f32>(out.world, 1.0);
    return out;
}

@fragment
fn fs_ground(f: Ground) -> @location(0) vec4<f32> {
    let c = f.world.xz / g.ground.x;
    let d = abs(fract(c - 0.5) - 0.5) / max(fwidth(c), vec2<f32>(1e-4));
    let line = 1.0 - min(min(d.x, d.y), 1.0);
    let fade = clamp(1.0 - length(f.world.xz) / g.ground.y, 0.0, 1.0);
    let base = mix(vec3<f32>(0.055, 0.06, 0.07), vec3<f32>(0.2, 0.21, 0.23), line * fade);
    return vec4<f32>(shade(base, vec3<f32>(0.0, 1.0, 0.0), f.world), 1.0);
}

// A skinned mesh (linear blend skinning, as `mocap::gltf::SkinnedMesh::skin` defines it): each
// vertex is moved by the weighted sum of its four joints' skin matrices
// (`joint_world · inverse_bind`).
struct Skin {
    // Linear RGBA colour of the mesh.
    color: vec4<f32>,
    joints: array<mat4x4<f32>, 255>,
};

@group(2) @binding(0) var<uniform> skin: Skin;

struct SkinnedVertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // Joint indices, as floats (exact below 2^24).
    @location(2) joints: vec4<f32>,
    @location(3) weights: vec4<f32>,
};

fn skin_matrix(v: SkinnedVertex) -> mat4x4<f32> {
    let j = vec4<u32>(v.joints);
    return skin.joints[j.x] * v.weights.x + skin.joints[j.y] * v.weights.y
        + skin.joints[j.z] * v.weights.z + skin.joints[j.w] * v.weights.w;
}

@vertex
fn vs_skin_shadow(v: SkinnedVertex) -> @builtin(position) vec4<f32> {
    return g.light_view_proj * (skin_matrix(v) * vec4<f32>(v.position, 1.0));
}

@vertex
fn vs_skin(v: SkinnedVertex) -> Lit {
    let m = skin_matrix(v);
    let p = (m * vec4<f32>(v.position, 1.0)).xyz;
    var out: Lit;
    out.clip = g.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    out.normal = normalize((m * vec4<f32>(v.normal, 0.0)).xyz);
    out.color = skin.color;
    return out;
}
