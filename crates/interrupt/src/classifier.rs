//! The classifier of the paper: the language embedding through an MLP [512, 512], the robot
//! state through another [512, 512], the two outputs concatenated into an MLP [512, 32, 1]
//! giving the logit of an unstable interruption. Binary cross-entropy, Adam.
//!
//! Saved as `detector.safetensors` + `detector.json` ([`DetectorConfig`]).

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Module, Tensor};
use candle_nn::{Linear, Optimizer, VarBuilder, VarMap};
use ilc_policy::optim::{SeededVarMap, sorted_vars};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::dataset::Example;
use crate::roc::auroc;

/// The language branch's code of one instruction (`[1, 512]`), from [`Detector::instruction_code`].
#[derive(Debug, Clone)]
pub struct InstructionCode(Tensor);

/// Errors of the detector.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DetectorError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// No embedding for an example's instruction.
    #[error("no embedding for instruction '{0}'")]
    MissingEmbedding(String),
    /// Sizes do not match the detector.
    #[error("{what}: expected {expected} values, got {got}")]
    Size {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// Validation examples of one class only: their AUROC is undefined.
    #[error(
        "the validation examples hold only {0} examples: give held-out episodes with both stable and unstable examples (record more episodes), or none"
    )]
    OneClassValidation(&'static str),
    /// candle failed.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}

/// Sizes, normalisation and provenance of a detector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectorConfig {
    /// Language embedding size.
    pub embedding_dim: usize,
    /// The embedder's model id.
    pub embedder_id: String,
    /// State size (42).
    pub state_dim: usize,
    /// Per-dimension state mean (training split).
    pub state_mean: Vec<f32>,
    /// Per-dimension state standard deviation.
    pub state_std: Vec<f32>,
    /// Decision threshold on the probability (chosen on the ROC for TPR > 99%).
    pub threshold: f32,
    /// How the weights were produced.
    pub provenance: String,
}

/// The network.
pub struct Detector {
    config: DetectorConfig,
    language: [Linear; 2],
    state: [Linear; 2],
    joint: [Linear; 3],
    device: Device,
}

fn two(input: usize, vb: &VarBuilder, name: &str) -> candle_core::Result<[Linear; 2]> {
    Ok([
        candle_nn::linear(input, 512, vb.pp(format!("{name}.0")))?,
        candle_nn::linear(512, 512, vb.pp(format!("{name}.1")))?,
    ])
}

impl Detector {
    /// Builds (or loads through `vb`) a detector of `config`'s sizes.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(config: DetectorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(Self {
            language: two(config.embedding_dim, &vb, "language")?,
            state: two(config.state_dim, &vb, "state")?,
            joint: [
                candle_nn::linear(1024, 512, vb.pp("joint.0"))?,
                candle_nn::linear(512, 32, vb.pp("joint.1"))?,
                candle_nn::linear(32, 1, vb.pp("joint.2"))?,
            ],
            device: vb.device().clone(),
            config,
        })
    }

    /// Its configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// Logits `[B]` of embeddings `[B, E]` and normalised states `[B, S]`.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn logits(&self, embeddings: &Tensor, states: &Tensor) -> candle_core::Result<Tensor> {
        self.logits_of_codes(&self.language_codes(embeddings)?, states)
    }

    /// The language branch: codes `[B, 512]` of embeddings `[B, E]`.
    fn language_codes(&self, embeddings: &Tensor) -> candle_core::Result<Tensor> {
        self.language[1].forward(&self.language[0].forward(embeddings)?.relu()?)
    }

    /// Logits `[B]` of the language branch's codes `[B, 512]` and normalised states `[B, S]`.
    fn logits_of_codes(&self, codes: &Tensor, states: &Tensor) -> candle_core::Result<Tensor> {
        let s = self.state[1].forward(&self.state[0].forward(states)?.relu()?)?;
        let x = Tensor::cat(&[codes, &s], 1)?;
        let x = self.joint[0].forward(&x)?.relu()?;
        let x = self.joint[1].forward(&x)?.relu()?;
        self.joint[2].forward(&x)?.squeeze(1)
    }

    /// The language branch's code of the instruction with `embedding`, which depends on the
    /// instruction alone: computed once, it serves every state ([`Detector::probability_of_code`]).
    ///
    /// # Errors
    /// [`DetectorError::Size`] or candle errors.
    pub fn instruction_code(&self, embedding: &[f32]) -> Result<InstructionCode, DetectorError> {
        if embedding.len() != self.config.embedding_dim {
            return Err(DetectorError::Size {
                what: "embedding",
                expected: self.config.embedding_dim,
                got: embedding.len(),
            });
        }
        let e = Tensor::from_slice(embedding, (1, embedding.len()), &self.device)?;
        Ok(InstructionCode(self.language_codes(&e)?))
    }

    /// Probability that switching to the instruction with `embedding` in `state` (42 raw state
    /// features) ends in a fall.
    ///
    /// # Errors
    /// [`DetectorError::Size`] or candle errors.
    pub fn probability(&self, embedding: &[f32], state: &[f32]) -> Result<f32, DetectorError> {
        self.probability_of_code(&self.instruction_code(embedding)?, state)
    }

    /// [`Detector::probability`] of an instruction given by its code
    /// ([`Detector::instruction_code`]): the same value, without the language branch.
    ///
    /// # Errors
    /// [`DetectorError::Size`] or candle errors.
    pub fn probability_of_code(
        &self,
        code: &InstructionCode,
        state: &[f32],
    ) -> Result<f32, DetectorError> {
        if state.len() != self.config.state_dim {
            return Err(DetectorError::Size {
                what: "state",
                expected: self.config.state_dim,
                got: state.len(),
            });
        }
        let normalized: Vec<f32> = state
            .iter()
            .zip(&self.config.state_mean)
            .zip(&self.config.state_std)
            .map(|((v, m), s)| (v - m) / s)
            .collect();
        let s = Tensor::from_vec(normalized, (1, state.len()), &self.device)?;
        let logit = self.logits_of_codes(&code.0, &s)?.to_vec1::<f32>()?[0];
        Ok(1.0 / (1.0 + (-logit).exp()))
    }

    /// Probabilities for many examples at once.
    ///
    /// # Errors
    /// [`DetectorError::MissingEmbedding`] or candle errors.
    pub fn score(
        &self,
        examples: &[Example],
        embeddings: &HashMap<String, Vec<f32>>,
    ) -> Result<Vec<f32>, DetectorError> {
        let mut out = Vec::with_capacity(examples.len());
        for chunk in examples.chunks(1024) {
            let (e, s, _) = self.batch(chunk, embeddings)?;
            let p = candle_nn::ops::sigmoid(&self.logits(&e, &s)?)?;
            out.extend(p.to_vec1::<f32>()?);
        }
        Ok(out)
    }

    fn batch(
        &self,
        chunk: &[Example],
        embeddings: &HashMap<String, Vec<f32>>,
    ) -> Result<(Tensor, Tensor, Tensor), DetectorError> {
        let c = &self.config;
        let mut e = Vec::with_capacity(chunk.len() * c.embedding_dim);
        let mut s = Vec::with_capacity(chunk.len() * c.state_dim);
        let mut y = Vec::with_capacity(chunk.len());
        for x in chunk {
            e.extend_from_slice(
                embeddings
                    .get(&x.instruction)
                    .ok_or_else(|| DetectorError::MissingEmbedding(x.instruction.clone()))?,
            );
            s.extend(
                x.state
                    .iter()
                    .zip(&c.state_mean)
                    .zip(&c.state_std)
                    .map(|((v, m), sd)| (v - m) / sd),
            );
            y.push(if x.unstable { 1.0f32 } else { 0.0 });
        }
        let n = chunk.len();
        Ok((
            Tensor::from_vec(e, (n, c.embedding_dim), &self.device)?,
            Tensor::from_vec(s, (n, c.state_dim), &self.device)?,
            Tensor::from_vec(y, n, &self.device)?,
        ))
    }

    /// Loads `detector.safetensors` + `detector.json` from `dir`.
    ///
    /// # Errors
    /// [`DetectorError::Io`] or candle errors naming a misshapen tensor.
    pub fn load(dir: &Path) -> Result<Self, DetectorError> {
        let json = dir.join("detector.json");
        let io = |p: &Path, e: &dyn std::fmt::Display| DetectorError::Io {
            path: p.display().to_string(),
            message: e.to_string(),
        };
        let text = std::fs::read_to_string(&json).map_err(|e| io(&json, &e))?;
        let config: DetectorConfig = serde_json::from_str(&text).map_err(|e| io(&json, &e))?;
        let weights = dir.join("detector.safetensors");
        let bytes = std::fs::read(&weights).map_err(|e| io(&weights, &e))?;
        let vb = VarBuilder::from_buffered_safetensors(bytes, DType::F32, &Device::Cpu)?;
        Ok(Self::new(config, vb)?)
    }
}

/// Per-dimension mean and standard deviation of the examples' states.
pub fn state_statistics(examples: &[Example], dim: usize) -> (Vec<f32>, Vec<f32>) {
    let n = examples.len().max(1) as f64;
    let mean: Vec<f64> = (0..dim)
        .map(|j| examples.iter().map(|e| e.state[j] as f64).sum::<f64>() / n)
        .collect();
    let std = (0..dim)
        .map(|j| {
            ((examples
                .iter()
                .map(|e| (e.state[j] as f64 - mean[j]).powi(2))
                .sum::<f64>()
                / n)
                .sqrt()
                .max(1e-3)) as f32
        })
        .collect();
    (mean.into_iter().map(|m| m as f32).collect(), std)
}

/// Binary cross-entropy of `logits` against 0/1 `targets`, in the overflow-free form
/// `mean(max(x, 0) - x y + ln(1 + exp(-|x|)))` (candle's own takes `ln(sigmoid(x))`, which
/// becomes NaN once the classifier is confident).
///
/// # Errors
/// candle shape errors.
pub fn stable_bce_with_logits(logits: &Tensor, targets: &Tensor) -> candle_core::Result<Tensor> {
    let softplus = logits.abs()?.neg()?.exp()?.affine(1.0, 1.0)?.log()?;
    logits
        .relu()?
        .sub(&logits.mul(targets)?)?
        .add(&softplus)?
        .mean_all()
}

/// What [`train`] measured, epoch by epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingCurve {
    /// Mean training loss per epoch.
    pub losses: Vec<f64>,
    /// AUROC on the validation examples after each epoch (empty without them).
    pub validation_auroc: Vec<f64>,
    /// The epoch (1-based) whose weights were kept: the best validation AUROC, or the last
    /// epoch without validation examples.
    pub kept_epoch: usize,
}

/// Trains a fresh detector on `train` for `epochs` (Adam, batch 256, BCE with logits). With
/// `validation` examples (held-out episodes, both classes), keeps the weights of the epoch with
/// the highest validation AUROC (early stopping: a detector this wide memorises a few hundred
/// failed episodes within a few epochs); otherwise the last epoch's.
///
/// # Errors
/// [`DetectorError::Size`] for an example whose state is not `config.state_dim` long,
/// [`DetectorError::MissingEmbedding`] or candle errors.
pub fn train(
    mut config: DetectorConfig,
    train: &[Example],
    validation: &[Example],
    embeddings: &HashMap<String, Vec<f32>>,
    epochs: usize,
    learning_rate: f64,
    seed: u64,
) -> Result<(Detector, VarMap, TrainingCurve), DetectorError> {
    if let Some(e) = train
        .iter()
        .chain(validation)
        .find(|e| e.state.len() != config.state_dim)
    {
        return Err(DetectorError::Size {
            what: "example state (the detector's state_dim)",
            expected: config.state_dim,
            got: e.state.len(),
        });
    }
    let validation_labels: Vec<bool> = validation.iter().map(|e| e.unstable).collect();
    if !validation.is_empty() {
        if validation_labels.iter().all(|&l| l) {
            return Err(DetectorError::OneClassValidation("unstable"));
        }
        if !validation_labels.iter().any(|&l| l) {
            return Err(DetectorError::OneClassValidation("stable"));
        }
    }
    let (mean, std) = state_statistics(train, config.state_dim);
    config.state_mean = mean;
    config.state_std = std;
    let varmap = VarMap::new();
    let detector = Detector::new(
        config,
        SeededVarMap::var_builder(&varmap, seed, DType::F32, &Device::Cpu),
    )?;
    let vars = sorted_vars(&varmap)?;
    let mut optimizer = candle_nn::AdamW::new(
        vars.clone(),
        candle_nn::ParamsAdamW {
            lr: learning_rate,
            weight_decay: 0.0,
            ..Default::default()
        },
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0bad_5eed);
    let mut order: Vec<usize> = (0..train.len()).collect();
    let mut curve = TrainingCurve {
        losses: Vec::with_capacity(epochs),
        validation_auroc: Vec::new(),
        kept_epoch: epochs,
    };
    let mut best: Option<(f64, Vec<Tensor>)> = None;
    for epoch in 1..=epochs {
        order.shuffle(&mut rng);
        let (mut sum, mut batches) = (0.0f64, 0.0f64);
        for idx in order.chunks(256) {
            let chunk: Vec<Example> = idx.iter().map(|&i| train[i].clone()).collect();
            let (e, s, y) = detector.batch(&chunk, embeddings)?;
            let loss = stable_bce_with_logits(&detector.logits(&e, &s)?, &y)?;
            optimizer.backward_step(&loss)?;
            sum += loss.to_scalar::<f32>()? as f64;
            batches += 1.0;
        }
        curve.losses.push(sum / batches.max(1.0));
        if validation.is_empty() {
            continue;
        }
        let area = auroc(&validation_labels, &detector.score(validation, embeddings)?);
        curve.validation_auroc.push(area);
        if best.as_ref().is_none_or(|(b, _)| area > *b) {
            let values = vars
                .iter()
                .map(|v| v.as_tensor().copy())
                .collect::<Result<_, _>>()?;
            best = Some((area, values));
            curve.kept_epoch = epoch;
        }
    }
    if let Some((_, values)) = best {
        for (var, value) in vars.iter().zip(&values) {
            var.set(value)?;
        }
    }
    Ok((detector, varmap, curve))
}

/// Writes `detector.safetensors` + `detector.json` into `dir`, each atomically.
///
/// # Errors
/// [`DetectorError::Io`] or candle errors.
pub fn save(varmap: &VarMap, config: &DetectorConfig, dir: &Path) -> Result<(), DetectorError> {
    let io = |p: &Path, e: &dyn std::fmt::Display| DetectorError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
    let weights = dir.join("detector.safetensors");
    let tmp = weights.with_extension("tmp");
    varmap.save(&tmp)?;
    std::fs::rename(&tmp, &weights).map_err(|e| io(&weights, &e))?;
    let json = dir.join("detector.json");
    let tmp = json.with_extension("tmp");
    std::fs::write(
        &tmp,
        serde_json::to_string_pretty(config).map_err(|e| io(&json, &e))?,
    )
    .map_err(|e| io(&tmp, &e))?;
    std::fs::rename(&tmp, &json).map_err(|e| io(&json, &e))
}
