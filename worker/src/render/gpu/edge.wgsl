// Backward by edge sampling: `∂L/∂P_k = ∮ g(p) B_k(t) n ds` per segment, one
// thread a segment, so each thread owns its four gradients and no atomics
// are needed. Samples are length-proportional (the control polygon's length
// over `spacing`, 1 to 256 of them, at the centres of equal t-steps), as in
// the CPU backend. The field `g` at a sample is the canvas's pixel gradient
// times the glyph's exposure `Π_{k≠i}(1 − x_k)`, plus the glyph's pair terms
// `k·(c1·x_j − c0)`, or `outside` off the canvas.

struct Segment { p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>, p3: vec2<f32> }

struct Glyph {
    canvas: u32,
    pair_start: u32,
    pair_count: u32,
    pad: u32,
}

struct Canvas {
    size: u32,
    glyph_start: u32,
    glyph_count: u32,
    pixels: u32,
    outside: f32,
    spacing: f32,
    pair_weight: f32,
    pad: u32,
}

struct Pair { other: u32, c1: f32, c0: f32, pad: u32 }

@group(0) @binding(0) var<storage, read> segments: array<Segment>;
@group(0) @binding(1) var<storage, read> segment_glyph: array<u32>;
@group(0) @binding(2) var<storage, read> glyphs: array<Glyph>;
@group(0) @binding(3) var<storage, read> canvases: array<Canvas>;
@group(0) @binding(4) var<storage, read> pairs: array<Pair>;
// Per glyph (all canvases): its layer's offset in words.
@group(0) @binding(5) var<storage, read> layer_of: array<u32>;
@group(0) @binding(6) var<storage, read> layers: array<u32>;
@group(0) @binding(7) var<storage, read> pixel_grad: array<f32>;
@group(0) @binding(8) var<storage, read_write> grads: array<vec2<f32>>;

fn coverage(glyph: u32, pixel: u32) -> f32 {
    let word = layers[layer_of[glyph] + pixel / 4u];
    return f32((word >> ((pixel % 4u) * 8u)) & 255u) * (1.0 / 255.0);
}

fn field(i: u32, g: Glyph, c: Canvas, p: vec2<f32>) -> f32 {
    if p.x < 0.0 || p.y < 0.0 { return c.outside; }
    let x = u32(p.x);
    let y = u32(p.y);
    if x >= c.size || y >= c.size { return c.outside; }
    let pixel = y * c.size + x;
    var exposure = 1.0;
    for (var k = c.glyph_start; k < c.glyph_start + c.glyph_count; k++) {
        if k != i { exposure *= 1.0 - coverage(k, pixel); }
    }
    var f = pixel_grad[c.pixels + pixel] * exposure;
    for (var k = g.pair_start; k < g.pair_start + g.pair_count; k++) {
        let q = pairs[k];
        f += c.pair_weight * (q.c1 * coverage(q.other, pixel) - q.c0);
    }
    return f;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = id.x + id.y * nwg.x * 64u;
    if s >= arrayLength(&segments) { return; }
    let seg = segments[s];
    let i = segment_glyph[s];
    let g = glyphs[i];
    let c = canvases[g.canvas];
    let hull = distance(seg.p0, seg.p1) + distance(seg.p1, seg.p2) + distance(seg.p2, seg.p3);
    let m = clamp(u32(ceil(hull / c.spacing)), 1u, 256u);
    let dt = 1.0 / f32(m);
    var g0 = vec2<f32>(0.0);
    var g1 = vec2<f32>(0.0);
    var g2 = vec2<f32>(0.0);
    var g3 = vec2<f32>(0.0);
    for (var j = 0u; j < m; j++) {
        let t = (f32(j) + 0.5) * dt;
        let u = 1.0 - t;
        let b = vec4<f32>(u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t);
        let p = seg.p0 * b.x + seg.p1 * b.y + seg.p2 * b.z + seg.p3 * b.w;
        let w = field(i, g, c, p);
        if w == 0.0 { continue; }
        let d = (seg.p1 - seg.p0) * (3.0 * u * u) + (seg.p2 - seg.p1) * (6.0 * u * t) + (seg.p3 - seg.p2) * (3.0 * t * t);
        let n = vec2<f32>(d.y, -d.x) * (w * dt);
        g0 += n * b.x;
        g1 += n * b.y;
        g2 += n * b.z;
        g3 += n * b.w;
    }
    grads[4u * s] = g0;
    grads[4u * s + 1u] = g1;
    grads[4u * s + 2u] = g2;
    grads[4u * s + 3u] = g3;
}
