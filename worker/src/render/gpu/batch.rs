//! Many canvases in one submission: every glyph of every canvas drawn by one
//! coverage dispatch (a workgroup per 16×16 tile of a glyph's box) and one
//! union dispatch, and every segment's gradient by one edge dispatch.
//!
//! The batch lives here, in the buffers of one [`GpuBatch`], rather than in
//! the device: a refinement keeps one batch for its glyphs, and a global
//! step can put all the candidates it steps in lockstep into one, so one
//! submission and one read-back serve them all.

use super::flatten::flatten;
use super::{Gpu, GpuError};
use crate::geom::Outline;
use crate::render::field::UnionField;
use crate::render::{PixelBox, Raster, SegmentGrad};
use bytemuck::{Pod, Zeroable};
use std::num::NonZeroU64;
use std::sync::Arc;

/// One canvas to draw: its glyphs and the raster they land in.
pub type Canvas<'a> = (&'a [Outline], &'a mut Raster);
/// One canvas to differentiate: its glyphs (as drawn), the field, and the
/// per-glyph, per-segment gradients it adds into.
pub type Backward<'a> = (&'a [Outline], &'a UnionField<'a>, &'a mut [Vec<SegmentGrad>]);

const TILE: u32 = 16;
/// Most workgroups along one dispatch axis.
const MAX_GROUPS: u32 = 65535;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GlyphDraw {
    line_start: u32,
    line_count: u32,
    layer: u32,
    size: u32,
    bbox: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Tile {
    glyph: u32,
    x: u32,
    y: u32,
    pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct CanvasDraw {
    size: u32,
    glyph_start: u32,
    glyph_count: u32,
    pixels: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GlyphEdge {
    canvas: u32,
    pair_start: u32,
    pair_count: u32,
    pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct CanvasEdge {
    size: u32,
    glyph_start: u32,
    glyph_count: u32,
    pixels: u32,
    outside: f32,
    spacing: f32,
    pair_weight: f32,
    pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Pair {
    other: u32,
    c1: f32,
    c0: f32,
    pad: u32,
}

/// A storage buffer reused across calls, grown to the largest need.
struct Slot {
    name: &'static str,
    usage: wgpu::BufferUsages,
    buffer: Option<wgpu::Buffer>,
    len: u64,
}

impl Slot {
    fn new(name: &'static str, usage: wgpu::BufferUsages) -> Slot {
        Slot { name, usage, buffer: None, len: 0 }
    }

    /// Makes room for `bytes` (at least 16), keeping the buffer when it fits.
    fn reserve(&mut self, gpu: &Gpu, bytes: u64) -> &wgpu::Buffer {
        let bytes = bytes.max(16).next_multiple_of(16);
        self.len = bytes;
        let fits = self.buffer.as_ref().is_some_and(|b| b.size() >= bytes);
        if !fits {
            self.buffer = Some(gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.name),
                size: bytes.next_power_of_two(),
                usage: self.usage,
                mapped_at_creation: false,
            }));
        }
        self.buffer.as_ref().expect("reserved above")
    }

    fn upload(&mut self, gpu: &Gpu, data: &[u8]) {
        let buffer = self.reserve(gpu, data.len() as u64);
        if !data.is_empty() {
            gpu.queue.write_buffer(buffer, 0, data);
        }
    }

    fn binding(&self, index: u32) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding: index,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: self.buffer.as_ref().expect("uploaded before binding"),
                offset: 0,
                size: NonZeroU64::new(self.len),
            }),
        }
    }
}

/// What the last [`GpuBatch::draw`] put in the layers buffer.
struct Drawn {
    /// Per canvas: its size and the global index of its first glyph.
    canvases: Vec<(u32, usize, usize)>,
}

/// Buffers for drawing and differentiating many canvases at once.
pub struct GpuBatch {
    gpu: Arc<Gpu>,
    lines: Slot,
    glyphs: Slot,
    tiles: Slot,
    canvases: Slot,
    layer_of: Slot,
    layers: Slot,
    union: Slot,
    segments: Slot,
    segment_glyph: Slot,
    glyph_edges: Slot,
    canvas_edges: Slot,
    pairs: Slot,
    pixel_grad: Slot,
    grads: Slot,
    readback: Slot,
    drawn: Option<Drawn>,
}

impl GpuBatch {
    pub fn new(gpu: Arc<Gpu>) -> GpuBatch {
        use wgpu::BufferUsages as U;
        let input = U::STORAGE | U::COPY_DST;
        let output = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        GpuBatch {
            gpu,
            lines: Slot::new("lines", input),
            glyphs: Slot::new("glyphs", input),
            tiles: Slot::new("tiles", input),
            canvases: Slot::new("canvases", input),
            layer_of: Slot::new("layer_of", input),
            layers: Slot::new("layers", output),
            union: Slot::new("union", output),
            segments: Slot::new("segments", input),
            segment_glyph: Slot::new("segment_glyph", input),
            glyph_edges: Slot::new("glyph_edges", input),
            canvas_edges: Slot::new("canvas_edges", input),
            pairs: Slot::new("pairs", input),
            pixel_grad: Slot::new("pixel_grad", input),
            grads: Slot::new("grads", output),
            readback: Slot::new("readback", U::MAP_READ | U::COPY_DST),
            drawn: None,
        }
    }

    pub fn gpu(&self) -> &Arc<Gpu> {
        &self.gpu
    }

    /// Draws every canvas's glyphs and union into its raster, in one submission.
    pub fn draw(&mut self, canvases: &mut [Canvas]) -> Result<(), GpuError> {
        self.gpu.check()?;
        self.drawn = None;
        let mut lines: Vec<[f32; 4]> = Vec::new();
        let mut glyphs = Vec::new();
        let mut tiles = Vec::new();
        let mut canvas_info = Vec::new();
        let mut layer_of = Vec::new();
        let mut boxes = Vec::new();
        let (mut words, mut pixels) = (0u32, 0u32);
        for (outlines, raster) in canvases.iter() {
            let size = raster.size();
            if !size.is_multiple_of(4) || outlines.len() != raster.glyph_count() {
                return Err(GpuError::Unsupported(format!("{size}² with {} glyphs", outlines.len())));
            }
            canvas_info.push(CanvasDraw {
                size,
                glyph_start: glyphs.len() as u32,
                glyph_count: outlines.len() as u32,
                pixels,
            });
            pixels += size * size;
            for o in outlines.iter() {
                let b = PixelBox::of(o.bbox(), size);
                let start = lines.len() as u32;
                if !b.is_empty() {
                    flatten(o, &mut lines);
                }
                let g = glyphs.len() as u32;
                glyphs.push(GlyphDraw {
                    line_start: start,
                    line_count: lines.len() as u32 - start,
                    layer: words,
                    size,
                    bbox: [b.x0, b.y0, b.x1, b.y1],
                });
                if !b.is_empty() {
                    for y in (b.y0 / TILE * TILE..b.y1).step_by(TILE as usize) {
                        for x in (b.x0 / TILE * TILE..b.x1).step_by(TILE as usize) {
                            tiles.push(Tile { glyph: g, x, y, pad: 0 });
                        }
                    }
                }
                layer_of.push(words);
                boxes.push(b);
                words += size * size / 4;
            }
        }
        let gpu = self.gpu.clone();
        self.lines.upload(&gpu, bytemuck::cast_slice(&lines));
        self.glyphs.upload(&gpu, bytemuck::cast_slice(&glyphs));
        self.tiles.upload(&gpu, bytemuck::cast_slice(&tiles));
        self.canvases.upload(&gpu, bytemuck::cast_slice(&canvas_info));
        self.layer_of.upload(&gpu, bytemuck::cast_slice(&layer_of));
        let layer_bytes = words as u64 * 4;
        let union_bytes = pixels as u64 * 4;
        self.layers.reserve(&gpu, layer_bytes);
        self.union.reserve(&gpu, union_bytes);
        self.readback.reserve(&gpu, layer_bytes + union_bytes);

        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.clear_buffer(self.layers.buffer.as_ref().expect("reserved"), 0, Some(layer_bytes.max(16)));
        if !tiles.is_empty() {
            let layout = gpu.coverage.get_bind_group_layout(0);
            let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("coverage"),
                layout: &layout,
                entries: &[
                    self.lines.binding(0),
                    self.glyphs.binding(1),
                    self.tiles.binding(2),
                    self.layers.binding(3),
                ],
            });
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&gpu.coverage);
            pass.set_bind_group(0, &bind, &[]);
            let (x, y) = grid(tiles.len() as u32);
            pass.dispatch_workgroups(x, y, 1);
        }
        {
            let layout = gpu.union.get_bind_group_layout(0);
            let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("union"),
                layout: &layout,
                entries: &[
                    self.canvases.binding(0),
                    self.layer_of.binding(1),
                    self.layers.binding(2),
                    self.union.binding(3),
                ],
            });
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&gpu.union);
            pass.set_bind_group(0, &bind, &[]);
            let most = canvas_info.iter().map(|c| c.size * c.size).max().unwrap_or(0);
            pass.dispatch_workgroups(most.div_ceil(256), canvas_info.len() as u32, 1);
        }
        let readback = self.readback.buffer.as_ref().expect("reserved");
        enc.copy_buffer_to_buffer(self.layers.buffer.as_ref().expect("reserved"), 0, readback, 0, layer_bytes);
        enc.copy_buffer_to_buffer(self.union.buffer.as_ref().expect("reserved"), 0, readback, layer_bytes, union_bytes);
        let data = read(&gpu, enc, readback, layer_bytes + union_bytes)?;
        let (layer_data, union_data) = data.split_at(layer_bytes as usize);
        let union_data: &[f32] = bytemuck::cast_slice(union_data);
        let mut g = 0;
        for ((_, raster), c) in canvases.iter_mut().zip(&canvas_info) {
            let n = (c.size * c.size) as usize;
            for i in 0..c.glyph_count as usize {
                let at = layer_of[g] as usize * 4;
                raster.load_layer(i, boxes[g], &layer_data[at..at + n]);
                g += 1;
            }
            raster.load_union(&union_data[c.pixels as usize..c.pixels as usize + n]);
        }
        drop(data);
        readback.unmap();
        self.drawn = Some(Drawn {
            canvases: canvas_info.iter().map(|c| (c.size, c.glyph_start as usize, c.glyph_count as usize)).collect(),
        });
        Ok(())
    }

    /// Adds each canvas's edge-sampled gradient into its `grads` (one list
    /// per glyph, one entry per segment), in one submission. The canvases
    /// are the ones the last [`GpuBatch::draw`] drew, in the same order.
    pub fn backward(&mut self, jobs: &mut [Backward]) -> Result<(), GpuError> {
        self.gpu.check()?;
        let drawn = self.drawn.as_ref().ok_or_else(|| GpuError::Unsupported("backward before draw".into()))?;
        if drawn.canvases.len() != jobs.len() {
            return Err(GpuError::Unsupported("backward on other canvases than drawn".into()));
        }
        let mut segments: Vec<[f32; 8]> = Vec::new();
        let mut segment_glyph = Vec::new();
        let mut glyph_edges = Vec::new();
        let mut canvas_edges = Vec::new();
        let mut pairs = Vec::new();
        let mut pixel_grad: Vec<f32> = Vec::new();
        for ((outlines, field, _), &(size, start, count)) in jobs.iter().zip(&drawn.canvases) {
            let n = (size * size) as usize;
            if outlines.len() != count || field.pixel_grad.len() != n {
                return Err(GpuError::Unsupported("backward on other canvases than drawn".into()));
            }
            canvas_edges.push(CanvasEdge {
                size,
                glyph_start: start as u32,
                glyph_count: count as u32,
                pixels: pixel_grad.len() as u32,
                outside: field.outside,
                spacing: field.spacing,
                pair_weight: field.pair_weight,
                pad: 0,
            });
            pixel_grad.extend_from_slice(field.pixel_grad);
            for (i, o) in outlines.iter().enumerate() {
                let own = field.pairs_of(i);
                glyph_edges.push(GlyphEdge {
                    canvas: canvas_edges.len() as u32 - 1,
                    pair_start: pairs.len() as u32,
                    pair_count: own.len() as u32,
                    pad: 0,
                });
                pairs.extend(own.iter().map(|p| Pair { other: (start + p.other) as u32, c1: p.c1, c0: p.c0, pad: 0 }));
                for s in o.contours.iter().flat_map(|c| &c.segments) {
                    let [a, b, c, d] = s.0;
                    segments.push([a.x, a.y, b.x, b.y, c.x, c.y, d.x, d.y]);
                    segment_glyph.push((start + i) as u32);
                }
            }
        }
        if pairs.is_empty() {
            pairs.push(Pair { other: 0, c1: 0.0, c0: 0.0, pad: 0 });
        }
        if segments.is_empty() {
            return Ok(());
        }
        let gpu = self.gpu.clone();
        self.segments.upload(&gpu, bytemuck::cast_slice(&segments));
        self.segment_glyph.upload(&gpu, bytemuck::cast_slice(&segment_glyph));
        self.glyph_edges.upload(&gpu, bytemuck::cast_slice(&glyph_edges));
        self.canvas_edges.upload(&gpu, bytemuck::cast_slice(&canvas_edges));
        self.pairs.upload(&gpu, bytemuck::cast_slice(&pairs));
        self.pixel_grad.upload(&gpu, bytemuck::cast_slice(&pixel_grad));
        let grad_bytes = segments.len() as u64 * 32;
        self.grads.reserve(&gpu, grad_bytes);
        self.readback.reserve(&gpu, grad_bytes);

        let mut enc = gpu.device.create_command_encoder(&Default::default());
        {
            let layout = gpu.edge.get_bind_group_layout(0);
            let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("edge"),
                layout: &layout,
                entries: &[
                    self.segments.binding(0),
                    self.segment_glyph.binding(1),
                    self.glyph_edges.binding(2),
                    self.canvas_edges.binding(3),
                    self.pairs.binding(4),
                    self.layer_of.binding(5),
                    self.layers.binding(6),
                    self.pixel_grad.binding(7),
                    self.grads.binding(8),
                ],
            });
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&gpu.edge);
            pass.set_bind_group(0, &bind, &[]);
            let (x, y) = grid((segments.len() as u32).div_ceil(64));
            pass.dispatch_workgroups(x, y, 1);
        }
        let readback = self.readback.buffer.as_ref().expect("reserved");
        enc.copy_buffer_to_buffer(self.grads.buffer.as_ref().expect("reserved"), 0, readback, 0, grad_bytes);
        let data = read(&gpu, enc, readback, grad_bytes)?;
        let values: &[[f32; 8]] = bytemuck::cast_slice(&data);
        let mut k = 0;
        for (outlines, _, grads) in jobs.iter_mut() {
            for (o, g) in outlines.iter().zip(grads.iter_mut()) {
                for dst in g.iter_mut().take(o.segment_count()) {
                    let v = values[k];
                    for (j, p) in dst.iter_mut().enumerate() {
                        p.x += v[2 * j];
                        p.y += v[2 * j + 1];
                    }
                    k += 1;
                }
            }
        }
        drop(data);
        readback.unmap();
        Ok(())
    }
}

/// Workgroups for `n` along x, wrapping into y past the per-axis limit.
fn grid(n: u32) -> (u32, u32) {
    if n <= MAX_GROUPS { (n.max(1), 1) } else { (MAX_GROUPS, n.div_ceil(MAX_GROUPS)) }
}

/// Submits `enc`, waits and maps the first `bytes` of `readback`.
fn read(
    gpu: &Gpu,
    enc: wgpu::CommandEncoder,
    readback: &wgpu::Buffer,
    bytes: u64,
) -> Result<wgpu::BufferView, GpuError> {
    let submission = gpu.queue.submit([enc.finish()]);
    let slice = readback.slice(..bytes.max(4));
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.wait(submission)?;
    match rx.recv_timeout(super::GPU_TIMEOUT) {
        Ok(Ok(())) => slice.get_mapped_range().map_err(|e| GpuError::Lost(e.to_string())),
        Ok(Err(e)) => Err(GpuError::Lost(e.to_string())),
        Err(_) => Err(GpuError::Timeout(super::GPU_TIMEOUT)),
    }
}
