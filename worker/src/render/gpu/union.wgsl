// Forward: the union X = 1 − Π(1 − xᵢ) of each canvas's glyph layers.

struct Canvas {
    size: u32,
    glyph_start: u32,
    glyph_count: u32,
    // Offset of the canvas's union (and its pixel gradient) in floats.
    pixels: u32,
}

@group(0) @binding(0) var<storage, read> canvases: array<Canvas>;
// Per glyph: its layer's offset in words.
@group(0) @binding(1) var<storage, read> layer_of: array<u32>;
@group(0) @binding(2) var<storage, read> layers: array<u32>;
@group(0) @binding(3) var<storage, read_write> union_out: array<f32>;

fn coverage(layer: u32, pixel: u32) -> f32 {
    let word = layers[layer + pixel / 4u];
    return f32((word >> ((pixel % 4u) * 8u)) & 255u) * (1.0 / 255.0);
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = canvases[id.y];
    let pixel = id.x;
    if pixel >= c.size * c.size { return; }
    var rest = 1.0;
    for (var k = 0u; k < c.glyph_count; k++) {
        rest *= 1.0 - coverage(layer_of[c.glyph_start + k], pixel);
    }
    union_out[c.pixels + pixel] = 1.0 - rest;
}
