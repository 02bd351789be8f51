// Composite: a full-screen triangle copying the finished 3D view into egui's frame.
@group(0) @binding(0) var view_texture: texture_2d<f32>;
@group(0) @binding(1) var view_sampler: sampler;

struct Copy {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_copy(@builtin(vertex_index) k: u32) -> Copy {
    let uv = vec2<f32>(f32((k << 1u) & 2u), f32(k & 2u));
    var out: Copy;
    out.uv = uv;
    out.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    return out;
}

@fragment
fn fs_copy(f: Copy) -> @location(0) vec4<f32> {
    return textureSample(view_texture, view_sampler, f.uv);
}
