//! Text-only distillation of a trained transformer's instruction encoder.
//!
//! The language enters the transformer only through its instruction encoder (the language part
//! of every token, [`BehaviorTransformer::encode_instruction`]). A wording the encoder maps onto
//! the code of a grammar instruction makes the transformer act exactly as it does for that
//! instruction. So the encoder can be taught new wordings without physics: for each wording of
//! a grammar instruction (from [`crate::paraphrase`]), move its code towards the code the
//! trained encoder gives the instruction itself, the teacher's codes being fixed before the
//! first step; a wording marked [`DistillationExample::keep_own_code`] is taught the teacher's
//! code of the wording itself instead, so that what the teacher already reads stays put while
//! the other wordings move. Only the encoder's weights change (and those of an instruction
//! adapter before it, [`crate::transformer::BehaviorConfig::embedding_adapter`], which the
//! distillation may add for capacity); the rest of the transformer, its input statistics and its program probe
//! are kept as they are.
//!
//! A tenth of the instructions (by a hash of their text) is held out, with every wording of
//! theirs, to measure how far the codes of unseen wordings of unseen instructions land from
//! their instruction's, and whether the program probe (when the weights have one) reads the
//! right program from them.

use std::path::Path;

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{Optimizer, VarBuilder, VarMap};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::grammar::Program;
use crate::probe::{self, ProgramProbe};
use crate::training::{
    BehaviorError, BehaviorWeightsConfig, is_held_out_instruction, save_weights,
};
use crate::transformer::{BehaviorTransformer, is_instruction_encoder_tensor};

/// Name prefix of the instruction adapter's tensors
/// ([`crate::transformer::BehaviorConfig::embedding_adapter`]).
const ADAPTER_PREFIX: &str = "embedding_adapter";
/// Name prefix of the program probe's tensors.
const PROBE_PREFIX: &str = "program_probe";
/// Rows per forward pass when measuring.
const MEASURE_CHUNK: usize = 1024;

/// Hyper-parameters of a distillation.
#[derive(Debug, Clone, Serialize)]
pub struct DistillationConfig {
    /// Wordings per optimiser step.
    pub batch_size: usize,
    /// Adam's step size.
    pub learning_rate: f64,
    /// Weight of the program probe's cross-entropy on the student's codes beside the squared
    /// distance to the teacher's (0: none; ignored for weights without a probe). The probe
    /// itself is not trained: it asks the codes to keep saying the program.
    pub probe_weight: f64,
    /// Gradient norm clip.
    pub max_grad_norm: f64,
    /// Seed of the batch order and of a new adapter's first layer.
    pub seed: u64,
    /// Hidden size of an instruction adapter to add to a transformer that has none (0: none;
    /// a transformer with one keeps and trains its own).
    pub adapter_hidden: usize,
    /// Standard deviation of the Gaussian noise added to every standardised wording embedding
    /// at every step (in units of each dimension's spread over the training wordings; 0:
    /// none), so that the encoder maps a neighbourhood of each wording, not only the wording,
    /// onto its instruction's code.
    pub embedding_noise: f64,
    /// Redraw the student's instruction encoder (and adapter) before the first step, once the
    /// teacher's codes are taken: every weight matrix uniform in ±1/sqrt(fan-in) (seeded), every
    /// bias zero. The student then learns the wordings' map from a fresh start instead of
    /// bending the teacher's, which was fitted to the grammar's own wordings only.
    pub fresh_encoder: bool,
}

impl Default for DistillationConfig {
    fn default() -> Self {
        Self {
            batch_size: 256,
            learning_rate: 3e-4,
            probe_weight: 0.0,
            max_grad_norm: 1.0,
            seed: 0,
            adapter_hidden: 0,
            embedding_noise: 0.0,
            fresh_encoder: false,
        }
    }
}

/// One wording to teach.
#[derive(Debug, Clone)]
pub struct DistillationExample {
    /// The grammar instruction it means.
    pub instruction: String,
    /// Its program (for the program probe's read-out).
    pub program: Program,
    /// The sentence embedding of the wording (as the embedder gives it).
    pub wording_embedding: Vec<f32>,
    /// The sentence embedding of the instruction itself.
    pub instruction_embedding: Vec<f32>,
    /// Teach this wording the teacher's own code of it instead of its instruction's (learning
    /// without forgetting): a wording the teacher already reads keeps what it meant, so that
    /// only the other wordings move the encoder. Held-out wordings are always measured against
    /// their instruction's code.
    pub keep_own_code: bool,
}

impl DistillationExample {
    /// The embedding whose teacher code this wording is taught: its own when it keeps its code,
    /// its instruction's otherwise.
    fn target_embedding(&self) -> &[f32] {
        if self.keep_own_code {
            &self.wording_embedding
        } else {
            &self.instruction_embedding
        }
    }
}

/// How far the codes of a set of wordings are from their instructions'.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CodeFit {
    /// Mean squared distance per code value between a wording's code and its instruction's.
    pub loss: f64,
    /// Share of wordings from whose code the program probe reads the whole program right
    /// (NaN when the weights have no probe).
    pub probe_accuracy: f64,
}

/// How the codes of the held-out instructions fit.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct HeldOutFit {
    /// Every wording of the held-out instructions.
    pub wordings: CodeFit,
    /// Their own (grammar) wordings only: how far the student has drifted from the teacher on
    /// instructions it was not shown (0 loss for the teacher).
    pub instructions: CodeFit,
}

/// One epoch's figures.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DistillationStats {
    /// Epochs done.
    pub epoch: usize,
    /// Mean loss over the epoch's steps.
    pub train_loss: f64,
    /// The held-out instructions after the epoch.
    pub held_out: HeldOutFit,
    /// Wall time of the epoch, seconds.
    pub seconds: f64,
}

/// Wordings as rows: standardised embeddings `[N, embedding_dim]`, the teacher's codes of their
/// instructions `[N, part_dim]`, and the probe's targets `[N, probe::HEADS]`.
struct Rows {
    embeddings: Tensor,
    codes: Tensor,
    probe_targets: Tensor,
}

impl Rows {
    fn len(&self) -> usize {
        self.embeddings.dims()[0]
    }

    fn select(&self, rows: &[usize]) -> candle_core::Result<(Tensor, Tensor, Tensor)> {
        let index = Tensor::from_vec(
            rows.iter().map(|&r| r as u32).collect::<Vec<_>>(),
            rows.len(),
            self.embeddings.device(),
        )?;
        Ok((
            self.embeddings.index_select(&index, 0)?,
            self.codes.index_select(&index, 0)?,
            self.probe_targets.index_select(&index, 0)?,
        ))
    }
}

/// A distillation in progress: the student encoder inside a copy of the trained transformer.
pub struct InstructionDistiller {
    config: DistillationConfig,
    weights: BehaviorWeightsConfig,
    varmap: VarMap,
    model: BehaviorTransformer,
    probe: Option<ProgramProbe>,
    encoder: Vec<Var>,
    optimizer: candle_nn::AdamW,
    train: Rows,
    held_out: Rows,
    held_out_own: Rows,
    rng: ChaCha8Rng,
    epoch: usize,
}

impl InstructionDistiller {
    /// Starts from the trained transformer in `dir` (`behavior.{safetensors,json}`): its
    /// encoder gives the target codes of `examples`' instructions, then is the student.
    /// `embedder_id` names the embedder of `examples`' embeddings. For an ensemble
    /// ([`crate::transformer::BehaviorConfig::instruction_encoders`] above one) the target is the
    /// members' mean code, the code its body reads, and every member learns through that mean.
    ///
    /// # Errors
    /// [`BehaviorError::EmbedderMismatch`] when the weights were trained with another
    /// embedder; [`BehaviorError::NotDistillable`] when `examples` is empty, an embedding has another
    /// size than the weights', the held-out or training share is empty, or the weights lack a
    /// tensor of the transformer; [`BehaviorError::Io`], [`BehaviorError::Config`] or candle
    /// errors for unreadable or malformed files.
    pub fn new(
        dir: &Path,
        embedder_id: &str,
        examples: &[DistillationExample],
        config: DistillationConfig,
    ) -> Result<Self, BehaviorError> {
        let mut weights = BehaviorWeightsConfig::read(&dir.join("behavior.json"))?;
        let dim = weights.model.embedding_dim;
        let own_adapter = weights.model.embedding_adapter;
        if own_adapter > 0 && ![0, own_adapter].contains(&config.adapter_hidden) {
            return Err(BehaviorError::NotDistillable(format!(
                "{} has an instruction adapter of {own_adapter} hidden units; ask for that size or none, not {}",
                dir.display(),
                config.adapter_hidden
            )));
        }
        let Some(first) = examples.first() else {
            return Err(BehaviorError::NotDistillable(
                "no wordings were given".into(),
            ));
        };
        weights.check_embedder(embedder_id, first.wording_embedding.len())?;
        if let Some(bad) = examples
            .iter()
            .find(|e| e.wording_embedding.len() != dim || e.instruction_embedding.len() != dim)
        {
            return Err(BehaviorError::NotDistillable(format!(
                "a wording of '{}' has a {}-d embedding and its instruction a {}-d one, where the weights in {} read {dim}-d embeddings of '{}'",
                bad.instruction,
                bad.wording_embedding.len(),
                bad.instruction_embedding.len(),
                dir.display(),
                weights.model.embedder_id
            )));
        }
        let device = Device::Cpu;
        let path = dir.join("behavior.safetensors");
        let bytes = std::fs::read(&path).map_err(BehaviorError::io(&path))?;
        let tensors = candle_core::safetensors::load_buffer(&bytes, &device)?;
        let varmap = VarMap::new();
        {
            let mut data = varmap
                .data()
                .lock()
                .map_err(|_| candle_core::Error::Msg("variable map poisoned".into()))?;
            for (name, tensor) in &tensors {
                data.insert(name.clone(), Var::from_tensor(tensor)?);
            }
        }
        let added = if own_adapter == 0 && config.adapter_hidden > 0 {
            weights.model.embedding_adapter = config.adapter_hidden;
            new_adapter(&varmap, dim, config.adapter_hidden, config.seed)?
        } else {
            0
        };
        let vb = VarBuilder::from_varmap(&varmap, DType::F32, &device);
        let model = BehaviorTransformer::new(weights.model.clone(), vb.clone())?;
        let probe = tensors
            .keys()
            .any(|k| k.starts_with(PROBE_PREFIX))
            .then(|| ProgramProbe::new(weights.model.part_dim, vb.pp(PROBE_PREFIX)))
            .transpose()?;
        let expected = tensors.len() + added;
        let built = varmap.all_vars().len();
        if built != expected {
            return Err(BehaviorError::NotDistillable(format!(
                "{} lacks {} of the transformer's tensors; give the folder of a complete train_behavior run",
                path.display(),
                built - expected
            )));
        }
        let encoder = ilc_policy::optim::sorted_vars_where(&varmap, is_instruction_encoder_tensor)?;
        let optimizer = ilc_policy::optim::adam_over(encoder.clone(), config.learning_rate)?;
        let (train, held_out): (Vec<_>, Vec<_>) = examples
            .iter()
            .partition(|e| !is_held_out_instruction(&e.instruction));
        if train.is_empty() || held_out.is_empty() {
            return Err(BehaviorError::NotDistillable(format!(
                "{} training and {} held-out wordings: give wordings of at least a few dozen instructions",
                train.len(),
                held_out.len()
            )));
        }
        let rows = |set: &[&DistillationExample],
                    target: fn(&DistillationExample) -> &[f32]|
         -> Result<Rows, BehaviorError> {
            let standardised =
                |pick: fn(&DistillationExample) -> &[f32]| -> candle_core::Result<Tensor> {
                    let flat: Vec<f32> = set
                        .iter()
                        .flat_map(|e| weights.normalize_embedding(pick(e)))
                        .collect();
                    Tensor::from_vec(flat, (set.len(), dim), &device)
                };
            let codes =
                in_chunks(&standardised(target)?, |x| model.encode_instruction(x))?.detach();
            let targets: Vec<u8> = set
                .iter()
                .flat_map(|e| probe::targets(&e.program))
                .collect();
            Ok(Rows {
                embeddings: standardised(|e| &e.wording_embedding)?,
                codes,
                probe_targets: Tensor::from_vec(targets, (set.len(), probe::HEADS), &device)?
                    .to_dtype(DType::U32)?,
            })
        };
        let own: Vec<&DistillationExample> = held_out
            .iter()
            .copied()
            .filter(|e| e.wording_embedding == e.instruction_embedding)
            .collect();
        let (train, held_out, held_out_own) = (
            rows(&train, DistillationExample::target_embedding)?,
            rows(&held_out, |e| &e.instruction_embedding)?,
            rows(&own, |e| &e.instruction_embedding)?,
        );
        if config.fresh_encoder {
            redraw(&encoder, config.seed)?;
        }
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
            weights,
            varmap,
            model,
            probe,
            encoder,
            optimizer,
            train,
            held_out,
            held_out_own,
            epoch: 0,
        })
    }

    /// (training, held-out) wordings.
    pub fn sizes(&self) -> (usize, usize) {
        (self.train.len(), self.held_out.len())
    }

    /// How the student's codes of the held-out instructions fit the teacher's now.
    ///
    /// # Errors
    /// candle errors.
    pub fn held_out_fit(&self) -> Result<HeldOutFit, BehaviorError> {
        Ok(HeldOutFit {
            wordings: self.fit(&self.held_out)?,
            instructions: self.fit(&self.held_out_own)?,
        })
    }

    fn fit(&self, rows: &Rows) -> Result<CodeFit, BehaviorError> {
        if rows.len() == 0 {
            return Ok(CodeFit {
                loss: f64::NAN,
                probe_accuracy: f64::NAN,
            });
        }
        let codes = in_chunks(&rows.embeddings, |x| self.model.encode_instruction(x))?;
        let loss = (codes.clone() - &rows.codes)?
            .sqr()?
            .mean_all()?
            .to_scalar::<f32>()? as f64;
        let probe_accuracy = match &self.probe {
            None => f64::NAN,
            Some(probe) => {
                let right = probe.all_heads_correct(&codes, &rows.probe_targets)?;
                right.mean_all()?.to_scalar::<f32>()? as f64
            }
        };
        Ok(CodeFit {
            loss,
            probe_accuracy,
        })
    }

    /// One pass over the training wordings in a random order, then the held-out fit.
    ///
    /// # Errors
    /// candle errors.
    pub fn epoch(&mut self) -> Result<DistillationStats, BehaviorError> {
        let start = std::time::Instant::now();
        let mut order: Vec<usize> = (0..self.train.len()).collect();
        order.shuffle(&mut self.rng);
        let (mut total, mut steps) = (0.0, 0usize);
        for batch in order.chunks(self.config.batch_size.max(1)) {
            let (mut embeddings, codes, probe_targets) = self.train.select(batch)?;
            if self.config.embedding_noise > 0.0 {
                let noise = gaussian(
                    embeddings.elem_count(),
                    self.config.embedding_noise,
                    &mut self.rng,
                );
                let noise = Tensor::from_vec(noise, embeddings.shape(), &Device::Cpu)?;
                embeddings = (embeddings + noise)?;
            }
            let student = self.model.encode_instruction(&embeddings)?;
            let mut loss = candle_nn::loss::mse(&student, &codes)?;
            if let Some(probe) = self
                .probe
                .as_ref()
                .filter(|_| self.config.probe_weight > 0.0)
            {
                let probe_loss = probe.loss(&student, &probe_targets)?;
                loss = (loss + (probe_loss * self.config.probe_weight)?)?;
            }
            let mut grads = loss.backward()?;
            ilc_policy::optim::clip_grad_norm(
                &mut grads,
                &self.encoder,
                self.config.max_grad_norm,
            )?;
            self.optimizer.step(&grads)?;
            total += loss.to_scalar::<f32>()? as f64;
            steps += 1;
        }
        self.epoch += 1;
        Ok(DistillationStats {
            epoch: self.epoch,
            train_loss: total / steps.max(1) as f64,
            held_out: self.held_out_fit()?,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Writes the transformer with the student encoder to `out` (`behavior.safetensors` and
    /// `behavior.json`, each atomically), its provenance the teacher's followed by
    /// `provenance`.
    ///
    /// # Errors
    /// [`BehaviorError::Io`] and candle errors.
    pub fn save(&self, out: &Path, provenance: &str) -> Result<(), BehaviorError> {
        let config = BehaviorWeightsConfig {
            provenance: format!("{}; then {provenance}", self.weights.provenance),
            ..self.weights.clone()
        };
        save_weights(&self.varmap, &config, out)
    }
}

/// Puts a new instruction adapter of `hidden` units into `varmap`: its first layer uniform in
/// ±1/sqrt(`dim`) (seeded), its bias and its output layer zero, so that it adds nothing until
/// it learns. Returns the number of tensors added.
fn new_adapter(
    varmap: &VarMap,
    dim: usize,
    hidden: usize,
    seed: u64,
) -> Result<usize, BehaviorError> {
    use rand::Rng;
    let device = Device::Cpu;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xada9);
    let bound = 1.0 / (dim as f32).sqrt();
    let first: Vec<f32> = (0..hidden * dim)
        .map(|_| rng.random_range(-bound..bound))
        .collect();
    let tensors = [
        ("0.weight", Tensor::from_vec(first, (hidden, dim), &device)?),
        ("0.bias", Tensor::zeros(hidden, DType::F32, &device)?),
        (
            "1.weight",
            Tensor::zeros((dim, hidden), DType::F32, &device)?,
        ),
        ("1.bias", Tensor::zeros(dim, DType::F32, &device)?),
    ];
    let mut data = varmap
        .data()
        .lock()
        .map_err(|_| candle_core::Error::Msg("variable map poisoned".into()))?;
    for (name, tensor) in &tensors {
        data.insert(
            format!("{ADAPTER_PREFIX}.{name}"),
            Var::from_tensor(tensor)?,
        );
    }
    Ok(tensors.len())
}

/// Redraws `vars` in place (seeded): each matrix `[out, in]` uniform in ±1/sqrt(in), each bias
/// zero.
fn redraw(vars: &[Var], seed: u64) -> Result<(), BehaviorError> {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xf2e5);
    for var in vars {
        let fresh = match *var.dims() {
            [out, fan_in] => {
                let bound = 1.0 / (fan_in as f32).sqrt();
                let values: Vec<f32> = (0..out * fan_in)
                    .map(|_| rng.random_range(-bound..bound))
                    .collect();
                Tensor::from_vec(values, (out, fan_in), &Device::Cpu)?
            }
            _ => var.zeros_like()?,
        };
        var.set(&fresh)?;
    }
    Ok(())
}

/// `count` draws of a zero-mean Gaussian of deviation `deviation` (Box-Muller on `rng`).
fn gaussian(count: usize, deviation: f64, rng: &mut ChaCha8Rng) -> Vec<f32> {
    use rand::Rng;
    (0..count)
        .map(|_| {
            let u: f64 = 1.0 - rng.random::<f64>();
            let v: f64 = rng.random();
            (deviation * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
        })
        .collect()
}

/// `f` over the rows of `x` in chunks of [`MEASURE_CHUNK`], concatenated.
fn in_chunks(
    x: &Tensor,
    f: impl Fn(&Tensor) -> candle_core::Result<Tensor>,
) -> candle_core::Result<Tensor> {
    let n = x.dims()[0];
    let parts = (0..n)
        .step_by(MEASURE_CHUNK)
        .map(|start| f(&x.narrow(0, start, MEASURE_CHUNK.min(n - start))?))
        .collect::<candle_core::Result<Vec<_>>>()?;
    Tensor::cat(&parts, 0)
}
