//! Adam, with a learning rate per parameter (translations move in pixels,
//! scales in ratios: they need different steps).

#[derive(Clone, Debug)]
pub struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    t: i32,
    pub beta1: f32,
    pub beta2: f32,
    pub eps: f32,
}

impl Adam {
    pub fn new(n: usize) -> Adam {
        Adam { m: vec![0.0; n], v: vec![0.0; n], t: 0, beta1: 0.9, beta2: 0.999, eps: 1e-8 }
    }

    /// One step: `x -= lr_scale · lr[i] · m̂ / (√v̂ + ε)`.
    pub fn step(&mut self, x: &mut [f32], grad: &[f32], lr: &[f32], lr_scale: f32) {
        self.t += 1;
        let c1 = 1.0 - self.beta1.powi(self.t);
        let c2 = 1.0 - self.beta2.powi(self.t);
        for i in 0..x.len() {
            let g = grad[i];
            self.m[i] = self.beta1 * self.m[i] + (1.0 - self.beta1) * g;
            self.v[i] = self.beta2 * self.v[i] + (1.0 - self.beta2) * g * g;
            let mh = self.m[i] / c1;
            let vh = self.v[i] / c2;
            x[i] -= lr_scale * lr[i] * mh / (vh.sqrt() + self.eps);
        }
    }

    /// One step whose second moment is shared within each group (the mean of
    /// `g²` over the group): parameters of one group move in proportion to
    /// their gradients instead of each by about `lr`, so a parameter with a
    /// small, noisy gradient stays nearly still.
    pub fn step_grouped(
        &mut self,
        x: &mut [f32],
        grad: &[f32],
        lr: &[f32],
        lr_scale: f32,
        groups: &[std::ops::Range<usize>],
    ) {
        self.t += 1;
        let c1 = 1.0 - self.beta1.powi(self.t);
        let c2 = 1.0 - self.beta2.powi(self.t);
        for r in groups {
            let n = r.len().max(1) as f32;
            let g2 = grad[r.clone()].iter().map(|g| g * g).sum::<f32>() / n;
            for i in r.clone() {
                let g = grad[i];
                self.m[i] = self.beta1 * self.m[i] + (1.0 - self.beta1) * g;
                self.v[i] = self.beta2 * self.v[i] + (1.0 - self.beta2) * g2;
                let mh = self.m[i] / c1;
                let vh = self.v[i] / c2;
                x[i] -= lr_scale * lr[i] * mh / (vh.sqrt() + self.eps);
            }
        }
    }
}

/// The learning-rate factor at `progress` (0 → 1 through the run): a cosine
/// from 1 down to 0.1, so late steps refine instead of overshooting.
///
/// ```
/// use mst::optim::cosine_schedule;
/// assert_eq!(cosine_schedule(0.0), 1.0);
/// assert!((cosine_schedule(1.0) - 0.1).abs() < 1e-6);
/// ```
pub fn cosine_schedule(progress: f32) -> f32 {
    0.1 + 0.9 * 0.5 * (1.0 + (std::f32::consts::PI * progress).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_a_quadratic() {
        let mut x = vec![5.0f32, -3.0];
        let mut opt = Adam::new(2);
        for _ in 0..2000 {
            let g = vec![2.0 * (x[0] - 1.0), 20.0 * (x[1] + 2.0)];
            opt.step(&mut x, &g, &[0.05, 0.05], 1.0);
        }
        assert!((x[0] - 1.0).abs() < 1e-2 && (x[1] + 2.0).abs() < 1e-2, "{x:?}");
    }

    #[test]
    fn a_shared_second_moment_moves_parameters_by_their_gradients() {
        // Per coordinate, a gradient 100× smaller moves as far; shared, 100× less.
        let g = [1.0f32, 0.01];
        let (mut own, mut shared) = (vec![0.0f32; 2], vec![0.0f32; 2]);
        let (mut a, mut b) = (Adam::new(2), Adam::new(2));
        a.step(&mut own, &g, &[0.1, 0.1], 1.0);
        b.step_grouped(&mut shared, &g, &[0.1, 0.1], 1.0, std::slice::from_ref(&(0..2)));
        assert!((own[0] / own[1] - 1.0).abs() < 1e-3, "{own:?}");
        assert!((shared[0] / shared[1] - 100.0).abs() < 0.1, "{shared:?}");
        // Still a minimiser.
        let mut x = vec![5.0f32, -3.0];
        let mut opt = Adam::new(2);
        for _ in 0..3000 {
            let g = vec![2.0 * (x[0] - 1.0), 2.0 * (x[1] + 2.0)];
            opt.step_grouped(&mut x, &g, &[0.05, 0.05], 1.0, std::slice::from_ref(&(0..2)));
        }
        assert!((x[0] - 1.0).abs() < 2e-2 && (x[1] + 2.0).abs() < 2e-2, "{x:?}");
    }
}
