//! The global level's parameters: per unit (a glyph, or a group of adjacent
//! glyphs) a translation `t`, a scale `s` and a Coons lattice `C`, mapping a
//! rest point with lattice weights `w` to `t + s · Σ w_k C_k`. Everything is
//! linear in `t` and `C`, so backpropagation is a weighted scatter.

use crate::geom::{LATTICE_POINTS, Lattice, Rect, Vec2, lattice_apply};

/// Floats per unit: t (2), s (1), C (24).
pub(crate) const UNIT_PARAMS: usize = 3 + 2 * LATTICE_POINTS;

/// A rest point bound to its unit's lattice, or blended between two units'
/// lattices (a joined run of letters with one unit per letter: near a join
/// its outline follows both letters, so the join stays whole).
#[derive(Clone, Copy, Debug)]
pub struct Bound {
    pub unit: u32,
    pub w: [f32; LATTICE_POINTS],
    /// The second unit, its lattice weights and its share (the first unit
    /// has the rest).
    pub blend: Option<(u32, [f32; LATTICE_POINTS], f32)>,
}

#[derive(Clone, Debug)]
pub struct Deformation {
    /// The units' rest boxes (canvas pixels, relative to the unit's centre).
    rests: Vec<Rect>,
    pub params: Vec<f32>,
    pub lr: Vec<f32>,
}

/// Learning rates in canvas pixels (scaled to the canvas size) and in scale units.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct LearningRates {
    pub translation: f32,
    pub scale: f32,
    pub lattice: f32,
}

impl Default for LearningRates {
    fn default() -> Self {
        LearningRates { translation: 0.5, scale: 0.004, lattice: 0.35 }
    }
}

impl Deformation {
    /// Units with rest boxes `boxes` (canvas pixels); `canvas` scales the
    /// pixel learning rates so results do not depend on resolution.
    pub fn new(boxes: &[Rect], rates: LearningRates, canvas: u32) -> Deformation {
        let px = canvas as f32 / 256.0;
        let mut params = Vec::with_capacity(boxes.len() * UNIT_PARAMS);
        let mut lr = Vec::with_capacity(boxes.len() * UNIT_PARAMS);
        let mut rests = Vec::with_capacity(boxes.len());
        for b in boxes {
            let c = b.center();
            let rest = Rect { min: b.min - c, max: b.max - c };
            params.extend([c.x, c.y, 1.0]);
            lr.extend([rates.translation * px, rates.translation * px, rates.scale]);
            for p in Lattice::identity(rest).points {
                params.extend([p.x, p.y]);
                lr.extend([rates.lattice * px; 2]);
            }
            rests.push(rest);
        }
        Deformation { rests, params, lr }
    }

    pub fn units(&self) -> usize {
        self.rests.len()
    }

    /// Binds a rest point (canvas pixels) of `unit` to its lattice.
    pub fn bind(&self, unit: usize, p: Vec2) -> Bound {
        let r = &self.rests[unit];
        let c = Vec2::new(self.params[unit * UNIT_PARAMS], self.params[unit * UNIT_PARAMS + 1]);
        let uv = (p - c - r.min) / r.size().max(Vec2::splat(1e-3));
        Bound { unit: unit as u32, w: Lattice::weights(uv), blend: None }
    }

    /// Binds a rest point to the units `shares` (unit, share; shares summing
    /// to 1): the two largest, renormalised.
    pub fn bind_blended(&self, shares: &[(usize, f32)], p: Vec2) -> Bound {
        let mut s: Vec<(usize, f32)> = shares.iter().copied().filter(|x| x.1 > 0.0).collect();
        s.sort_by(|a, b| b.1.total_cmp(&a.1));
        let Some(&(first, a)) = s.first() else { return self.bind(0, p) };
        let mut b = self.bind(first, p);
        if let Some(&(second, c)) = s.get(1) {
            let share = c / (a + c);
            b.blend = Some((second as u32, self.bind(second, p).w, share));
        }
        b
    }

    fn lattice(&self, unit: usize) -> [Vec2; LATTICE_POINTS] {
        let o = unit * UNIT_PARAMS + 3;
        std::array::from_fn(|k| Vec2::new(self.params[o + 2 * k], self.params[o + 2 * k + 1]))
    }

    /// Every unit's lattice in canvas coordinates, for drawing.
    pub fn lattices(&self) -> Vec<Lattice> {
        (0..self.units())
            .map(|u| {
                let (t, s) = self.rigid(u);
                Lattice { points: self.lattice(u).map(|p| t + p * s) }
            })
            .collect()
    }

    fn rigid(&self, unit: usize) -> (Vec2, f32) {
        let o = unit * UNIT_PARAMS;
        (Vec2::new(self.params[o], self.params[o + 1]), self.params[o + 2])
    }

    /// The deformed positions of `bounds`, written into `out`.
    pub fn apply(&self, bounds: &[Bound], out: &mut Vec<Vec2>) {
        let lattices: Vec<_> = (0..self.units()).map(|u| (self.rigid(u), self.lattice(u))).collect();
        out.clear();
        let at = |u: u32, w: &[f32; LATTICE_POINTS]| {
            let ((t, s), c) = &lattices[u as usize];
            *t + lattice_apply(c, w) * *s
        };
        out.extend(bounds.iter().map(|b| match &b.blend {
            None => at(b.unit, &b.w),
            Some((u, w, share)) => at(b.unit, &b.w) * (1.0 - share) + at(*u, w) * *share,
        }));
    }

    /// Scatters `∂L/∂p` of every bound point into `grad` (same layout as params).
    pub fn backprop(&self, bounds: &[Bound], g: &[Vec2], grad: &mut [f32]) {
        let lattices: Vec<_> = (0..self.units()).map(|u| (self.rigid(u), self.lattice(u))).collect();
        let mut scatter = |u: usize, w: &[f32; LATTICE_POINTS], gp: Vec2| {
            let ((_, s), c) = &lattices[u];
            let o = u * UNIT_PARAMS;
            grad[o] += gp.x;
            grad[o + 1] += gp.y;
            grad[o + 2] += gp.dot(lattice_apply(c, w));
            for k in 0..LATTICE_POINTS {
                let f = *s * w[k];
                grad[o + 3 + 2 * k] += f * gp.x;
                grad[o + 4 + 2 * k] += f * gp.y;
            }
        };
        for (b, &gp) in bounds.iter().zip(g) {
            if gp == Vec2::ZERO {
                continue;
            }
            match &b.blend {
                None => scatter(b.unit as usize, &b.w, gp),
                Some((u, w, share)) => {
                    scatter(b.unit as usize, &b.w, gp * (1.0 - share));
                    scatter(*u as usize, w, gp * *share);
                }
            }
        }
    }

    /// Keeps scales in a sane band after a step.
    pub fn clamp(&mut self, lo: f32, hi: f32) {
        for u in 0..self.units() {
            let s = &mut self.params[u * UNIT_PARAMS + 2];
            *s = s.clamp(lo, hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn starts_as_identity_and_backprop_matches_finite_differences() {
        let boxes = [Rect { min: Vec2::new(10.0, 10.0), max: Vec2::new(40.0, 50.0) }];
        let mut d = Deformation::new(&boxes, LearningRates::default(), 256);
        let pts = [Vec2::new(12.0, 20.0), Vec2::new(33.0, 41.0), Vec2::new(25.0, 12.0)];
        let bounds: Vec<Bound> = pts.iter().map(|&p| d.bind(0, p)).collect();
        let mut out = Vec::new();
        d.apply(&bounds, &mut out);
        for (a, b) in out.iter().zip(&pts) {
            assert!(a.distance(*b) < 1e-3);
        }
        // Perturb so the scale is not 1 and the lattice not the identity.
        for (i, p) in d.params.iter_mut().enumerate() {
            *p += 0.37 * ((i * 7919 % 13) as f32 - 6.0) / 6.0;
        }
        let upstream = [Vec2::new(0.3, -1.2), Vec2::new(0.8, 0.5), Vec2::new(-0.4, 0.9)];
        let loss = |d: &Deformation| {
            let mut o = Vec::new();
            d.apply(&bounds, &mut o);
            o.iter().zip(&upstream).map(|(p, g)| p.dot(*g) as f64).sum::<f64>()
        };
        let mut grad = vec![0.0f32; d.params.len()];
        d.backprop(&bounds, &upstream, &mut grad);
        let x: Vec<f64> = d.params.iter().map(|&v| v as f64).collect();
        // The map is bilinear in (s, C): central differences are exact up to rounding.
        let num = fd::gradient(&x, 0.1, |x| {
            let mut e = d.clone();
            e.params = x.iter().map(|&v| v as f32).collect();
            loss(&e)
        });
        let grad: Vec<f64> = grad.iter().map(|&v| v as f64).collect();
        fd::assert_close(&grad, &num, 1e-2, 1e-2);
    }

    #[test]
    fn a_blended_point_follows_both_units_and_backprops() {
        let boxes = [
            Rect { min: Vec2::new(10.0, 10.0), max: Vec2::new(40.0, 50.0) },
            Rect { min: Vec2::new(38.0, 12.0), max: Vec2::new(70.0, 48.0) },
        ];
        let mut d = Deformation::new(&boxes, LearningRates::default(), 256);
        let p = Vec2::new(39.0, 30.0);
        let b = d.bind_blended(&[(0, 0.7), (1, 0.3)], p);
        assert_eq!(b.unit, 0);
        assert!((b.blend.unwrap().2 - 0.3).abs() < 1e-6);
        let mut out = Vec::new();
        d.apply(&[b], &mut out);
        assert!(out[0].distance(p) < 1e-3, "identity at rest");
        // Moving unit 1 by (10, 0) moves the point by its share.
        d.params[UNIT_PARAMS] += 10.0;
        d.apply(&[b], &mut out);
        assert!(out[0].distance(p + Vec2::new(3.0, 0.0)) < 1e-3, "{:?}", out[0]);
        for (i, v) in d.params.iter_mut().enumerate() {
            *v += 0.29 * ((i * 104729 % 11) as f32 - 5.0) / 5.0;
        }
        let up = [Vec2::new(0.6, -0.9)];
        let bounds = [b];
        let mut grad = vec![0.0f32; d.params.len()];
        d.backprop(&bounds, &up, &mut grad);
        let x: Vec<f64> = d.params.iter().map(|&v| v as f64).collect();
        let num = fd::gradient(&x, 0.1, |x| {
            let mut e = d.clone();
            e.params = x.iter().map(|&v| v as f32).collect();
            let mut o = Vec::new();
            e.apply(&bounds, &mut o);
            o[0].dot(up[0]) as f64
        });
        let grad: Vec<f64> = grad.iter().map(|&v| v as f64).collect();
        fd::assert_close(&grad, &num, 1e-2, 1e-2);
    }
}
