//! The renderer the engine calls: a CPU [`Raster`] the losses read, drawn
//! and differentiated on the GPU when the backend asks for one, and on the
//! CPU otherwise or as soon as the GPU fails (inside the same task).

use super::field::{UnionField, backward_cpu};
use super::gpu::{Gpu, GpuBatch, GpuError};
use super::{Backend, Raster, SegmentGrad};
use crate::geom::Outline;
use std::sync::Arc;

/// Draws glyphs into a [`Raster`] and takes the edge-sampled gradient of a
/// [`UnionField`] on them, on whichever backend it was built for.
pub struct Renderer {
    raster: Raster,
    gpu: Option<GpuBatch>,
    /// What ran, as results record it: `cpu`, `wgpu: <adapter>`, or `cpu`
    /// with why the GPU was not used when one was asked for.
    label: String,
}

impl Renderer {
    /// A renderer for `glyphs` glyphs on a `size`² canvas. `Auto` and
    /// `Wgpu` share the process's device; without one they draw on the CPU.
    pub fn new(backend: Backend, size: u32, glyphs: usize) -> Renderer {
        match backend {
            Backend::Cpu => Renderer::cpu(size, glyphs),
            Backend::Auto | Backend::Wgpu => match Gpu::shared(backend) {
                Ok(gpu) => Renderer::on(gpu, size, glyphs),
                Err(GpuError::NoAdapter(_)) if backend == Backend::Auto => Renderer::cpu(size, glyphs),
                Err(e) => {
                    let mut r = Renderer::cpu(size, glyphs);
                    r.label = format!("cpu (wgpu unavailable: {e})");
                    r
                }
            },
        }
    }

    pub fn cpu(size: u32, glyphs: usize) -> Renderer {
        Renderer { raster: Raster::new(size, glyphs), gpu: None, label: "cpu".into() }
    }

    /// A renderer on `gpu` (a canvas the GPU passes cannot take is drawn on the CPU).
    pub fn on(gpu: Arc<Gpu>, size: u32, glyphs: usize) -> Renderer {
        let mut r = Renderer::cpu(size, glyphs);
        if size.is_multiple_of(4) {
            r.label = gpu.label();
            r.gpu = Some(GpuBatch::new(gpu));
        }
        r
    }

    /// `cpu`, `wgpu: <adapter>`, or why it is on the CPU after all.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// Whether the next draw runs on the GPU.
    pub fn on_gpu(&self) -> bool {
        self.gpu.is_some()
    }

    pub fn raster(&self) -> &Raster {
        &self.raster
    }

    pub fn size(&self) -> u32 {
        self.raster.size()
    }

    /// Renders every glyph and their union (see [`Raster::draw`]).
    pub fn draw(&mut self, outlines: &[Outline]) {
        if let Some(batch) = &mut self.gpu {
            match batch.draw(&mut [(outlines, &mut self.raster)]) {
                Ok(()) => return,
                Err(e) => self.fall_back(e),
            }
        }
        self.raster.draw(outlines);
    }

    /// Adds `∮ g (∂p/∂P · n) ds` of `field` into `grads[i]` for every glyph,
    /// on the outlines last drawn.
    pub fn backward(&mut self, outlines: &[Outline], field: &UnionField, grads: &mut [Vec<SegmentGrad>]) {
        if let Some(batch) = &mut self.gpu {
            match batch.backward(&mut [(outlines, field, grads)]) {
                Ok(()) => return,
                Err(e) => self.fall_back(e),
            }
        }
        backward_cpu(&self.raster, outlines, field, grads);
    }

    fn fall_back(&mut self, e: GpuError) {
        self.gpu = None;
        self.label = format!("cpu (fell back from {}: {e})", self.label);
    }
}
