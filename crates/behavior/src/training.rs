//! Training the behavior transformer on demonstrations: 80:20 split by demonstration, state
//! normalisation from the training split, padded mini-batches, cross-entropy over the four heads,
//! Adam (1e-4 in the paper) with gradient-norm clipping, per-epoch train/test accuracy (share of
//! ticks where all four heads are right; on the test split also per category), atomic
//! checkpoints. Each instruction may come with several wordings of the same meaning (see
//! [`crate::augment`]): training draws one per demonstration and batch, accuracy is measured on
//! the instruction's own wording. Optionally, a [`crate::probe::ProgramProbe`] on the
//! instruction encoder learns what many more instructions mean than the demonstrations hold.
//!
//! Saved weights: `behavior.safetensors` + `behavior.json` ([`BehaviorWeightsConfig`]), which
//! records the embedder the transformer was trained with; loading it with an embedder of another
//! id or size is a clear error.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::{AdamW, Optimizer, VarBuilder, VarMap};
use ilc_policy::optim::SeededVarMap;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::demonstrations::{
    Dataset, PROGRESS_DIM, SEGMENT_DIM, STATE_DIM, SegmentClock, push_progress_code,
};
use crate::grammar::{Category, Program};
use crate::probe::{self, ProgramProbe};
use crate::transformer::{
    BehaviorConfig, BehaviorTransformer, Precision, all_correct, heads_correct,
    is_instruction_encoder_tensor, loss,
};

/// Errors of training and loading the behavior transformer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BehaviorError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A config file is invalid.
    #[error("{path}: {message}")]
    Config { path: String, message: String },
    /// The weights were trained with another embedder.
    #[error(
        "these behavior weights were trained with embedder '{trained}' ({trained_dim}-d) but '{given}' ({given_dim}-d) was given; use the same embedder or retrain"
    )]
    EmbedderMismatch {
        trained: String,
        trained_dim: usize,
        given: String,
        given_dim: usize,
    },
    /// A tick's state has the wrong number of values.
    #[error(
        "a tick's state has {got} values where {STATE_DIM} (robot state, footsteps and seconds since the instruction) are needed"
    )]
    StateSize { got: usize },
    /// The transformer's input size does not match what its state gives.
    #[error(
        "the transformer reads {model} values per tick but the state gives {inputs} (progress code {progress_code}, segment code {segment_code}); build it with state_dim = model_state_dim(progress_code, segment_code)"
    )]
    InputSize {
        model: usize,
        inputs: usize,
        progress_code: bool,
        segment_code: bool,
    },
    /// An instruction of the dataset has no embedding.
    #[error("no embedding for instruction '{0}'")]
    MissingEmbedding(String),
    /// The dataset is too small to split.
    #[error(
        "the dataset has {0} usable demonstrations; at least 2 are needed for a train/test split"
    )]
    TooSmall(usize),
    /// Two transformers that cannot be interpolated ([`crate::interpolation::interpolate`]).
    #[error("cannot interpolate: {0}")]
    NotInterpolable(String),
    /// Transformers that cannot be joined into an ensemble ([`crate::ensemble::join`]).
    #[error("cannot join into an ensemble: {0}")]
    NotJoinable(String),
    /// An instruction encoder that cannot be distilled as asked
    /// ([`crate::distillation::InstructionDistiller`]).
    #[error("cannot distil the instruction encoder: {0}")]
    NotDistillable(String),
    /// An instruction embedding of the wrong size.
    #[error(
        "an instruction embedding has {got} values where the transformer reads {expected}; embed with the embedder its weights were trained with"
    )]
    EmbeddingSize { expected: usize, got: usize },
    /// A [`crate::clauses::ClauseReader`] given another number of wording embeddings than it
    /// has wordings.
    #[error(
        "{got} wording embeddings for the clause reader's {expected} wordings; embed every one of ClauseReader::wordings(), in order"
    )]
    WordingCount { expected: usize, got: usize },
    /// candle failed.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}

impl BehaviorError {
    /// The [`BehaviorError::Io`] of an operation on `path`, for `map_err`.
    pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> Self + use<> {
        let path = path.display().to_string();
        move |source| Self::Io {
            path: path.clone(),
            source,
        }
    }
}

/// Whether the instruction's examples are held out of the program probe's (and the
/// instruction distillation's) training: a tenth of the instructions, by a hash of the text,
/// the same on every run.
pub(crate) fn is_held_out_instruction(instruction: &str) -> bool {
    instruction
        .bytes()
        .fold(0u32, |h, b| h.wrapping_mul(31).wrapping_add(b as u32))
        .is_multiple_of(10)
}

/// Training hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BehaviorTrainConfig {
    /// Seed of the split and the batch order.
    pub seed: u64,
    /// Epochs.
    pub epochs: usize,
    /// Demonstrations (or, for a model with an attention span, windows) per mini-batch.
    pub batch_size: usize,
    /// Adam learning rate at the start (the paper: 1e-4).
    pub learning_rate: f64,
    /// The learning rate falls linearly over the `epochs` to this share of `learning_rate`
    /// (1 keeps it constant).
    pub final_learning_rate_fraction: f64,
    /// Gradient-norm clip.
    pub max_grad_norm: f64,
    /// Share of demonstrations held out for testing.
    pub test_fraction: f64,
    /// Weight of the program probe's loss (when probe examples are given).
    pub probe_weight: f64,
    /// Probe examples per optimiser step.
    pub probe_batch: usize,
    /// Loss weight of the ticks after a demonstration's first change of target (later segments
    /// and the stop ticks), relative to 1 for the first segment. A model that never switches is
    /// right on the first segments, which are most ticks; weighting the rest pushes training out
    /// of that solution. Accuracy is always counted unweighted.
    pub switch_weight: f64,
    /// Length in ticks of the training windows (0: whole demonstrations for a model that
    /// attends to every tick, windows of twice the span for one with an attention span; see
    /// [`BehaviorTrainer`]). Short windows in large batches show many instructions and moments
    /// per optimiser step. 1 trains every layer as a per-tick network (attention to the tick
    /// itself), which shows the most instructions and moments per step; its queries and keys
    /// get no gradient, so a model that attends to more ticks at 50 Hz then averages its
    /// history with untrained attention: run such weights with an attention span of 1, or
    /// continue them (`init_from`) on longer windows.
    pub window_ticks: usize,
    /// Whether the transformer reads the progress code beside the state (see
    /// [`BehaviorWeightsConfig::progress_code`]); its `state_dim` must be
    /// [`model_state_dim`] of this and `segment_code`.
    pub progress_code: bool,
    /// Whether the transformer reads the segment code (see
    /// [`BehaviorWeightsConfig::segment_code`]).
    pub segment_code: bool,
    /// Whether the instruction encoders (and their adapters) stay as they are, only the body
    /// after them training: e.g. to teach distilled students' shared body more demonstrations
    /// without touching what their encoders learnt of paraphrases.
    pub freeze_instruction_encoders: bool,
}

impl Default for BehaviorTrainConfig {
    fn default() -> Self {
        Self {
            seed: 3,
            epochs: 20,
            batch_size: 16,
            learning_rate: 1e-4,
            final_learning_rate_fraction: 1.0,
            max_grad_norm: 1.0,
            test_fraction: 0.2,
            probe_weight: 1.0,
            probe_batch: 64,
            switch_weight: 1.0,
            window_ticks: 0,
            progress_code: false,
            segment_code: false,
            freeze_instruction_encoders: false,
        }
    }
}

/// Values per tick the transformer reads: the state ([`STATE_DIM`]), followed by its progress
/// code ([`PROGRESS_DIM`]) when `progress_code`, then the segment code ([`SEGMENT_DIM`]) when
/// `segment_code`.
pub fn model_state_dim(progress_code: bool, segment_code: bool) -> usize {
    STATE_DIM
        + if progress_code { PROGRESS_DIM } else { 0 }
        + if segment_code { SEGMENT_DIM } else { 0 }
}

/// `behavior.json`: everything needed to run trained weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BehaviorWeightsConfig {
    /// Network sizes and the embedder id.
    pub model: BehaviorConfig,
    /// `false` (every file written before this field): the transformer reads the state as
    /// [`crate::demonstrations::push_behavior_state`] writes it. `true`: followed by its
    /// progress code ([`crate::demonstrations::push_progress_code`]).
    #[serde(default)]
    pub progress_code: bool,
    /// `false` (every file written before this field): nothing more. `true`: followed by the
    /// segment code ([`SegmentClock::push_code`]), the seconds and footsteps since the
    /// transformer's own command last changed.
    #[serde(default)]
    pub segment_code: bool,
    /// Per-dimension mean of the transformer's input (training split).
    pub state_mean: Vec<f32>,
    /// Per-dimension standard deviation of the transformer's input.
    pub state_std: Vec<f32>,
    /// Per-dimension mean of the language embedding over the training split's instructions
    /// (empty in older files: the embedding enters as it is).
    #[serde(default)]
    pub embedding_mean: Vec<f32>,
    /// Per-dimension standard deviation of the language embedding (empty: none). Sentence
    /// embeddings share a large common component and differ by a few hundredths per
    /// dimension; standardised, the instruction is as loud in the token as the state is.
    #[serde(default)]
    pub embedding_std: Vec<f32>,
    /// Epochs trained.
    pub epochs: usize,
    /// How the weights were produced.
    pub provenance: String,
}

impl BehaviorWeightsConfig {
    /// Reads a `behavior.json`.
    ///
    /// # Errors
    /// [`BehaviorError::Io`] when it cannot be read, [`BehaviorError::Config`] when it does not
    /// parse.
    pub fn read(json: &Path) -> Result<Self, BehaviorError> {
        let text = std::fs::read_to_string(json).map_err(BehaviorError::io(json))?;
        serde_json::from_str(&text).map_err(|e| BehaviorError::Config {
            path: json.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Writes it as `json`, atomically (a temporary file, then a rename).
    ///
    /// # Errors
    /// [`BehaviorError::Io`] when it cannot be written.
    pub fn write(&self, json: &Path) -> Result<(), BehaviorError> {
        let tmp = json.with_extension("tmp");
        let text = serde_json::to_string_pretty(self).map_err(|e| BehaviorError::Config {
            path: json.display().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(&tmp, text).map_err(BehaviorError::io(&tmp))?;
        std::fs::rename(&tmp, json).map_err(BehaviorError::io(json))
    }

    /// Values per tick the transformer reads ([`model_state_dim`]).
    pub fn input_dim(&self) -> usize {
        model_state_dim(self.progress_code, self.segment_code)
    }

    /// Turns one tick's state, the values of `buffer` from `start` on ([`STATE_DIM`] of them,
    /// as [`crate::demonstrations::push_behavior_state`] writes them), into the transformer's
    /// input in place: the progress code and the segment code appended when the weights read
    /// them, then every value standardised. `clock` is this instruction's [`SegmentClock`]:
    /// it is set to this tick here; give it the command of the tick
    /// ([`SegmentClock::observe`]) once it is known.
    ///
    /// # Errors
    /// [`BehaviorError::StateSize`] when `buffer` holds another number of values from `start`.
    pub fn model_input(
        &self,
        buffer: &mut Vec<f32>,
        start: usize,
        clock: &mut SegmentClock,
    ) -> Result<(), BehaviorError> {
        let (footsteps, seconds) = state_counts(buffer, start)?;
        clock.at(footsteps, seconds);
        if self.progress_code {
            push_progress_code(buffer, footsteps, seconds);
        }
        if self.segment_code {
            clock.push_code(buffer);
        }
        for ((v, m), s) in buffer[start..]
            .iter_mut()
            .zip(&self.state_mean)
            .zip(&self.state_std)
        {
            *v = (*v - m) / s;
        }
        Ok(())
    }

    /// The embedding as the transformer reads it (standardised with the training split's
    /// statistics; unchanged for older weights without them).
    pub fn normalize_embedding(&self, embedding: &[f32]) -> Vec<f32> {
        if self.embedding_mean.len() != embedding.len()
            || self.embedding_std.len() != embedding.len()
        {
            return embedding.to_vec();
        }
        embedding
            .iter()
            .zip(&self.embedding_mean)
            .zip(&self.embedding_std)
            .map(|((v, m), s)| (v - m) / s)
            .collect()
    }

    /// Checks that an embedder of `id` and `dim` matches the one the weights were trained with.
    ///
    /// # Errors
    /// [`BehaviorError::EmbedderMismatch`].
    pub fn check_embedder(&self, id: &str, dim: usize) -> Result<(), BehaviorError> {
        if id != self.model.embedder_id || dim != self.model.embedding_dim {
            return Err(BehaviorError::EmbedderMismatch {
                trained: self.model.embedder_id.clone(),
                trained_dim: self.model.embedding_dim,
                given: id.to_string(),
                given_dim: dim,
            });
        }
        Ok(())
    }
}

/// One epoch's figures.
#[derive(Debug, Clone, Serialize)]
pub struct EpochStats {
    /// Epoch number (1-based).
    pub epoch: usize,
    /// Mean training loss.
    pub train_loss: f64,
    /// Training accuracy (all four heads right, share of ticks).
    pub train_accuracy: f64,
    /// Test accuracy.
    pub test_accuracy: f64,
    /// Test accuracy per category, in [`Category::ALL`] order (NaN for a category without
    /// test demonstrations).
    pub test_accuracy_by_category: [f64; 3],
    /// Test accuracy of each head alone (x-velocity, y-velocity, turn-rate, stop flag; share
    /// of ticks): which decision the misses are.
    pub test_accuracy_by_head: [f64; 4],
    /// Test accuracy of the compositions by part of the program, in [`ProgramPart::ALL`]
    /// order (NaN for a part without ticks): where in a sequence the misses are.
    pub test_composition_by_part: [f64; 3],
    /// Test accuracy on the demonstrations whose instruction no training demonstration has
    /// (NaN if there are none): generalisation to new sentences, not recall.
    pub test_accuracy_new_instructions: f64,
    /// Share of the test ticks that belong to such demonstrations.
    pub test_new_instruction_share: f64,
    /// Program-probe accuracy (all heads right) on its held-out instructions (NaN without a
    /// probe).
    pub probe_accuracy: f64,
    /// Wall time of the epoch (s).
    pub seconds: f64,
}

/// Where a tick lies in its demonstration's program, read from the targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgramPart {
    /// Before the first change of target (the first segment of a sequence).
    First,
    /// After it, while the program runs (the later segment, timed from the first one's end).
    Later,
    /// The stop flag is on: the program has finished.
    Finished,
}

impl ProgramPart {
    /// The parts in the order [`EpochStats::test_composition_by_part`] reports them.
    pub const ALL: [Self; 3] = [Self::First, Self::Later, Self::Finished];

    /// The part of every tick of a demonstration, given its targets (4 per tick: x, y, turn
    /// class, stop flag).
    pub fn of_ticks(targets: &[u8]) -> Vec<Self> {
        let first = targets.get(..4).unwrap_or_default();
        let mut switched = false;
        targets
            .chunks_exact(4)
            .map(|tick| {
                switched |= tick != first;
                if tick[3] == 1 {
                    Self::Finished
                } else if switched {
                    Self::Later
                } else {
                    Self::First
                }
            })
            .collect()
    }
}

/// An instruction for the program probe: a wording, its embedding and the program of the
/// grammar instruction it words.
#[derive(Debug, Clone)]
pub struct ProbeExample {
    /// The grammar instruction.
    pub instruction: String,
    /// The embedding of one of its wordings.
    pub embedding: Vec<f32>,
    /// What it means.
    pub program: Program,
}

/// Probe examples ready for batches: standardised embeddings and targets.
#[derive(Default)]
struct ProbeSet {
    embeddings: Vec<f32>,
    targets: Vec<u32>,
}

impl ProbeSet {
    fn len(&self) -> usize {
        self.targets.len() / probe::HEADS
    }

    fn push(&mut self, embedding: Vec<f32>, program: &Program) {
        self.embeddings.extend(embedding);
        self.targets
            .extend(probe::targets(program).iter().map(|&c| c as u32));
    }

    /// Rows `rows` as `([n, dim] embeddings, [n, HEADS] targets)`.
    fn batch(&self, rows: &[usize], dim: usize) -> candle_core::Result<(Tensor, Tensor)> {
        let mut e = Vec::with_capacity(rows.len() * dim);
        let mut t = Vec::with_capacity(rows.len() * probe::HEADS);
        for &r in rows {
            e.extend_from_slice(&self.embeddings[r * dim..(r + 1) * dim]);
            t.extend_from_slice(&self.targets[r * probe::HEADS..(r + 1) * probe::HEADS]);
        }
        Ok((
            Tensor::from_vec(e, (rows.len(), dim), &Device::Cpu)?,
            Tensor::from_vec(t, (rows.len(), probe::HEADS), &Device::Cpu)?,
        ))
    }
}

/// Ticks `start..start + len` of demonstration `demo` of the dataset.
#[derive(Debug, Clone, Copy)]
struct Piece {
    demo: usize,
    start: usize,
    len: usize,
}

/// Accuracy over a set of demonstrations, as [`EpochStats`] reports it (shares of ticks).
struct Accuracy {
    overall: f64,
    by_category: [f64; 3],
    by_head: [f64; 4],
    composition_by_part: [f64; 3],
    new_instructions: f64,
    new_instruction_share: f64,
}

/// A padded training batch (shapes in [`BehaviorTrainer::batch`]).
struct Batch {
    embedding: Tensor,
    states: Tensor,
    positions: Tensor,
    targets: [Tensor; 4],
    weights: Tensor,
}

/// Embeddings of each instruction's wordings, the instruction's own wording first.
pub type WordingEmbeddings = HashMap<String, Vec<Vec<f32>>>;

/// A trainer over a dataset with the embeddings of each instruction's wordings.
pub struct BehaviorTrainer {
    config: BehaviorTrainConfig,
    weights: BehaviorWeightsConfig,
    varmap: VarMap,
    model: BehaviorTransformer,
    probe: ProgramProbe,
    probe_train: ProbeSet,
    probe_test: ProbeSet,
    optimizer: AdamW,
    train: Vec<usize>,
    test: Vec<usize>,
    dataset: Dataset,
    embeddings: WordingEmbeddings,
    /// With [`BehaviorTrainConfig::freeze_instruction_encoders`]: the language part
    /// (`part_dim` values) of each instruction's wordings, computed at the first epoch (after
    /// [`Self::init_from`]) so that training runs the encoders once per wording, not per row.
    frozen_parts: Option<WordingEmbeddings>,
    rng: ChaCha8Rng,
    epoch: usize,
}

impl BehaviorTrainer {
    /// Splits the dataset 80:20 by demonstration and builds a fresh transformer of the paper's
    /// sizes for an embedder of `embedder_id`.
    ///
    /// # Errors
    /// [`BehaviorError::MissingEmbedding`], [`BehaviorError::TooSmall`], candle errors.
    pub fn new(
        config: BehaviorTrainConfig,
        model_config: BehaviorConfig,
        dataset: Dataset,
        embeddings: WordingEmbeddings,
    ) -> Result<Self, BehaviorError> {
        let usable: Vec<usize> = (0..dataset.index.demos.len())
            .filter(|&k| dataset.index.demos[k].length > 0)
            .collect();
        for k in &usable {
            let text = &dataset.index.demos[*k].instruction;
            if embeddings.get(text).is_none_or(|w| w.is_empty()) {
                return Err(BehaviorError::MissingEmbedding(text.clone()));
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let (mut train, mut test) = (Vec::new(), Vec::new());
        for range in dataset.part_ranges() {
            let mut part: Vec<usize> = range
                .filter(|&k| dataset.index.demos[k].length > 0)
                .collect();
            part.shuffle(&mut rng);
            let n_test = if part.len() < 2 {
                0
            } else {
                ((part.len() as f64 * config.test_fraction).round() as usize)
                    .clamp(1, part.len() - 1)
            };
            test.extend_from_slice(&part[..n_test]);
            train.extend_from_slice(&part[n_test..]);
        }
        if train.is_empty() || test.is_empty() {
            return Err(BehaviorError::TooSmall(usable.len()));
        }
        let inputs = model_state_dim(config.progress_code, config.segment_code);
        if model_config.state_dim != inputs {
            return Err(BehaviorError::InputSize {
                model: model_config.state_dim,
                inputs,
                progress_code: config.progress_code,
                segment_code: config.segment_code,
            });
        }
        let (state_mean, state_std) = state_statistics(&dataset, &train, inputs);
        let (embedding_mean, embedding_std) = embedding_statistics(&dataset, &train, &embeddings);
        let device = Device::Cpu;
        let varmap = VarMap::new();
        let vb = SeededVarMap::var_builder(&varmap, config.seed ^ 0x1417, DType::F32, &device);
        let model = BehaviorTransformer::new(model_config.clone(), vb.clone())?;
        let probe = ProgramProbe::new(model_config.part_dim, vb.pp("program_probe"))?;
        let optimizer = ilc_policy::optim::adam_over(
            trained_vars(&varmap, config.freeze_instruction_encoders)?,
            config.learning_rate,
        )?;
        Ok(Self {
            weights: BehaviorWeightsConfig {
                model: model_config,
                progress_code: config.progress_code,
                segment_code: config.segment_code,
                state_mean,
                state_std,
                embedding_mean,
                embedding_std,
                epochs: 0,
                provenance: String::new(),
            },
            config,
            varmap,
            model,
            probe,
            probe_train: ProbeSet::default(),
            probe_test: ProbeSet::default(),
            optimizer,
            train,
            test,
            dataset,
            embeddings,
            frozen_parts: None,
            rng,
            epoch: 0,
        })
    }

    /// Starts from the weights (transformer and program probe) of an earlier run's
    /// `behavior.safetensors` in `dir`, trained with the same sizes and embedder, together with
    /// the input statistics it was trained with (state and embedding standardisation, from
    /// `behavior.json`), so that it is measured and continued on the inputs it learnt, as the
    /// robot runs it. The attention span may differ (it shapes no weight): e.g. weights trained
    /// tick by tick, continued on longer windows with a span.
    ///
    /// # Errors
    /// [`BehaviorError::Config`] when `dir`'s `behavior.json` has other sizes or another
    /// embedder; I/O and candle errors (a missing or mis-shaped tensor is named).
    pub fn init_from(&mut self, dir: &Path) -> Result<(), BehaviorError> {
        let json = dir.join("behavior.json");
        let mut earlier = BehaviorWeightsConfig::read(&json)?;
        earlier.model.attention_ticks = self.weights.model.attention_ticks;
        if earlier.model != self.weights.model {
            return Err(BehaviorError::Config {
                path: json.display().to_string(),
                message: format!(
                    "its model {:?} differs from this run's {:?}: start from weights of the same sizes and embedder",
                    earlier.model, self.weights.model
                ),
            });
        }
        self.varmap.load(dir.join("behavior.safetensors"))?;
        self.weights.state_mean = earlier.state_mean;
        self.weights.state_std = earlier.state_std;
        self.weights.embedding_mean = earlier.embedding_mean;
        self.weights.embedding_std = earlier.embedding_std;
        Ok(())
    }

    /// Gives the program probe its instructions: those of the test split's demonstrations are
    /// dropped (the test measures instructions the network has not been taught), a tenth of the
    /// rest (by instruction) is held out to measure the probe. Returns the (train, held-out)
    /// example counts.
    pub fn set_program_probe(&mut self, examples: Vec<ProbeExample>) -> (usize, usize) {
        let tested: std::collections::HashSet<&str> = self
            .test
            .iter()
            .map(|&k| self.dataset.index.demos[k].instruction.as_str())
            .collect();
        let (mut train, mut held_out) = (ProbeSet::default(), ProbeSet::default());
        for example in examples {
            if tested.contains(example.instruction.as_str()) {
                continue;
            }
            let set = if is_held_out_instruction(&example.instruction) {
                &mut held_out
            } else {
                &mut train
            };
            set.push(
                self.weights.normalize_embedding(&example.embedding),
                &example.program,
            );
        }
        self.probe_train = train;
        self.probe_test = held_out;
        (self.probe_train.len(), self.probe_test.len())
    }

    fn probe_accuracy(&self) -> Result<f64, BehaviorError> {
        let n = self.probe_test.len();
        if n == 0 {
            return Ok(f64::NAN);
        }
        let rows: Vec<usize> = (0..n).collect();
        let mut correct = 0.0;
        for chunk in rows.chunks(512) {
            let (e, t) = self
                .probe_test
                .batch(chunk, self.weights.model.embedding_dim)?;
            let encoded = self.model.encode_instruction(&e)?;
            correct += self
                .probe
                .all_heads_correct(&encoded, &t)?
                .sum_all()?
                .to_scalar::<f32>()? as f64;
        }
        Ok(correct / n as f64)
    }

    /// Demonstrations in the (train, test) splits.
    pub fn split_sizes(&self) -> (usize, usize) {
        (self.train.len(), self.test.len())
    }

    /// The held-out demonstrations (indices into the dataset), set by set.
    pub fn test_demos(&self) -> &[usize] {
        &self.test
    }

    /// The padded batch of `pieces`, piece `i` being ticks `start..start + len` of
    /// demonstration `demo` read with wording `wordings[i]`. Returns embeddings `[B, dim]`,
    /// states `[B, T, model_state_dim]` (standardised), positions `[B, T]`, the four targets `[B, T]` and tick
    /// weights `[B, T]`: 0 on padding, 1 on a first segment and `switch_weight` after it.
    fn batch(
        &self,
        pieces: &[Piece],
        wordings: &[usize],
        switch_weight: f32,
    ) -> Result<Batch, BehaviorError> {
        let device = Device::Cpu;
        let longest = pieces.iter().map(|p| p.len).max().unwrap_or(1).max(1);
        let b = pieces.len();
        let dim = self.weights.model.embedding_dim;
        let mut embedding = Vec::with_capacity(b * dim);
        let inputs = self.weights.model.state_dim;
        let mut states = vec![0f32; b * longest * inputs];
        let mut input = Vec::with_capacity(inputs);
        let mut positions = vec![0u32; b * longest];
        let mut targets = vec![vec![0u32; b * longest]; 4];
        let mut weights = vec![0f32; b * longest];
        for (row, (piece, &wording)) in pieces.iter().zip(wordings).enumerate() {
            let demo = &self.dataset.index.demos[piece.demo];
            embedding.extend(
                self.weights
                    .normalize_embedding(&self.embeddings[&demo.instruction][wording]),
            );
            let first_target = &self.dataset.targets[demo.offset * 4..demo.offset * 4 + 4];
            let mut switched = false;
            let mut clock = SegmentClock::default();
            for t in 0..piece.start + piece.len {
                let tick = demo.offset + t;
                let target: [u8; 4] = std::array::from_fn(|h| self.dataset.targets[tick * 4 + h]);
                switched |= target != *first_target;
                let state = &self.dataset.states[tick * STATE_DIM..(tick + 1) * STATE_DIM];
                match t.checked_sub(piece.start).map(|i| row * longest + i) {
                    Some(slot) => {
                        input.clear();
                        input.extend_from_slice(state);
                        self.weights.model_input(&mut input, 0, &mut clock)?;
                        states[slot * inputs..(slot + 1) * inputs].copy_from_slice(&input);
                        positions[slot] = t as u32;
                        for (h, out) in targets.iter_mut().enumerate() {
                            out[slot] = target[h] as u32;
                        }
                        weights[slot] = if switched { switch_weight } else { 1.0 };
                    }
                    None => clock.at(state[STATE_DIM - 2], state[STATE_DIM - 1]),
                }
                clock.observe(target);
            }
        }
        let [x, y, turn, stop] = targets
            .try_into()
            .map_err(|_| candle_core::Error::Msg("four heads".into()))?;
        let tgt = |v: Vec<u32>| Tensor::from_vec(v, (b, longest), &device);
        Ok(Batch {
            embedding: Tensor::from_vec(embedding, (b, dim), &device)?,
            states: Tensor::from_vec(states, (b, longest, inputs), &device)?,
            positions: Tensor::from_vec(positions, (b, longest), &device)?,
            targets: [tgt(x)?, tgt(y)?, tgt(turn)?, tgt(stop)?],
            weights: Tensor::from_vec(weights, (b, longest), &device)?,
        })
    }

    /// Whole demonstrations as pieces.
    fn whole(&self, demos: &[usize]) -> Vec<Piece> {
        demos
            .iter()
            .map(|&demo| Piece {
                demo,
                start: 0,
                len: self.dataset.index.demos[demo].length,
            })
            .collect()
    }

    /// One epoch's training pieces in random order. For a model that attends to every tick
    /// since the command, the whole demonstrations. For one with an attention span of `w`
    /// ticks ([`BehaviorConfig::attention_ticks`]), or with
    /// [`BehaviorTrainConfig::window_ticks`] set, each demonstration of `L` ticks gives
    /// `ceil(L / W)` windows of `W` consecutive ticks (`W` = `window_ticks`, by default `2w`)
    /// at uniformly random starts, keeping their positions since the command, so that a batch
    /// shows `batch_size` instructions. The later half of a `2w` window sees nearly what it
    /// sees at 50 Hz (every tick it attends to, but not all of their own history in the lower
    /// layers). Accuracy is measured on whole demonstrations either way, as the robot runs
    /// them.
    fn epoch_pieces(&mut self) -> Vec<Piece> {
        let window = match (self.config.window_ticks, self.weights.model.attention_ticks) {
            (0, None) => None,
            (0, Some(span)) => Some(2 * span.max(1)),
            (ticks, _) => Some(ticks),
        };
        let mut pieces = if let Some(window) = window {
            let mut pieces = Vec::new();
            for &demo in &self.train {
                let length = self.dataset.index.demos[demo].length;
                let len = window.min(length);
                for _ in 0..length.div_ceil(window) {
                    let start = self.rng.random_range(0..=length - len);
                    pieces.push(Piece { demo, start, len });
                }
            }
            pieces
        } else {
            self.whole(&self.train)
        };
        pieces.shuffle(&mut self.rng);
        pieces
    }

    /// Accuracy over `demos` read with their own wording (all four heads right); "new
    /// instructions" are those no training demonstration has.
    fn accuracy(&self, demos: &[usize]) -> Result<Accuracy, BehaviorError> {
        let trained: std::collections::HashSet<&str> = self
            .train
            .iter()
            .map(|&k| self.dataset.index.demos[k].instruction.as_str())
            .collect();
        let (mut new_correct, mut new_total) = (0.0, 0.0);
        let mut correct = [0.0; 3];
        let mut total = [0.0; 3];
        let mut head_correct = [0.0; 4];
        let mut part_correct = [0.0; 3];
        let mut part_total = [0.0; 3];
        for chunk in demos.chunks(self.config.batch_size.clamp(1, 16)) {
            let batch = self.batch(&self.whole(chunk), &vec![0; chunk.len()], 1.0)?;
            let logits = self.model.forward(&batch.embedding, &batch.states)?;
            let heads = heads_correct(&logits, &batch.targets)?;
            for (sum, head) in head_correct.iter_mut().zip(&heads) {
                *sum += head.mul(&batch.weights)?.sum_all()?.to_scalar::<f32>()? as f64;
            }
            let per_tick = all_correct(&heads)?.mul(&batch.weights)?;
            let per_demo = per_tick.sum(1)?.to_vec1::<f32>()?;
            let lengths = batch.weights.sum(1)?.to_vec1::<f32>()?;
            for (((&k, c), n), ticks) in chunk
                .iter()
                .zip(per_demo)
                .zip(lengths)
                .zip(per_tick.to_vec2::<f32>()?)
            {
                let demo = &self.dataset.index.demos[k];
                let slot = Category::ALL
                    .iter()
                    .position(|&x| x == demo.category)
                    .unwrap_or(0);
                correct[slot] += c as f64;
                total[slot] += n as f64;
                if !trained.contains(demo.instruction.as_str()) {
                    new_correct += c as f64;
                    new_total += n as f64;
                }
                if demo.category == Category::Composition {
                    let targets =
                        &self.dataset.targets[demo.offset * 4..(demo.offset + demo.length) * 4];
                    for (part, right) in ProgramPart::of_ticks(targets).into_iter().zip(ticks) {
                        let p = ProgramPart::ALL
                            .iter()
                            .position(|&x| x == part)
                            .unwrap_or(0);
                        part_correct[p] += right as f64;
                        part_total[p] += 1.0;
                    }
                }
            }
        }
        let share = |c: f64, n: f64| if n > 0.0 { c / n } else { f64::NAN };
        let ticks = total.iter().sum::<f64>().max(1.0);
        Ok(Accuracy {
            overall: correct.iter().sum::<f64>() / ticks,
            by_category: std::array::from_fn(|i| share(correct[i], total[i])),
            by_head: head_correct.map(|c| c / ticks),
            composition_by_part: std::array::from_fn(|i| share(part_correct[i], part_total[i])),
            new_instructions: share(new_correct, new_total),
            new_instruction_share: new_total / ticks,
        })
    }

    /// One epoch over the training split; then train and test accuracy.
    ///
    /// # Errors
    /// candle errors.
    pub fn epoch(&mut self) -> Result<EpochStats, BehaviorError> {
        let started = std::time::Instant::now();
        let order = self.epoch_pieces();
        let vars = trained_vars(&self.varmap, self.config.freeze_instruction_encoders)?;
        if self.config.freeze_instruction_encoders && self.frozen_parts.is_none() {
            self.frozen_parts = Some(self.language_parts()?);
        }
        let (mut loss_sum, mut batches) = (0.0, 0.0);
        let batch_size = self.config.batch_size.max(1);
        let batches_per_epoch = order.len().div_ceil(batch_size) as f64;
        let epochs = self.config.epochs.max(1) as f64;
        for (k, chunk) in order.chunks(batch_size).enumerate() {
            let progress = ((self.epoch as f64 + k as f64 / batches_per_epoch) / epochs).min(1.0);
            let fraction = 1.0 - (1.0 - self.config.final_learning_rate_fraction) * progress;
            self.optimizer
                .set_learning_rate(self.config.learning_rate * fraction);
            let wordings: Vec<usize> = chunk
                .iter()
                .map(|piece| {
                    let instruction = &self.dataset.index.demos[piece.demo].instruction;
                    self.rng.random_range(0..self.embeddings[instruction].len())
                })
                .collect();
            let batch = self.batch(chunk, &wordings, self.config.switch_weight as f32)?;
            let logits = match &self.frozen_parts {
                Some(parts) => {
                    let rows: Vec<f32> = chunk
                        .iter()
                        .zip(&wordings)
                        .flat_map(|(piece, &w)| {
                            let instruction = &self.dataset.index.demos[piece.demo].instruction;
                            parts[instruction][w].iter().copied()
                        })
                        .collect();
                    let part_dim = self.weights.model.part_dim;
                    let encoded = Tensor::from_vec(rows, (chunk.len(), part_dim), &Device::Cpu)?;
                    self.model
                        .forward_encoded_at(&encoded, &batch.states, &batch.positions)?
                }
                None => self
                    .model
                    .forward_at(&batch.embedding, &batch.states, &batch.positions)?,
            };
            let mut l = loss(&logits, &batch.targets, &batch.weights)?;
            if self.probe_train.len() > 0 && self.config.probe_weight > 0.0 {
                let rows: Vec<usize> = (0..self.config.probe_batch.max(1))
                    .map(|_| self.rng.random_range(0..self.probe_train.len()))
                    .collect();
                let (pe, pt) = self
                    .probe_train
                    .batch(&rows, self.weights.model.embedding_dim)?;
                let probe_loss = self.probe.loss(&self.model.encode_instruction(&pe)?, &pt)?;
                l = (l + probe_loss.affine(self.config.probe_weight, 0.0)?)?;
            }
            let mut grads = l.backward()?;
            ilc_policy::optim::clip_grad_norm(&mut grads, &vars, self.config.max_grad_norm)?;
            self.optimizer.step(&grads)?;
            loss_sum += l.to_scalar::<f32>()? as f64;
            batches += 1.0;
        }
        self.epoch += 1;
        self.weights.epochs = self.epoch;
        let mut stats = self.evaluate()?;
        stats.train_loss = loss_sum / batches;
        stats.seconds = started.elapsed().as_secs_f64();
        Ok(stats)
    }

    /// The language part of every wording of every instruction, by the current encoders.
    fn language_parts(&self) -> Result<WordingEmbeddings, BehaviorError> {
        let mut parts = WordingEmbeddings::new();
        for (instruction, wordings) in &self.embeddings {
            let normalised: Vec<f32> = wordings
                .iter()
                .flat_map(|w| self.weights.normalize_embedding(w))
                .collect();
            let dim = self.weights.model.embedding_dim;
            let embedding = Tensor::from_vec(normalised, (wordings.len(), dim), &Device::Cpu)?;
            let encoded = self
                .model
                .encode_instruction(&embedding)?
                .to_vec2::<f32>()?;
            parts.insert(instruction.clone(), encoded);
        }
        Ok(parts)
    }

    /// Train and test accuracy (and the probe's) of the current weights, without training:
    /// e.g. of weights loaded with [`Self::init_from`], measured as the robot runs them
    /// (whole demonstrations, the model's own attention span). `train_loss` is NaN and
    /// `seconds` the time the measurement took.
    ///
    /// # Errors
    /// candle errors.
    pub fn evaluate(&self) -> Result<EpochStats, BehaviorError> {
        let started = std::time::Instant::now();
        let test = self.accuracy(&self.test)?;
        Ok(EpochStats {
            epoch: self.epoch,
            train_loss: f64::NAN,
            train_accuracy: self.accuracy(&self.train)?.overall,
            test_accuracy: test.overall,
            test_accuracy_by_category: test.by_category,
            test_accuracy_by_head: test.by_head,
            test_composition_by_part: test.composition_by_part,
            test_accuracy_new_instructions: test.new_instructions,
            test_new_instruction_share: test.new_instruction_share,
            probe_accuracy: self.probe_accuracy()?,
            seconds: started.elapsed().as_secs_f64(),
        })
    }

    /// Writes `behavior.safetensors` and `behavior.json` into `dir`, each atomically.
    ///
    /// # Errors
    /// I/O or candle errors.
    pub fn save(&self, dir: &Path, provenance: &str) -> Result<(), BehaviorError> {
        let config = BehaviorWeightsConfig {
            provenance: provenance.to_string(),
            ..self.weights.clone()
        };
        save_weights(&self.varmap, &config, dir)
    }
}

/// The footsteps and seconds since the instruction of the one tick's state that `buffer` holds
/// from `start` on (its last two values).
///
/// # Errors
/// [`BehaviorError::StateSize`] when `buffer` holds another number of values from `start`.
/// The variables of `varmap` the optimiser trains, by name: all, or all but the instruction
/// encoders' when `freeze_instruction_encoders`.
fn trained_vars(
    varmap: &VarMap,
    freeze_instruction_encoders: bool,
) -> candle_core::Result<Vec<candle_core::Var>> {
    ilc_policy::optim::sorted_vars_where(varmap, |name| {
        !(freeze_instruction_encoders && is_instruction_encoder_tensor(name))
    })
}

/// Writes `varmap` as `dir/behavior.safetensors` and `config` as `dir/behavior.json`, each
/// atomically (a temporary file, then a rename), creating `dir`.
///
/// # Errors
/// [`BehaviorError::Io`] and candle errors.
pub(crate) fn save_weights(
    varmap: &VarMap,
    config: &BehaviorWeightsConfig,
    dir: &Path,
) -> Result<(), BehaviorError> {
    std::fs::create_dir_all(dir).map_err(BehaviorError::io(dir))?;
    let weights = dir.join("behavior.safetensors");
    let tmp = weights.with_extension("tmp");
    varmap.save(&tmp)?;
    std::fs::rename(&tmp, &weights).map_err(BehaviorError::io(&weights))?;
    config.write(&dir.join("behavior.json"))
}

fn state_counts(buffer: &[f32], start: usize) -> Result<(f32, f32), BehaviorError> {
    let got = buffer.len().saturating_sub(start);
    if got != STATE_DIM {
        return Err(BehaviorError::StateSize { got });
    }
    Ok((buffer[start + STATE_DIM - 2], buffer[start + STATE_DIM - 1]))
}

/// Per-dimension mean and standard deviation (floored at 1e-3) of the state over every tick of
/// `demos`, extended to the transformer's `inputs` values with mean 0 and deviation 1 for the
/// codes after it.
fn state_statistics(dataset: &Dataset, demos: &[usize], inputs: usize) -> (Vec<f32>, Vec<f32>) {
    let mut sum = vec![0f64; STATE_DIM];
    let mut sq = vec![0f64; STATE_DIM];
    let mut n = 0f64;
    for &k in demos {
        let d = &dataset.index.demos[k];
        for state in dataset.states[d.offset * STATE_DIM..(d.offset + d.length) * STATE_DIM]
            .chunks_exact(STATE_DIM)
        {
            for (j, &v) in state.iter().enumerate() {
                let v = v as f64;
                sum[j] += v;
                sq[j] += v * v;
            }
            n += 1.0;
        }
    }
    // The codes stay 0 or 1 (mean 0, deviation 1): standardised, a count that the training
    // split rarely reaches would enter as a huge value the one time it is reached.
    let mean: Vec<f64> = sum.iter().map(|s| s / n.max(1.0)).collect();
    let mut std: Vec<f32> = sq
        .iter()
        .zip(&mean)
        .map(|(q, m)| ((q / n.max(1.0) - m * m).max(0.0).sqrt().max(1e-3)) as f32)
        .collect();
    let mut mean: Vec<f32> = mean.into_iter().map(|m| m as f32).collect();
    mean.resize(inputs.max(STATE_DIM), 0.0);
    std.resize(inputs.max(STATE_DIM), 1.0);
    (mean, std)
}

/// Per-dimension mean and standard deviation (floored at 1e-4) of the embeddings of every
/// wording of the distinct instructions of `demos`.
fn embedding_statistics(
    dataset: &Dataset,
    demos: &[usize],
    embeddings: &WordingEmbeddings,
) -> (Vec<f32>, Vec<f32>) {
    let mut texts: Vec<&str> = demos
        .iter()
        .map(|&k| dataset.index.demos[k].instruction.as_str())
        .collect();
    texts.sort_unstable();
    texts.dedup();
    let vectors: Vec<&Vec<f32>> = texts
        .iter()
        .filter_map(|t| embeddings.get(*t))
        .flatten()
        .collect();
    let dim = vectors.first().map_or(0, |v| v.len());
    let n = vectors.len().max(1) as f64;
    let mean: Vec<f64> = (0..dim)
        .map(|j| vectors.iter().map(|v| v[j] as f64).sum::<f64>() / n)
        .collect();
    let std = (0..dim)
        .map(|j| {
            let variance = vectors
                .iter()
                .map(|v| (v[j] as f64 - mean[j]).powi(2))
                .sum::<f64>()
                / n;
            variance.sqrt().max(1e-4) as f32
        })
        .collect();
    (mean.into_iter().map(|m| m as f32).collect(), std)
}

/// A trained behavior transformer ready for 50 Hz inference.
pub struct TrainedBehavior {
    /// Its configuration (sizes, embedder, normalisation).
    pub config: BehaviorWeightsConfig,
    /// The network.
    pub model: BehaviorTransformer,
}

impl TrainedBehavior {
    /// Loads `behavior.safetensors` + `behavior.json` from `dir`.
    ///
    /// # Errors
    /// [`BehaviorError::Io`], [`BehaviorError::Config`], candle errors naming a misshapen tensor.
    pub fn load(dir: &Path) -> Result<Self, BehaviorError> {
        let json = dir.join("behavior.json");
        let config = BehaviorWeightsConfig::read(&json)?;
        let inputs = config.input_dim();
        if config.state_mean.len() != inputs
            || config.state_std.len() != inputs
            || config.model.state_dim != inputs
        {
            return Err(BehaviorError::Config {
                path: json.display().to_string(),
                message: format!(
                    "state size {} is not this version's {inputs} (robot state, footsteps and seconds since the instruction{}{}); \
                     retrain with train_behavior on demonstrations from generate_demos",
                    config.model.state_dim,
                    if config.progress_code {
                        ", progress code"
                    } else {
                        ""
                    },
                    if config.segment_code {
                        ", segment code"
                    } else {
                        ""
                    }
                ),
            });
        }
        let weights = dir.join("behavior.safetensors");
        let bytes = std::fs::read(&weights).map_err(BehaviorError::io(&weights))?;
        let vb = VarBuilder::from_buffered_safetensors(bytes, DType::F32, &Device::Cpu)?;
        let model = BehaviorTransformer::new(config.model.clone(), vb)?;
        Ok(Self { config, model })
    }

    /// The same transformer with its weights in `precision`, for faster inference
    /// ([`BehaviorTransformer::rounded`]).
    ///
    /// # Errors
    /// candle errors.
    pub fn rounded(&self, precision: Precision) -> Result<Self, BehaviorError> {
        Ok(Self {
            config: self.config.clone(),
            model: self.model.rounded(precision)?,
        })
    }
}
