//! The OCR recognizer's feature and gradient graphs through ONNX Runtime.
//!
//! `ocr_features_b{B}.onnx` maps crops `x` [B, 3, 48, W] to the encoder
//! features (the input of the CTC head) and the head's softmax;
//! `ocr_grad_b{B}.onnx` maps `(x, f_ref, adj_loss)` to
//! `loss = mean (feat − f_ref)²` and `adj_x = adj_loss · ∂loss/∂x`. Both are
//! made offline by `deploy/models.sh`, for each batch size B the manifest
//! lists (onnx-ad needs fixed shapes), so a word of two glyphs runs two
//! crops, not six. `ocr_head_adj.onnx` carries a gradient on the head's
//! logits back to the features (the head is one linear map), which the
//! gradient graph then carries to the crops ([`OcrModel::backprop`]).

use super::{ModelError, models_dir, open_session};
use ort::session::Session;
use ort::value::Tensor;
use std::ops::{Deref, DerefMut};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
#[cfg(test)]
use std::sync::atomic::{AtomicUsize, Ordering};

/// Crop height the recognizer reads.
pub const HEIGHT: usize = 48;

/// Channels of the feature tensor [B, W/8, 120].
pub const FEATURE_CHANNELS: usize = 120;

/// The two graphs for one batch size, loaded on first use.
struct Graphs {
    batch: usize,
    files: [String; 2],
    loaded: Option<(Session, Session)>,
}

/// What the graphs read: glyph crops (48 × 48, in batches) or one word's
/// text line (48 × the manifest's line width).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OcrInput {
    Crops,
    Line,
}

/// The OCR graphs of every installed batch size.
pub struct OcrModel {
    dir: PathBuf,
    input: OcrInput,
    /// Ascending batch sizes.
    graphs: Vec<Graphs>,
    /// The head's adjoint graph, loaded on first use.
    head: Option<Session>,
    pub width: usize,
    /// Elements of one crop's feature tensor.
    pub feature_len: usize,
    /// Which load of this process this is.
    #[cfg(test)]
    id: usize,
}

impl OcrModel {
    /// The crop graphs in `dir`.
    pub fn load(dir: &Path) -> Result<OcrModel, ModelError> {
        OcrModel::load_input(dir, OcrInput::Crops)
    }

    pub fn load_input(dir: &Path, input: OcrInput) -> Result<OcrModel, ModelError> {
        let manifest = dir.join("manifest.json");
        let text = std::fs::read_to_string(&manifest).map_err(|_| ModelError::missing(&manifest))?;
        let m: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| ModelError::Runtime(format!("{}: {e}", manifest.display())))?;
        let (width, mut batches) = match input {
            OcrInput::Crops => (
                m["ocr"]["width"].as_u64().map(|v| v as usize),
                m["ocr"]["batches"]
                    .as_array()
                    .map(|b| b.iter().filter_map(|v| v.as_u64()).map(|v| v as usize).filter(|&v| v > 0).collect())
                    .unwrap_or_default(),
            ),
            OcrInput::Line => (m["ocr"]["line"]["width"].as_u64().map(|v| v as usize), vec![1]),
        };
        batches.sort_unstable();
        batches.dedup();
        let Some(width) = width.filter(|_| !batches.is_empty()) else {
            return Err(ModelError::Runtime(format!(
                "{} has no ocr {} graphs (rerun deploy/models.sh)",
                manifest.display(),
                if input == OcrInput::Line { "line" } else { "batches/width" }
            )));
        };
        let mut model = OcrModel {
            dir: dir.to_path_buf(),
            input,
            graphs: batches
                .into_iter()
                .map(|batch| Graphs { batch, files: graph_files(input, batch), loaded: None })
                .collect(),
            head: None,
            width,
            feature_len: 0,
            #[cfg(test)]
            id: LOADS.fetch_add(1, Ordering::Relaxed),
        };
        // Graphs load on first use (a word of three glyphs needs one batch
        // size), but a missing file is reported now, not mid-refinement.
        let names = model.graphs.iter().flat_map(|g| g.files.clone()).chain([HEAD_FILE.to_string()]);
        for name in names {
            if !dir.join(&name).exists() {
                return Err(ModelError::missing(&dir.join(name)));
            }
        }
        // The smallest graph tells the feature size.
        let probe = vec![1.0f32; model.graphs[0].batch * model.crop_len()];
        model.feature_len = model.features_of(&probe)?.len() / model.graphs[0].batch;
        Ok(model)
    }

    /// A model from this process's pool (loaded when the pool has none for
    /// `dir`), back in the pool when the borrow is dropped: loading the
    /// graphs takes seconds, a refinement's OCR term about as long.
    pub fn pooled(dir: &Path) -> Result<PooledOcr, ModelError> {
        OcrModel::pooled_input(dir, OcrInput::Crops)
    }

    /// [`OcrModel::pooled`] for either input.
    pub fn pooled_input(dir: &Path, input: OcrInput) -> Result<PooledOcr, ModelError> {
        let kept = {
            let mut pool = POOL.lock().unwrap_or_else(|e| e.into_inner());
            pool.iter().position(|(d, m)| d == dir && m.input == input).map(|i| pool.swap_remove(i).1)
        };
        let model = match kept {
            Some(m) => m,
            None => OcrModel::load_input(dir, input)?,
        };
        Ok(PooledOcr { dir: dir.to_path_buf(), model: Some(model) })
    }

    /// [`OcrModel::pooled`] from `$MST_MODELS`.
    pub fn pooled_default() -> Result<PooledOcr, ModelError> {
        OcrModel::pooled(&models_dir())
    }

    /// The text-line graphs from `$MST_MODELS`'s pool.
    pub fn pooled_line_default() -> Result<PooledOcr, ModelError> {
        OcrModel::pooled_input(&models_dir(), OcrInput::Line)
    }

    /// The batch to run `n` crops in: the smallest installed graph that
    /// holds them, else the largest (run more than once).
    pub fn batch_for(&self, n: usize) -> usize {
        self.graphs.iter().map(|g| g.batch).find(|&b| b >= n).unwrap_or_else(|| self.max_batch())
    }

    /// The largest installed batch.
    pub fn max_batch(&self) -> usize {
        self.graphs.last().map_or(1, |g| g.batch)
    }

    /// Values of one crop: `3 · 48 · width`.
    pub fn crop_len(&self) -> usize {
        3 * HEIGHT * self.width
    }

    /// The sessions of graph `i`, loading them the first time.
    fn sessions(&mut self, i: usize) -> Result<&mut (Session, Session), ModelError> {
        let g = &mut self.graphs[i];
        if g.loaded.is_none() {
            let [features, grad] = &g.files;
            g.loaded = Some((open_session(&self.dir, features)?, open_session(&self.dir, grad)?));
        }
        Ok(g.loaded.as_mut().expect("loaded above"))
    }

    /// The graph for a batch of `x.len()` values, which must be a whole
    /// installed batch of crops.
    fn graph_for(&mut self, len: usize) -> Result<(usize, &mut (Session, Session)), ModelError> {
        let (crop, batch) = (self.crop_len(), len / self.crop_len());
        let whole = batch * crop == len;
        let i =
            self.graphs.iter().position(|g| whole && g.batch == batch).ok_or_else(|| {
                ModelError::Runtime(format!("no OCR graph for {len} values (crops of {crop} values)"))
            })?;
        Ok((batch, self.sessions(i)?))
    }

    /// Features of a batch of crops (`B · 3 · 48 · width` values, B one of
    /// the installed batch sizes).
    pub fn features_of(&mut self, x: &[f32]) -> Result<Vec<f32>, ModelError> {
        Ok(self.features_and_probs(x)?.0)
    }

    /// Features and the CTC head's per-step class probabilities
    /// ([B, W/8, classes]) of a batch of crops.
    pub fn features_and_probs(&mut self, x: &[f32]) -> Result<(Vec<f32>, Vec<f32>), ModelError> {
        let rt = |e: ort::Error| ModelError::Runtime(e.to_string());
        let (h, w) = (HEIGHT as i64, self.width as i64);
        let (batch, (features, _)) = self.graph_for(x.len())?;
        let t = Tensor::from_array((vec![batch as i64, 3, h, w], x.to_vec())).map_err(rt)?;
        let out = features.run(ort::inputs![t]).map_err(rt)?;
        let (_, f) = out[0].try_extract_tensor::<f32>().map_err(rt)?;
        let (_, p) = out[1].try_extract_tensor::<f32>().map_err(rt)?;
        Ok((f.to_vec(), p.to_vec()))
    }

    /// A gradient on the head's logits, rows of `classes`, as a gradient
    /// on the features (rows of 120).
    pub fn head_adjoint(&mut self, adj_logits: &[f32], classes: usize) -> Result<Vec<f32>, ModelError> {
        let rt = |e: ort::Error| ModelError::Runtime(e.to_string());
        if self.head.is_none() {
            self.head = Some(open_session(&self.dir, HEAD_FILE)?);
        }
        let head = self.head.as_mut().expect("loaded above");
        let rows = (adj_logits.len() / classes.max(1)) as i64;
        let t = Tensor::from_array((vec![rows, classes as i64], adj_logits.to_vec())).map_err(rt)?;
        let out = head.run(ort::inputs![t]).map_err(rt)?;
        let (_, f) = out[0].try_extract_tensor::<f32>().map_err(rt)?;
        Ok(f.to_vec())
    }

    /// `adj_x = Σ adj_feat · ∂feat/∂x` for a batch of crops whose features
    /// are `feat`: the gradient graph's MSE at `f_ref = feat − adj_feat`,
    /// seeded with half the features' count, has exactly that gradient.
    pub fn backprop(&mut self, x: &[f32], feat: &[f32], adj_feat: &[f32]) -> Result<Vec<f32>, ModelError> {
        let f_ref: Vec<f32> = feat.iter().zip(adj_feat).map(|(f, g)| f - g).collect();
        Ok(self.loss_grad(x, &f_ref, feat.len() as f32 / 2.0)?.1)
    }

    /// `loss` and `adj_x = seed · ∂loss/∂x` for a batch of crops.
    pub fn loss_grad(&mut self, x: &[f32], f_ref: &[f32], seed: f32) -> Result<(f32, Vec<f32>), ModelError> {
        let rt = |e: ort::Error| ModelError::Runtime(e.to_string());
        let (h, w) = (HEIGHT as i64, self.width as i64);
        let steps = (self.feature_len / FEATURE_CHANNELS).max(1) as i64;
        let (batch, (_, grad)) = self.graph_for(x.len())?;
        let fshape = vec![batch as i64, steps, FEATURE_CHANNELS as i64];
        let xs = Tensor::from_array((vec![batch as i64, 3, h, w], x.to_vec())).map_err(rt)?;
        let fr = Tensor::from_array((fshape, f_ref.to_vec())).map_err(rt)?;
        let sd = Tensor::from_array((vec![1i64], vec![seed])).map_err(rt)?;
        let out = grad.run(ort::inputs!["x" => xs, "f_ref" => fr, "adj_loss" => sd]).map_err(rt)?;
        let (_, loss) = out["loss"].try_extract_tensor::<f32>().map_err(rt)?;
        let (_, adj) = out["adj_x"].try_extract_tensor::<f32>().map_err(rt)?;
        Ok((loss[0], adj.to_vec()))
    }
}

/// The feature and gradient graphs `deploy/models.sh` writes for `batch`.
fn graph_files(input: OcrInput, batch: usize) -> [String; 2] {
    match input {
        OcrInput::Crops => [format!("ocr_features_b{batch}.onnx"), format!("ocr_grad_b{batch}.onnx")],
        OcrInput::Line => ["ocr_line_features.onnx".into(), "ocr_line_grad.onnx".into()],
    }
}

/// The head's adjoint graph `deploy/models.sh` writes.
const HEAD_FILE: &str = "ocr_head_adj.onnx";

/// Models loaded so far.
#[cfg(test)]
static LOADS: AtomicUsize = AtomicUsize::new(0);

/// Loaded models not in use, by the folder they were loaded from.
static POOL: Mutex<Vec<(PathBuf, OcrModel)>> = Mutex::new(Vec::new());

/// An [`OcrModel`] borrowed from the process's pool.
pub struct PooledOcr {
    dir: PathBuf,
    model: Option<OcrModel>,
}

impl Deref for PooledOcr {
    type Target = OcrModel;
    fn deref(&self) -> &OcrModel {
        self.model.as_ref().expect("held until dropped")
    }
}

impl DerefMut for PooledOcr {
    fn deref_mut(&mut self) -> &mut OcrModel {
        self.model.as_mut().expect("held until dropped")
    }
}

impl Drop for PooledOcr {
    fn drop(&mut self) {
        if let Some(m) = self.model.take() {
            POOL.lock().unwrap_or_else(|e| e.into_inner()).push((std::mem::take(&mut self.dir), m));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth batch of `batch` crops: soft discs of different sizes,
    /// white background.
    fn crops(m: &OcrModel, batch: usize, grow: f32) -> Vec<f32> {
        let (w, h) = (m.width, HEIGHT);
        let mut x = vec![0.0; batch * 3 * h * w];
        for b in 0..batch {
            let r = 8.0 + 2.0 * b as f32 + grow;
            for c in 0..3 {
                for y in 0..h {
                    for i in 0..w {
                        let d = ((i as f32 - 24.0).powi(2) + (y as f32 - 22.0).powi(2) * 0.6).sqrt();
                        let cov = 1.0 / (1.0 + ((d - r) / 1.5).exp());
                        x[((b * 3 + c) * h + y) * w + i] = 1.0 - 2.0 * cov;
                    }
                }
            }
        }
        x
    }

    #[test]
    fn gradient_graph_matches_finite_differences() {
        let Some(dir) = crate::testing::models() else { return };
        let mut m = OcrModel::load(&dir).expect("the installed models load");
        let b = m.max_batch();
        let f_ref = m.features_of(&crops(&m, b, 3.0)).unwrap();
        let x = crops(&m, b, 0.0);
        let (loss, adj) = m.loss_grad(&x, &f_ref, 1.0).unwrap();
        assert!(loss > 0.0);
        // The forward loss equals the MSE of the feature graph's output.
        let f = m.features_of(&x).unwrap();
        let mse = f.iter().zip(&f_ref).map(|(a, b)| (a - b) * (a - b)).sum::<f32>() / f.len() as f32;
        assert!((mse - loss).abs() < 1e-4 * loss.max(1e-3), "{mse} vs {loss}");
        // Directional derivative along a smooth direction: growing the discs.
        let v: Vec<f32> = crops(&m, b, 0.5).iter().zip(&x).map(|(a, b)| (a - b) / 0.5).collect();
        let at = |m: &mut OcrModel, t: f32| {
            let xs: Vec<f32> = x.iter().zip(&v).map(|(a, d)| a + t * d).collect();
            m.loss_grad(&xs, &f_ref, 1.0).unwrap().0 as f64
        };
        let central = |m: &mut OcrModel, h: f32| (at(m, h) - at(m, -h)) / (2.0 * h as f64);
        // Richardson: (4 D(h/2) − D(h)) / 3 cancels the O(h²) term, which at
        // h = 0.05 alone was a 4% error; a smaller h meets float32 noise.
        let (d1, d2) = (central(&mut m, 0.02), central(&mut m, 0.01));
        let fd = (4.0 * d2 - d1) / 3.0;
        let an: f64 = adj.iter().zip(&v).map(|(a, d)| *a as f64 * *d as f64).sum();
        println!("OCR graph: finite differences {fd:.6e} (h=0.02: {d1:.6e}, h=0.01: {d2:.6e}), graph {an:.6e}");
        assert!((fd - an).abs() < 0.02 * fd.abs().max(an.abs()), "finite differences {fd} vs graph {an}");
    }

    /// `Σ_crops −log p(label | crop)` and its gradient on the crops, through
    /// the features graph's softmax, the head's adjoint and the gradient graph.
    fn read_loss(m: &mut OcrModel, x: &[f32], label: usize) -> (f64, Vec<f32>) {
        let (feat, probs) = m.features_and_probs(x).unwrap();
        let batch = x.len() / m.crop_len();
        let classes = probs.len() / (batch * feat.len() / batch / FEATURE_CHANNELS);
        let mut loss = 0.0;
        let mut adj_logits = Vec::with_capacity(probs.len());
        for crop in probs.chunks_exact(probs.len() / batch) {
            let (l, g) = crate::models::recognizer::ctc_logit_gradient(crop, classes, &[label]).unwrap();
            loss += l;
            adj_logits.extend(g);
        }
        let adj_feat = m.head_adjoint(&adj_logits, classes).unwrap();
        (loss, m.backprop(x, &feat, &adj_feat).unwrap())
    }

    #[test]
    fn read_gradient_matches_finite_differences() {
        let Some(dir) = crate::testing::models() else { return };
        let mut m = OcrModel::load(&dir).expect("the installed models load");
        let b = m.graphs[0].batch;
        let x = crops(&m, b, 0.0);
        // A class the discs are unlike: its likelihood has room to move.
        let label = 40;
        let (loss, adj) = read_loss(&mut m, &x, label);
        assert!(loss.is_finite() && loss > 0.0, "{loss}");
        let v: Vec<f32> = crops(&m, b, 0.5).iter().zip(&x).map(|(a, b)| (a - b) / 0.5).collect();
        let at = |m: &mut OcrModel, t: f32| {
            let xs: Vec<f32> = x.iter().zip(&v).map(|(a, d)| a + t * d).collect();
            read_loss(m, &xs, label).0
        };
        let central = |m: &mut OcrModel, h: f32| (at(m, h) - at(m, -h)) / (2.0 * h as f64);
        let (d1, d2) = (central(&mut m, 0.01), central(&mut m, 0.005));
        let fd = (4.0 * d2 - d1) / 3.0;
        let an: f64 = adj.iter().zip(&v).map(|(a, d)| *a as f64 * *d as f64).sum();
        println!("read term: finite differences {fd:.6e} (h=0.01: {d1:.6e}, h=0.005: {d2:.6e}), graphs {an:.6e}");
        assert!((fd - an).abs() < 0.02 * fd.abs().max(an.abs()), "finite differences {fd} vs graphs {an}");
    }

    /// A crop reads the same in every batch size: a short word's smaller
    /// graph changes nothing but the time.
    #[test]
    fn every_batch_size_gives_the_same_features_and_gradient() {
        let Some(dir) = crate::testing::models() else { return };
        let mut m = OcrModel::load(&dir).expect("the installed models load");
        let (big, len) = (m.max_batch(), m.crop_len());
        let x = crops(&m, big, 0.0);
        let f_ref = m.features_of(&crops(&m, big, 2.0)).unwrap();
        let f = m.features_of(&x).unwrap();
        let (_, adj) = m.loss_grad(&x, &f_ref, big as f32).unwrap();
        let batches: Vec<usize> = m.graphs.iter().map(|g| g.batch).collect();
        assert!(batches.len() > 1, "graphs for several batch sizes: {batches:?}");
        for b in batches {
            let fl = m.feature_len;
            let fb = m.features_of(&x[..b * len]).unwrap();
            let (_, ab) = m.loss_grad(&x[..b * len], &f_ref[..b * fl], b as f32).unwrap();
            // The loss is a mean over the batch: seeds of B give Σ over crops.
            let close = |a: &[f32], e: &[f32]| a.iter().zip(e).all(|(a, e)| (a - e).abs() <= 1e-5 * e.abs().max(1e-3));
            assert!(close(&fb, &f[..b * fl]), "features at batch {b}");
            assert!(close(&ab, &adj[..b * len]), "gradient at batch {b}");
        }
        assert_eq!(m.batch_for(1), m.graphs[0].batch);
        assert_eq!(m.batch_for(big + 1), big);
        assert!(m.features_of(&x[..len / 2]).is_err(), "half a crop is refused");
    }

    #[test]
    fn pooled_models_are_reused() {
        let Some(dir) = crate::testing::models() else { return };
        // The pool is keyed by the path: this spelling of it is this test's own.
        let dir = dir.canonicalize().unwrap();
        let first = OcrModel::pooled(&dir).expect("the installed models load");
        let id = first.id;
        let second = OcrModel::pooled(&dir).unwrap();
        assert_ne!(second.id, id, "a model is lent to one borrower at a time");
        drop(first);
        assert_eq!(OcrModel::pooled(&dir).unwrap().id, id, "the model given back is lent again");
    }

    #[test]
    fn missing_models_name_the_setup_script() {
        let e = OcrModel::load(Path::new("/nonexistent/models")).err().expect("no models there");
        assert!(e.to_string().contains("deploy/models.sh"), "{e}");
    }
}
