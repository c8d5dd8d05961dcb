// The 3D view: flat-shaded triangles and screen-space thick lines, both
// depth-tested, rendered off screen; then a blit into egui's render pass.

struct Uniforms {
    clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    // x, y: viewport size in pixels; z: pixels per point.
    viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

fn unpack_color(c: u32) -> vec4<f32> {
    return vec4<f32>(
        f32(c & 0xffu),
        f32((c >> 8u) & 0xffu),
        f32((c >> 16u) & 0xffu),
        f32((c >> 24u) & 0xffu),
    ) / 255.0;
}

// ---- triangles ----

struct TriOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_tri(@location(0) pos: vec3<f32>, @location(1) color: u32) -> TriOut {
    var out: TriOut;
    out.clip = u.clip_from_world * vec4<f32>(pos, 1.0);
    out.world = pos;
    out.color = unpack_color(color);
    return out;
}

@fragment
fn fs_tri(in: TriOut) -> @location(0) vec4<f32> {
    let n = normalize(cross(dpdx(in.world), dpdy(in.world)));
    let to_eye = normalize(u.eye.xyz - in.world);
    let sun = normalize(vec3<f32>(0.35, -0.5, 0.8));
    let light = 0.30 + 0.50 * abs(dot(n, sun)) + 0.25 * abs(dot(n, to_eye));
    // The vertex alpha: 1 for opaque triangles (their pipeline does not
    // blend), below 1 for translucent ones.
    return vec4<f32>(min(in.color.rgb * light, vec3<f32>(1.0)), in.color.a);
}

// ---- lines: one instance per line, six vertices per quad ----

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_line(
    @builtin(vertex_index) vi: u32,
    @location(0) a: vec3<f32>,
    @location(1) width: f32,
    @location(2) b: vec3<f32>,
    @location(3) color: u32,
) -> LineOut {
    var out: LineOut;
    out.color = unpack_color(color);
    var ca = u.clip_from_world * vec4<f32>(a, 1.0);
    var cb = u.clip_from_world * vec4<f32>(b, 1.0);
    let eps = 1e-4;
    if (ca.w < eps && cb.w < eps) {
        out.clip = vec4<f32>(0.0, 0.0, -1.0, 1.0);
        return out;
    }
    if (ca.w < eps) {
        ca = mix(ca, cb, (eps - ca.w) / (cb.w - ca.w));
    }
    if (cb.w < eps) {
        cb = mix(cb, ca, (eps - cb.w) / (ca.w - cb.w));
    }
    // Corners: (end, side) for two triangles.
    var ends = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var sides = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let end = ends[vi];
    let side = sides[vi];
    let half = u.viewport.xy * 0.5;
    let sa = ca.xy / ca.w * half;
    let sb = cb.xy / cb.w * half;
    var dir = sb - sa;
    if (length(dir) < 1e-6) {
        dir = vec2<f32>(1.0, 0.0);
    }
    dir = normalize(dir);
    let normal = vec2<f32>(-dir.y, dir.x);
    let w = width * u.viewport.z * 0.5;
    let offset_px = normal * side * w + dir * (end * 2.0 - 1.0) * w * 0.5;
    var c = select(ca, cb, end > 0.5);
    c = vec4<f32>(c.xy + offset_px / half * c.w, c.z - 2e-4 * c.w, c.w);
    out.clip = c;
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color.rgb, 1.0);
}


// ---- thin lines: one-pixel line primitives, two vertices per line (the
// exploration's many short lines: far cheaper than quads on a CPU
// rasteriser); also points, one vertex per one-pixel point (a large point
// cloud) ----

@vertex
fn vs_thin(@location(0) pos: vec3<f32>, @location(1) color: u32) -> LineOut {
    var out: LineOut;
    let c = u.clip_from_world * vec4<f32>(pos, 1.0);
    out.clip = vec4<f32>(c.xy, c.z - 2e-4 * c.w, c.w);
    out.color = unpack_color(color);
    return out;
}
