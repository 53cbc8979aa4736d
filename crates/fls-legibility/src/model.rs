//! The classifier: a small neural network (features → one hidden ReLU layer → class scores →
//! softmax), its file format and its training.
//!
//! Written by hand rather than with candle or burn: the network is two dense layers (≈ 33 k
//! weights) trained by plain mini-batch SGD, which is a hundred lines here, while either framework
//! adds minutes of compilation to every CI run of a workspace whose CI is near its time budget.
//!
//! The file is JSON (`model/legibility.json` in this crate, loaded by [`Model::from_json`]):
//! `{"format": "fls-legibility-model", "version": 1, "feature_dim", "classes": ["A", …, "none"],
//! "mean", "scale", "hidden": {"rows", "cols", "weights", "bias"}, "output": {…}}`, weights row-major.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::LegibilityError;

/// The `format` value of a model file.
pub const MODEL_FORMAT: &str = "fls-legibility-model";
/// The model file version this code reads.
pub const MODEL_VERSION: u32 = 1;

/// A dense layer: `rows` outputs from `cols` inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dense {
    /// Outputs.
    pub rows: usize,
    /// Inputs.
    pub cols: usize,
    /// `rows × cols` weights, row-major.
    pub weights: Vec<f32>,
    /// `rows` biases.
    pub bias: Vec<f32>,
}

impl Dense {
    fn new<R: Rng>(rows: usize, cols: usize, rng: &mut R) -> Dense {
        let normal = Normal::new(0.0f32, (2.0 / cols as f32).sqrt()).unwrap_or_else(|_| unreachable!());
        Dense {
            rows,
            cols,
            weights: (0..rows * cols).map(|_| normal.sample(rng)).collect(),
            bias: vec![0.0; rows],
        }
    }

    fn forward(&self, x: &[f32], out: &mut [f32]) {
        for (r, o) in out.iter_mut().enumerate() {
            let row = &self.weights[r * self.cols..(r + 1) * self.cols];
            *o = self.bias[r] + row.iter().zip(x).map(|(w, v)| w * v).sum::<f32>();
        }
    }

    fn check(&self, what: &str, name: &str, rows: usize, cols: usize) -> Result<(), LegibilityError> {
        let bad = |problem: String| LegibilityError::Model { what: what.into(), field: name.into(), problem };
        if self.rows != rows || self.cols != cols {
            return Err(bad(format!("is {}×{}, the network needs {rows}×{cols}", self.rows, self.cols)));
        }
        if self.weights.len() != rows * cols || self.bias.len() != rows {
            return Err(bad(format!(
                "holds {} weights and {} biases for {rows}×{cols}",
                self.weights.len(),
                self.bias.len()
            )));
        }
        if !self.weights.iter().chain(&self.bias).all(|v| v.is_finite()) {
            return Err(bad("holds a non-finite value".into()));
        }
        Ok(())
    }
}

/// A trained classifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// Always [`MODEL_VERSION`].
    pub version: u32,
    /// Length of the feature vectors it reads.
    pub feature_dim: usize,
    /// Class names, in output order (`"A"`…`"Z"`, `"0"`…`"9"`, the lower-case shapes, `"none"`).
    pub classes: Vec<String>,
    /// Per feature: the training mean (subtracted)…
    pub mean: Vec<f32>,
    /// …and 1 / standard deviation (multiplied).
    pub scale: Vec<f32>,
    /// The hidden ReLU layer.
    pub hidden: Dense,
    /// The output layer (one score per class).
    pub output: Dense,
    /// Scores are divided by this before the softmax (temperature scaling, fitted by
    /// [`Model::calibrate`] on pictures spoilt beyond the training range, so that the scores of
    /// doubtful pictures say how doubtful they are); 1 when absent.
    #[serde(default = "one")]
    pub temperature: f32,
}

fn one() -> f32 {
    1.0
}

/// How to train.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOptions {
    /// Hidden units (default 64).
    pub hidden: usize,
    /// Passes over the samples.
    pub epochs: usize,
    /// Samples per gradient step.
    pub batch: usize,
    /// Learning rate at the start (decays linearly to a tenth).
    pub learning_rate: f32,
    /// Momentum of the updates.
    pub momentum: f32,
    /// L2 weight decay.
    pub weight_decay: f32,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            hidden: 64,
            epochs: 20,
            batch: 32,
            learning_rate: 0.05,
            momentum: 0.9,
            weight_decay: 1e-4,
        }
    }
}

impl Model {
    /// Reads and checks a model file's text; `what` names it in errors.
    pub fn from_json(text: &str, what: &str) -> Result<Model, LegibilityError> {
        let m: Model = serde_json::from_str(text)
            .map_err(|source| LegibilityError::ModelJson { what: what.into(), source })?;
        m.validate(what)?;
        Ok(m)
    }

    /// The model as JSON text (weights rounded to 6 significant digits).
    pub fn to_json(&self) -> String {
        let mut m = self.clone();
        let round = |v: &mut Vec<f32>| {
            for x in v.iter_mut() {
                *x = format!("{:.5e}", *x).parse().unwrap_or(*x);
            }
        };
        for v in [
            &mut m.mean,
            &mut m.scale,
            &mut m.hidden.weights,
            &mut m.hidden.bias,
            &mut m.output.weights,
            &mut m.output.bias,
        ] {
            round(v);
        }
        serde_json::to_string(&m).unwrap_or_default()
    }

    /// Checks that the sizes agree and every number is finite.
    pub fn validate(&self, what: &str) -> Result<(), LegibilityError> {
        let bad = |field: &str, problem: String| LegibilityError::Model {
            what: what.into(),
            field: field.into(),
            problem,
        };
        if self.format != MODEL_FORMAT {
            return Err(bad("format", format!("is {:?}, expected {MODEL_FORMAT:?}", self.format)));
        }
        if self.version != MODEL_VERSION {
            return Err(bad(
                "version",
                format!("is {}, this build reads version {MODEL_VERSION}", self.version),
            ));
        }
        if self.feature_dim != crate::features::FEATURE_DIM {
            return Err(bad(
                "feature_dim",
                format!(
                    "is {}, this build computes {} features",
                    self.feature_dim,
                    crate::features::FEATURE_DIM
                ),
            ));
        }
        if self.classes.len() < 2 {
            return Err(bad(
                "classes",
                format!("holds {} classes, at least 2 are needed", self.classes.len()),
            ));
        }
        for (name, v) in [("mean", &self.mean), ("scale", &self.scale)] {
            if v.len() != self.feature_dim || !v.iter().all(|x| x.is_finite()) {
                return Err(bad(name, format!("must hold {} finite values", self.feature_dim)));
            }
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return Err(bad("temperature", format!("is {}, must be a positive number", self.temperature)));
        }
        self.hidden.check(what, "hidden", self.hidden.rows, self.feature_dim)?;
        self.output.check(what, "output", self.classes.len(), self.hidden.rows)
    }

    /// Class probabilities (softmax of the scores) for one feature vector, in class order.
    pub fn probabilities(&self, features: &[f32]) -> Vec<f32> {
        let mut z = self.scores(features);
        for v in &mut z {
            *v /= self.temperature;
        }
        softmax(&mut z);
        z
    }

    /// The output layer's raw scores (before temperature and softmax).
    fn scores(&self, features: &[f32]) -> Vec<f32> {
        let x = self.standardise(features);
        let mut h = vec![0.0; self.hidden.rows];
        self.hidden.forward(&x, &mut h);
        relu(&mut h);
        let mut z = vec![0.0; self.output.rows];
        self.output.forward(&h, &mut z);
        z
    }

    /// Fits [`Model::temperature`] to minimise the mean negative log-likelihood of `samples`
    /// (golden-section search over 0.5…50); returns the likelihood at the fitted temperature.
    pub fn calibrate(&mut self, samples: &[(Vec<f32>, usize)]) -> f32 {
        let scores: Vec<(Vec<f32>, usize)> = samples.iter().map(|(f, c)| (self.scores(f), *c)).collect();
        let nll = |t: f32| -> f32 {
            let mut total = 0.0;
            for (z, c) in &scores {
                let mut p: Vec<f32> = z.iter().map(|v| v / t).collect();
                softmax(&mut p);
                total -= p[*c].max(1e-12).ln();
            }
            total / scores.len().max(1) as f32
        };
        let (mut lo, mut hi) = (0.5f32.ln(), 50f32.ln());
        let g = 0.618_034f32;
        for _ in 0..40 {
            let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if nll(a.exp()) < nll(b.exp()) {
                hi = b;
            } else {
                lo = a;
            }
        }
        self.temperature = ((lo + hi) / 2.0).exp();
        nll(self.temperature)
    }

    fn standardise(&self, features: &[f32]) -> Vec<f32> {
        features.iter().zip(&self.mean).zip(&self.scale).map(|((f, m), s)| (f - m) * s).collect()
    }

    /// Trains a network on `samples` (features, class index into `classes`). Deterministic for a
    /// given `rng`.
    pub fn train<R: Rng>(
        samples: &[(Vec<f32>, usize)],
        classes: Vec<String>,
        opts: &TrainOptions,
        rng: &mut R,
        mut progress: impl FnMut(usize, f32, f32),
    ) -> Result<Model, LegibilityError> {
        let dim = crate::features::FEATURE_DIM;
        if samples.is_empty() {
            return Err(LegibilityError::invalid("samples", 0, "training needs samples"));
        }
        if let Some((i, _)) =
            samples.iter().enumerate().find(|(_, (f, c))| f.len() != dim || *c >= classes.len())
        {
            return Err(LegibilityError::invalid(
                &format!("samples[{i}]"),
                "",
                "has the wrong length or class",
            ));
        }
        let n = samples.len() as f32;
        let mut mean = vec![0.0f32; dim];
        for (f, _) in samples {
            for (m, v) in mean.iter_mut().zip(f) {
                *m += v / n;
            }
        }
        let mut var = vec![0.0f32; dim];
        for (f, _) in samples {
            for ((s, v), m) in var.iter_mut().zip(f).zip(&mean) {
                *s += (v - m).powi(2) / n;
            }
        }
        let scale: Vec<f32> = var.iter().map(|v| 1.0 / (v.sqrt() + 1e-3)).collect();
        let mut model = Model {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            feature_dim: dim,
            hidden: Dense::new(opts.hidden, dim, rng),
            output: Dense::new(classes.len(), opts.hidden, rng),
            classes,
            mean,
            scale,
            temperature: 1.0,
        };
        let xs: Vec<Vec<f32>> = samples.iter().map(|(f, _)| model.standardise(f)).collect();
        let mut order: Vec<usize> = (0..samples.len()).collect();
        let mut vel_h = vec![0.0f32; model.hidden.weights.len() + model.hidden.rows];
        let mut vel_o = vec![0.0f32; model.output.weights.len() + model.output.rows];
        let (hn, cn) = (model.hidden.rows, model.output.rows);
        for epoch in 0..opts.epochs {
            order.shuffle(rng);
            let lr = opts.learning_rate * (1.0 - 0.9 * epoch as f32 / opts.epochs.max(1) as f32);
            let (mut loss, mut right) = (0.0f32, 0usize);
            for batch in order.chunks(opts.batch.max(1)) {
                let mut grad_h = vec![0.0f32; vel_h.len()];
                let mut grad_o = vec![0.0f32; vel_o.len()];
                for &i in batch {
                    let (x, class) = (&xs[i], samples[i].1);
                    let mut h = vec![0.0; hn];
                    model.hidden.forward(x, &mut h);
                    relu(&mut h);
                    let mut p = vec![0.0; cn];
                    model.output.forward(&h, &mut p);
                    softmax(&mut p);
                    loss -= p[class].max(1e-12).ln();
                    if argmax(&p) == class {
                        right += 1;
                    }
                    p[class] -= 1.0; // d loss / d scores
                    let mut dh = vec![0.0f32; hn];
                    for (c, &g) in p.iter().enumerate() {
                        let row = c * hn;
                        for k in 0..hn {
                            grad_o[row + k] += g * h[k];
                            dh[k] += g * model.output.weights[row + k];
                        }
                        grad_o[cn * hn + c] += g;
                    }
                    for k in 0..hn {
                        if h[k] <= 0.0 {
                            continue;
                        }
                        let g = dh[k];
                        let row = &mut grad_h[k * dim..(k + 1) * dim];
                        for (gw, v) in row.iter_mut().zip(x) {
                            *gw += g * v;
                        }
                        grad_h[hn * dim + k] += g;
                    }
                }
                let inv = 1.0 / batch.len() as f32;
                step(&mut model.hidden, &grad_h, &mut vel_h, inv, lr, opts);
                step(&mut model.output, &grad_o, &mut vel_o, inv, lr, opts);
            }
            progress(epoch + 1, loss / n, right as f32 / n);
        }
        model.validate("trained model")?;
        Ok(model)
    }
}

/// One SGD-with-momentum update of a layer (weights then biases in `grad`/`vel`).
fn step(layer: &mut Dense, grad: &[f32], vel: &mut [f32], inv: f32, lr: f32, opts: &TrainOptions) {
    let nw = layer.weights.len();
    for (i, w) in layer.weights.iter_mut().chain(layer.bias.iter_mut()).enumerate() {
        let decay = if i < nw { opts.weight_decay * *w } else { 0.0 };
        vel[i] = opts.momentum * vel[i] - lr * (grad[i] * inv + decay);
        *w += vel[i];
    }
}

fn relu(v: &mut [f32]) {
    for x in v {
        *x = x.max(0.0);
    }
}

fn softmax(v: &mut [f32]) {
    let max = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for x in v.iter_mut() {
        *x = (*x - max).exp();
        sum += *x;
    }
    for x in v.iter_mut() {
        *x /= sum;
    }
}

/// Index of the largest value (the first of equals).
pub fn argmax(v: &[f32]) -> usize {
    v.iter()
        .enumerate()
        .fold((0, f32::NEG_INFINITY), |best, (i, &x)| if x > best.1 { (i, x) } else { best })
        .0
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn toy() -> (Vec<(Vec<f32>, usize)>, Vec<String>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let dim = crate::features::FEATURE_DIM;
        let samples = (0..200)
            .map(|i| {
                let c = i % 2;
                let mut f: Vec<f32> = (0..dim).map(|_| rng.gen_range(-1.0..1.0)).collect();
                f[7] += if c == 0 { 2.0 } else { -2.0 };
                (f, c)
            })
            .collect();
        (samples, vec!["a".into(), "b".into()])
    }

    #[test]
    fn learns_a_separable_toy_problem_and_round_trips_its_file() {
        let (samples, classes) = toy();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let opts = TrainOptions { hidden: 8, epochs: 20, ..Default::default() };
        let model = Model::train(&samples, classes, &opts, &mut rng, |_, _, _| {}).expect("trains");
        let right = samples.iter().filter(|(f, c)| argmax(&model.probabilities(f)) == *c).count();
        assert!(right >= 190, "{right}/200");
        let p = model.probabilities(&samples[0].0);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        let back = Model::from_json(&model.to_json(), "round trip").expect("reads back");
        let q = back.probabilities(&samples[0].0);
        assert!(p.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-3));
    }

    #[test]
    fn calibration_softens_an_overconfident_model_on_doubtful_samples() {
        let (samples, classes) = toy();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let opts = TrainOptions { hidden: 8, epochs: 20, ..Default::default() };
        let mut model = Model::train(&samples, classes, &opts, &mut rng, |_, _, _| {}).expect("trains");
        // Doubtful samples: half of them carry the other class's label.
        let doubtful: Vec<(Vec<f32>, usize)> =
            samples.iter().map(|(f, c)| (f.clone(), if f[0] > 0.0 { 1 - c } else { *c })).collect();
        let before = model.probabilities(&samples[0].0)[samples[0].1];
        model.calibrate(&doubtful);
        let after = model.probabilities(&samples[0].0)[samples[0].1];
        assert!(model.temperature > 1.0, "temperature {}", model.temperature);
        assert!(after < before, "{after} !< {before}");
    }

    #[test]
    fn a_model_of_the_wrong_shape_is_refused_by_field() {
        let (samples, classes) = toy();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let opts = TrainOptions { hidden: 4, epochs: 1, ..Default::default() };
        let mut model = Model::train(&samples, classes, &opts, &mut rng, |_, _, _| {}).expect("trains");
        model.output.bias.pop();
        let err = Model::from_json(&model.to_json(), "m.json").expect_err("refused").to_string();
        assert!(err.contains("output"), "{err}");
        let err = Model::from_json("{\"format\": 3}", "m.json").expect_err("refused").to_string();
        assert!(err.contains("m.json"), "{err}");
    }
}
