// Forward: each glyph's anti-aliased coverage, non-zero rule, from its
// flattened line segments. A workgroup is one 16×16 tile of one glyph's box
// (4 × 16 threads, 4 pixels each, packed as 4 bytes); it loads the glyph's
// lines into workgroup memory 64 at a time. A pixel's coverage is the exact
// area integral of the winding number over the pixel: every line adds the
// signed area between itself and the pixel's right edge (Levien's font-rs
// accumulation, done per pixel instead of by a prefix sum).

struct Line { p0: vec2<f32>, p1: vec2<f32> }

struct Glyph {
    line_start: u32,
    line_count: u32,
    // Offset of the glyph's layer in `layers`, in words (4 pixels a word).
    layer: u32,
    size: u32,
    x0: u32, y0: u32, x1: u32, y1: u32,
}

struct Tile { glyph: u32, x: u32, y: u32, pad: u32 }

@group(0) @binding(0) var<storage, read> lines: array<Line>;
@group(0) @binding(1) var<storage, read> glyphs: array<Glyph>;
@group(0) @binding(2) var<storage, read> tiles: array<Tile>;
@group(0) @binding(3) var<storage, read_write> layers: array<u32>;

var<workgroup> chunk: array<Line, 64>;

// ∫ clamp(1 − u, 0, 1) du: the share of a unit pixel row right of `u`.
fn right_of(u: f32) -> f32 {
    if u <= 0.0 { return u; }
    if u >= 1.0 { return 0.5; }
    return u - 0.5 * u * u;
}

// Signed area of pixel row [py, py + 1] right of line `l`, from px + 1 back.
fn line_area(l: Line, px: f32, py: f32) -> f32 {
    let dy = l.p1.y - l.p0.y;
    if dy == 0.0 { return 0.0; }
    let ys = max(min(l.p0.y, l.p1.y), py);
    let ye = min(max(l.p0.y, l.p1.y), py + 1.0);
    if ys >= ye { return 0.0; }
    let slope = (l.p1.x - l.p0.x) / dy;
    let u0 = l.p0.x + (ys - l.p0.y) * slope - px;
    let u1 = l.p0.x + (ye - l.p0.y) * slope - px;
    var mean: f32;
    if abs(u1 - u0) < 1e-3 {
        mean = clamp(1.0 - 0.5 * (u0 + u1), 0.0, 1.0);
    } else {
        mean = (right_of(u1) - right_of(u0)) / (u1 - u0);
    }
    return sign(dy) * (ye - ys) * mean;
}

@compute @workgroup_size(4, 16)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let index = wg.x + wg.y * nwg.x;
    if index >= arrayLength(&tiles) { return; }
    let tile = tiles[index];
    let g = glyphs[tile.glyph];
    let x = tile.x + lid.x * 4u;
    let y = tile.y + lid.y;
    let py = f32(y);
    var acc = vec4<f32>(0.0);
    for (var base = 0u; base < g.line_count; base += 64u) {
        workgroupBarrier();
        if base + li < g.line_count {
            chunk[li] = lines[g.line_start + base + li];
        }
        workgroupBarrier();
        let n = min(64u, g.line_count - base);
        for (var k = 0u; k < n; k++) {
            let l = chunk[k];
            if max(l.p0.y, l.p1.y) <= py || min(l.p0.y, l.p1.y) >= py + 1.0 { continue; }
            acc.x += line_area(l, f32(x), py);
            acc.y += line_area(l, f32(x + 1u), py);
            acc.z += line_area(l, f32(x + 2u), py);
            acc.w += line_area(l, f32(x + 3u), py);
        }
    }
    if x >= g.size || y >= g.size || y < g.y0 || y >= g.y1 || x + 4u <= g.x0 || x >= g.x1 { return; }
    let c = vec4<u32>(round(min(abs(acc), vec4<f32>(1.0)) * 255.0));
    layers[g.layer + (y * g.size + x) / 4u] = c.x | (c.y << 8u) | (c.z << 16u) | (c.w << 24u);
}
