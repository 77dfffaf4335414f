//! Loss terms, one per file, each returning its value and writing its
//! analytic gradient. [`GlobalWeights::paper`] has the paper's weights; the
//! defaults differ (see [`GlobalWeights`] and `docs/method.md`).

mod balance;
mod fill;
mod gap;
mod interleave;
mod jacobian;
mod order;
mod overlap;
mod parts;
mod tone;
mod uniformity;
mod upright;

pub use balance::{aspect, log_aspect, log_scale, size_balance};
pub use fill::fill;
pub use gap::gap;
pub use interleave::{CELL_MARGIN, CELL_TEMPERATURE, CellPair, cells, penetration};
pub use jacobian::{FaceRest, jacobian};
pub use order::order;
pub use overlap::{PairOverlap, overlap};
pub use parts::part_balance;
pub use tone::Tone;
pub use uniformity::{area_bounds, uniformity};
pub use upright::{mean_lean, mean_rotation, rotation, upright};

/// `L_glob = L_fill + λ_ord L_ord + λ_pix L_pix + λ_Jac L_Jac`, with
/// `L_pix = λ_uni · uniformity + λ_over · overlap` (the paper has λ_uni = 1).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct GlobalWeights {
    pub order: f32,
    pub pix: f32,
    pub uniformity: f32,
    pub overlap: f32,
    pub jacobian: f32,
    pub flip: f32,
    /// Weight of [`area_bounds`] (not in the paper; see there).
    pub bounds: f32,
    pub area_min: f32,
    pub area_max: f32,
    /// Weight of [`upright`] (not in the paper) and the turn, in degrees, a
    /// glyph may take before it costs. `None` takes the per-script default
    /// ([`upright_weight`]).
    pub upright: Option<f32>,
    pub upright_free_deg: Option<f32>,
    /// Weight of [`size_balance`] (not in the paper) and the factor by which a
    /// glyph's linear scale may differ from the word's mean before it costs.
    pub size: f32,
    pub size_free: f32,
    /// Weight of [`aspect`] (not in the paper) and the factor by which a glyph
    /// may grow wider or narrower than designed before it costs.
    pub aspect: f32,
    pub aspect_free: f32,
    /// Weight of the part balance (not in the paper; see [`part_balance`])
    /// and the factor by which a face of a glyph's mesh may zoom against
    /// the glyph's mean before it costs.
    pub parts: f32,
    pub parts_free: f32,
    /// Weight of [`gap`] (not in the paper; off by default: on the tuning
    /// subset it kept く and だ apart but cost tesseract reads, see
    /// `docs/method.md`) and the gap, pixels at 256², under which
    /// neighbouring glyphs' outlines cost.
    pub gap: f32,
    pub gap_px: f32,
    /// Weight of [`cells`] (not in the paper): neighbours do not slide into
    /// each other along the row beyond what the typeset word does. `None`
    /// takes the per-script default ([`cell_weight`]).
    pub cells: Option<f32>,
    /// λ_out of [`fill`]: ink on the background costs this much more (not
    /// in the paper; off by default: the hull IoU rose and tesseract read
    /// less on the tuning subset and on held-out words, see `docs/method.md`).
    pub outside: f32,
    /// Weight of the tone term (not in the paper; see [`Tone`]): each glyph's
    /// blurred ink stays where its start puts it inside the glyph's box; and
    /// the tone error a glyph may reach before it costs. `None` takes the
    /// per-script default ([`tone_weight`]).
    pub tone: Option<f32>,
    pub tone_free: f32,
}

impl GlobalWeights {
    /// The paper's weights exactly (and no area bounds).
    pub fn paper() -> Self {
        GlobalWeights {
            order: 2.0,
            pix: 0.002,
            uniformity: 1.0,
            overlap: 3000.0,
            jacobian: 0.02,
            flip: 100.0,
            bounds: 0.0,
            area_min: 0.3,
            area_max: 3.0,
            upright: Some(0.0),
            upright_free_deg: Some(15.0),
            size: 0.0,
            size_free: 1.15,
            aspect: 0.0,
            aspect_free: 1.5,
            parts: 0.0,
            parts_free: 1.3,
            gap: 0.0,
            gap_px: 4.0,
            cells: Some(0.0),
            outside: 0.0,
            tone: Some(0.0),
            tone_free: 0.0,
        }
    }
}

/// The defaults keep the paper's structure and its order, pixel and flip
/// weights, but strengthen three terms: with the paper's values our glyphs
/// inflated into touching blobs (area ratios up to 8, counters closed; see
/// the engine issue's note), so area uniformity (×100), overlap (×10) and
/// the Jacobian (×25) weigh more, and area ratios are held in bounds.
/// The size balance (weight 20, free within 1.15×) keeps a glyph the fill
/// would starve near the word's size; the aspect term is off by default: at
/// weight 3 within 1.5× it cost 0.015 hull IoU on the default suite (see
/// `docs/method.md`). The part balance (weight 30, free within 1.3×) keeps
/// each part of a glyph at the glyph's zoom: no dot blown into a disc, no
/// bowl into a blob, no counter squeezed shut.
impl Default for GlobalWeights {
    fn default() -> Self {
        GlobalWeights {
            uniformity: 100.0,
            overlap: 30000.0,
            jacobian: 0.5,
            bounds: 1.0,
            area_min: 0.45,
            area_max: 2.6,
            upright: None,
            upright_free_deg: None,
            size: 20.0,
            size_free: 1.15,
            parts: 30.0,
            cells: None,
            tone: None,
            ..Self::paper()
        }
    }
}

/// The upright term's weight and free turn (degrees) by script: 20 beyond
/// 5° for Korean, 2 beyond 15° elsewhere. Korean has no reader in the
/// ranking, and its tilted syllables (낙 of 낙타 at 16°) read worse by
/// tesseract and by eye; held upright, tesseract's character accuracy rose
/// on the suite's and on held-out Korean words at the same hull IoU, while
/// on the other scripts it read less (see `docs/method.md`).
pub fn upright_weight(script: crate::text::Script) -> (f32, f32) {
    use crate::text::Script;
    match script {
        Script::Korean => (20.0, 5.0),
        _ => (2.0, 15.0),
    }
}

/// λ_tone by script: 10 for Korean and Arabic, 0 elsewhere. No reader in
/// the ranking protects a Korean or Arabic word, and the fill swelled their
/// strokes into blobs; held to their tone, tesseract's character accuracy
/// rose from 0.45 to 0.67 on the suite's and from 0.30 to 0.74 on held-out
/// words, for 0.05–0.09 of their hull IoU. Where the ranking reads the word
/// (Latin, Chinese, Japanese) the term cost hull and PP-OCR already read
/// every final (see `docs/method.md`).
pub fn tone_weight(script: crate::text::Script) -> f32 {
    use crate::text::Script;
    match script {
        Script::Korean | Script::Arabic => 10.0,
        _ => 0.0,
    }
}

/// λ_cell by script: 30 where the ranking reads the word back (Latin,
/// Chinese, Japanese); 0 for Korean and Arabic, whose runs the term moved
/// for less hull and fewer tesseract reads on the tuning subset and the
/// held-out words (see `docs/method.md`).
pub fn cell_weight(script: crate::text::Script) -> f32 {
    use crate::text::Script;
    match script {
        Script::Latin | Script::Chinese | Script::Japanese => 30.0,
        _ => 0.0,
    }
}

#[cfg(test)]
pub(crate) mod fd {
    //! Central finite differences for the gradient tests, and outlines'
    //! control points as their variables.

    use crate::geom::{Outline, Vec2};

    /// Relative error `|a − b| / max(|a|, |b|, floor)` of every component,
    /// asserting each is below `tol`.
    pub(crate) fn assert_close(analytic: &[f64], numeric: &[f64], tol: f64, floor: f64) {
        assert_eq!(analytic.len(), numeric.len());
        for (i, (a, n)) in analytic.iter().zip(numeric).enumerate() {
            let err = (a - n).abs() / a.abs().max(n.abs()).max(floor);
            assert!(err < tol, "component {i}: analytic {a} vs numeric {n} (rel. error {err:.2e})");
        }
    }

    /// The variables of `outlines`: their distinct control points (a
    /// segment's end is the next segment's start, as in every outline the
    /// engine builds).
    pub(crate) fn params(outlines: &[Outline]) -> Vec<f64> {
        let mut x = Vec::new();
        for o in outlines {
            for c in &o.contours {
                for s in &c.segments {
                    x.extend(s.0[..3].iter().flat_map(|p| [p.x as f64, p.y as f64]));
                }
            }
        }
        x
    }

    /// `template` with its variables set to `x` (see [`params`]).
    pub(crate) fn with_params(template: &[Outline], x: &[f64]) -> Vec<Outline> {
        let mut k = 0;
        template
            .iter()
            .map(|o| {
                let mut o = o.clone();
                for c in &mut o.contours {
                    for s in &mut c.segments {
                        for p in &mut s.0[..3] {
                            *p = Vec2::new(x[k] as f32, x[k + 1] as f32);
                            k += 2;
                        }
                    }
                    let n = c.segments.len();
                    for i in 0..n {
                        c.segments[i].0[3] = c.segments[(i + 1) % n].0[0];
                    }
                }
                o
            })
            .collect()
    }

    /// A per-segment gradient of `o` on its variables: each segment's end
    /// gradient folded into the next segment's start.
    pub(crate) fn fold(o: &Outline, g: &[[Vec2; 4]]) -> Vec<f64> {
        let mut out = Vec::new();
        let mut base = 0;
        for c in &o.contours {
            let n = c.segments.len();
            for i in 0..n {
                let prev = &g[base + (i + n - 1) % n];
                let s = &g[base + i];
                let p0 = s[0] + prev[3];
                for p in [p0, s[1], s[2]] {
                    out.extend([p.x as f64, p.y as f64]);
                }
            }
            base += n;
        }
        out
    }

    /// Central differences of `f` at `x` with step `h`.
    pub(crate) fn gradient(x: &[f64], h: f64, mut f: impl FnMut(&[f64]) -> f64) -> Vec<f64> {
        let mut xs = x.to_vec();
        (0..x.len())
            .map(|i| {
                xs[i] = x[i] + h;
                let a = f(&xs);
                xs[i] = x[i] - h;
                let b = f(&xs);
                xs[i] = x[i];
                (a - b) / (2.0 * h)
            })
            .collect()
    }
}
