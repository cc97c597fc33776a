//! Loading the whole language-controlled stack for the examples: the locomotion policy's
//! config, the behavior transformer, the embedder (cached in memory) checked against the
//! transformer, the compiled robot, and the simulator configuration at the paper's 2 kHz.

use std::path::{Path, PathBuf};

use anyhow::Context;
use ilc_behavior::clauses::{ClauseReader, CompositionReading};
use ilc_behavior::controller::GentleBounds;
use ilc_behavior::lexicon::reading_form;
use ilc_behavior::paraphrase::Shape;
use ilc_behavior::training::TrainedBehavior;
use ilc_behavior::transformer::Precision;
use ilc_eval::grid::Stack;
use ilc_interrupt::classifier::{Detector, DetectorConfig};
use ilc_interrupt::gate::DetectorGate;
use ilc_language::{CachedEmbedder, Device, Embedder, ModelSource, Pooling};
use ilc_policy::PolicyConfig;
use ilc_sim::{CassieModel, SimConfig};

/// The default locomotion policy: the fourth PPO fine-tune, which meets every bar of the
/// locomotion issue (`assets/README.md`).
pub const DEFAULT_POLICY: &str = "assets/policy/ppo_finetune_averaged";

/// The default behavior transformer (since session 42): trained on the demonstrations of
/// [`DEFAULT_POLICY`] with order-aware instruction embeddings
/// (`ilc_language::Pooling::MeanAndHalfDifference`, `assets/behavior/order30`), continued by one
/// DAgger iteration on compositions it executed itself (`assets/behavior/dagger31`), then its
/// instruction encoder taught wide paraphrases without physics by nine distillations
/// (`distill_instructions`: session 32's three, session 35's three with more parallel commands,
/// session 36's three with single gerunds too), whose instruction encoders it averages; then
/// the body after the encoders (encoders frozen) taught 2,100 more demonstrations of parallel
/// commands, which the grammar's uniform draw had almost never shown it running past 3 s
/// (`assets/behavior/ensemble38`); and last, the weights 0.35 of the way back from that body
/// to the one before it (`interpolate_behavior --fraction 0.65`), which keeps the parallel
/// commands and gives back the single side-steps and turns the new body had lost
/// (`assets/behavior/ensemble39`); and since session 42 its nine encoders distilled as one
/// (their mean code) on wordings with step counts said first, counts without "for" and a
/// repeated verb left out ("turn left, then right"), then halfway back (`interpolate_behavior
/// --fraction 0.5`; the body is unchanged); and since session 45 three such distillations
/// of `ensemble39`'s encoders (seeds 40 to 42) with walks and side-steps also said "without
/// turning" and runs "at top speed", their weights averaged and not taken back
/// (`assets/behavior/ensemble45`); since session 52 that soup's encoder also taught 757
/// paraphrases of the single instructions written blind, every generator wording keeping its
/// code (`distill_instructions --written-wordings --keep-wide-codes`, `assets/behavior/written52`);
/// since session 56 taught 1,632 more written lines as well (commands in context and two-move
/// commands, clause by clause) with every canonical composition of the grammar kept at its code
/// (`--canonical-anchors`, `assets/behavior/written53ab`); since session 57 taught 795 more
/// written lines too (how a move is to be done, two-move commands in context;
/// `assets/behavior/written57`).
/// The shipped detectors, trained on mean-pooled embeddings, read its embeddings' mean block
/// ([`GateArgs::config`]).
pub const DEFAULT_BEHAVIOR: &str = "assets/behavior/written57";

/// The command-line options that pick the stack, shared by the protocol examples.
#[derive(Debug, Clone, clap::Args)]
pub struct StackArgs {
    /// Locomotion policy folder.
    #[arg(long, default_value = DEFAULT_POLICY)]
    pub policy: PathBuf,
    /// Behavior transformer folder.
    #[arg(long, default_value = DEFAULT_BEHAVIOR)]
    pub behavior: PathBuf,
    /// Embedder: a local model folder or a hub id (default: the installed all-MiniLM-L6-v2).
    #[arg(long)]
    pub model: Option<String>,
    /// Threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Episodes each thread steps in lockstep with batched network calls. Results depend on it
    /// (rounding of the batched products), not on `--threads` or `--shard`.
    #[arg(long, default_value_t = DEFAULT_LANES)]
    pub lanes: usize,
    /// Run the behavior transformer on the few-row kernel with its weights in this precision
    /// (faster; f16 and int8 move its logits by their rounding, see
    /// `BehaviorTransformer::rounded`). Default: as trained, in candle.
    #[arg(long, value_enum)]
    pub transformer_weights: Option<WeightPrecision>,
}

/// The precisions `--transformer-weights` takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WeightPrecision {
    /// The trained weights, unrounded.
    F32,
    /// Rounded to f16.
    F16,
    /// Rounded to 8-bit integers, one scale per weight row.
    Int8,
}

impl From<WeightPrecision> for Precision {
    fn from(precision: WeightPrecision) -> Self {
        match precision {
            WeightPrecision::F32 => Precision::F32,
            WeightPrecision::F16 => Precision::F16,
            WeightPrecision::Int8 => Precision::Int8,
        }
    }
}

/// Lockstep lanes per thread by default: the batched tick costs 0.67 ms per robot at 16 lanes
/// against 3.0 ms alone (`cargo bench -p ilc-behavior --bench tick`).
pub const DEFAULT_LANES: usize = 16;

impl StackArgs {
    /// Loads the stack these options name.
    ///
    /// # Errors
    /// As [`LoadedStack::load`].
    pub fn load(&self) -> anyhow::Result<LoadedStack> {
        let stack = LoadedStack::load(&self.policy, &self.behavior, self.model.as_deref())?;
        match self.transformer_weights {
            Some(precision) => stack.with_transformer_weights(precision.into()),
            None => Ok(stack),
        }
    }

    /// `--threads`, or every core.
    pub fn threads(&self) -> usize {
        self.threads.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
    }
}

/// Loads the embedder `model` (a folder or hub id; the installed all-MiniLM-L6-v2 when `None`)
/// on the CPU, a BERT-family model with `pooling` (`None`: the model's own).
///
/// # Errors
/// A bad `model` argument, or the loader's error.
pub fn load_embedder(
    model: Option<&str>,
    pooling: Option<Pooling>,
) -> anyhow::Result<Box<dyn Embedder>> {
    let source = match model {
        Some(m) => ModelSource::parse(m)?,
        None => ModelSource::default_model()?,
    };
    Ok(ilc_language::load_pooled(&source, pooling, &Device::Cpu)?)
}

/// Everything the protocol needs, owned.
pub struct LoadedStack {
    /// The locomotion policy's folder.
    pub policy_dir: PathBuf,
    /// Its configuration.
    pub policy: PolicyConfig,
    /// The behavior transformer.
    pub behavior: TrainedBehavior,
    /// The embedder, memoised.
    pub embedder: CachedEmbedder<Box<dyn Embedder>>,
    /// The compiled robot.
    pub model: CassieModel,
    /// The policy's training simulator configuration at 2 kHz physics.
    pub sim: SimConfig,
}

impl LoadedStack {
    /// Loads the policy from `policy_dir`, the transformer from `behavior_dir` and the embedder
    /// `model` (a folder or hub id; the installed all-MiniLM-L6-v2 when `None`).
    ///
    /// # Errors
    /// Any loading error, or an embedder other than the transformer was trained with.
    pub fn load(
        policy_dir: &Path,
        behavior_dir: &Path,
        model: Option<&str>,
    ) -> anyhow::Result<Self> {
        let policy = PolicyConfig::load(&policy_dir.join("policy.json"))
            .context("loading the locomotion policy")?;
        let behavior =
            TrainedBehavior::load(behavior_dir).context("loading the behavior transformer")?;
        // The pooling the transformer was trained with (order-aware or the model's own).
        let pooling = Pooling::in_model_id(&behavior.config.model.embedder_id);
        let embedder = CachedEmbedder::in_memory(load_embedder(model, pooling)?);
        behavior
            .config
            .check_embedder(embedder.model_id(), embedder.dim())?;
        let mut sim = policy.sim.clone();
        sim.physics_rate_hz = 2000.0;
        Ok(Self {
            policy_dir: policy_dir.to_path_buf(),
            policy,
            behavior,
            embedder,
            model: CassieModel::embedded()?,
            sim,
        })
    }

    /// The same stack with the behavior transformer's weights in `precision` on the few-row
    /// kernel ([`TrainedBehavior::rounded`]).
    ///
    /// # Errors
    /// candle errors.
    pub fn with_transformer_weights(self, precision: Precision) -> anyhow::Result<Self> {
        Ok(Self {
            behavior: self
                .behavior
                .rounded(precision)
                .with_context(|| format!("rounding the behavior transformer to {precision:?}"))?,
            ..self
        })
    }

    /// A reader of compositions clause by clause for this stack's transformer
    /// ([`ClauseReader`]): every wording of every single instruction embedded and encoded.
    ///
    /// # Errors
    /// Embedder and candle errors.
    pub fn clause_reader(&self) -> anyhow::Result<ClauseReader> {
        let wordings = ClauseReader::wordings();
        let texts: Vec<&str> = wordings
            .iter()
            .map(|(_, wording)| wording.as_str())
            .collect();
        let embeddings = self
            .embedder
            .embed_batch(&texts)
            .context("embedding the clause reader's wordings")?;
        Ok(ClauseReader::new(&self.behavior, &embeddings)?)
    }

    /// `text` as the stack reads it with `reader`: the text that drives the transformer (the
    /// canonical instruction a composition is read as clause by clause,
    /// [`ClauseReader::read_instruction`]; else, when `text`'s [`reading_form`] is an
    /// instruction of the grammar, that instruction in the grammar's canonical wording
    /// ([`Shape::canonical`]: the parser reads "side-step right while turning left" right, but
    /// the transformer, given it as typed, got 1.5 % of its ticks right in session 59, and
    /// 100 % without the hyphen); else the reading form) and the reading.
    ///
    /// # Errors
    /// Embedder and candle errors.
    pub fn read(
        &self,
        reader: &ClauseReader,
        text: &str,
    ) -> Result<(String, Option<CompositionReading>), ReadFailure> {
        let read = reading_form(text);
        let reading = reader.read_instruction(&self.behavior, &read, |clause| {
            self.embedder.embed(clause).map_err(ReadFailure::from)
        })?;
        let said = match reading.as_ref().and_then(|r| r.canonical.clone()) {
            Some(canonical) => canonical,
            None => Shape::of(&read).map_or(read, |shape| shape.canonical()),
        };
        Ok((said, reading))
    }

    /// The embedding that drives the transformer for `text`, in `framings`
    /// ([`ilc_language::embed_in_framings`]): with a `reader`, a composition outside the
    /// grammar is read clause by clause and, when its clauses make an instruction of the
    /// grammar, that canonical instruction is embedded instead (the reading is returned too);
    /// the text is read, and any other text embedded, in its [`reading_form`] (lower case, no
    /// end punctuation, untaught motion words in taught ones). Without a reader, `text` is
    /// embedded as it is.
    ///
    /// # Errors
    /// Embedder and candle errors.
    pub fn instruction_embedding(
        &self,
        text: &str,
        reader: Option<&ClauseReader>,
        framings: &[String],
    ) -> anyhow::Result<(Vec<f32>, Option<CompositionReading>)> {
        let (said, reading) = match reader {
            Some(reader) => self
                .read(reader, text)
                .with_context(|| format!("reading '{text}' clause by clause"))?,
            None => (text.to_string(), None),
        };
        let embedding = ilc_language::embed_in_framings(&self.embedder, &said, framings)
            .with_context(|| format!("embedding '{said}'"))?;
        Ok((embedding, reading))
    }

    /// The borrowed view the protocol runs on, stepping `lanes` episodes per thread in lockstep.
    pub fn stack(&self, lanes: usize) -> Stack<'_> {
        Stack {
            lanes,
            model: &self.model,
            sim: self.sim.clone(),
            policy_dir: &self.policy_dir,
            behavior: &self.behavior,
            embedder: &self.embedder,
        }
    }
}

/// Why a text could not be read clause by clause.
#[derive(Debug, thiserror::Error)]
pub enum ReadFailure {
    /// The embedder failed on a clause.
    #[error(transparent)]
    Language(#[from] ilc_language::LanguageError),
    /// The transformer's instruction encoder failed.
    #[error(transparent)]
    Behavior(#[from] ilc_behavior::training::BehaviorError),
}

/// The stack's embedder, reading each composition outside the grammar clause by clause first
/// and every other command in its [`reading_form`] ([`LoadedStack::instruction_embedding`]): what the demo
/// hands its live and scripted sessions. Its embeddings are those of the canonical instructions it reads, so no cache
/// should key on its model id, which is the stack embedder's (the transformer checks it).
pub struct ClauseReadingEmbedder<'a> {
    stack: &'a LoadedStack,
    reader: ClauseReader,
    readings: std::sync::Mutex<Vec<(String, String)>>,
}

impl<'a> ClauseReadingEmbedder<'a> {
    /// Wraps `stack`'s embedder with a [`LoadedStack::clause_reader`].
    ///
    /// # Errors
    /// Embedder and candle errors.
    pub fn new(stack: &'a LoadedStack) -> anyhow::Result<Self> {
        Ok(Self {
            stack,
            reader: stack.clause_reader()?,
            readings: std::sync::Mutex::new(Vec::new()),
        })
    }

    /// Every text read otherwise than typed so far (a composition as the grammar's canonical
    /// instruction, or a command with untaught words in taught ones: its [`reading_form`]), with
    /// what it was read as, in order.
    pub fn readings(&self) -> Vec<(String, String)> {
        self.readings
            .lock()
            .map(|readings| readings.clone())
            .unwrap_or_default()
    }
}

impl Embedder for ClauseReadingEmbedder<'_> {
    fn dim(&self) -> usize {
        self.stack.embedder.dim()
    }

    fn model_id(&self) -> &str {
        self.stack.embedder.model_id()
    }

    fn mean_block_model_id(&self) -> Option<&str> {
        self.stack.embedder.mean_block_model_id()
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, ilc_language::LanguageError> {
        let (said, reading) = self.stack.read(&self.reader, text).map_err(|e| {
            ilc_language::LanguageError::Prepare {
                text: text.chars().take(80).collect(),
                message: e.to_string(),
            }
        })?;
        let read_otherwise = reading.is_some_and(|r| r.canonical.is_some())
            || said != ilc_behavior::clauses::tidy(text);
        if read_otherwise && let Ok(mut readings) = self.readings.lock() {
            readings.push((text.to_string(), said.clone()));
        }
        self.stack.embedder.embed(&said)
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, ilc_language::LanguageError> {
        texts.iter().map(|text| self.embed(text)).collect()
    }
}

/// The command-line options that pick the learned detector gate.
#[derive(Debug, Clone, clap::Args)]
pub struct GateArgs {
    /// Detector folder (detector.safetensors + detector.json, from `train_detector`).
    #[arg(long, default_value = "assets/detector/adversarial")]
    pub detector: PathBuf,
    /// Decision threshold on P(unstable); default: the one stored with the detector.
    #[arg(long)]
    pub threshold: Option<f32>,
    /// A deferred instruction switches only after the detector has judged it stable on this
    /// many consecutive ticks (1: the paper's rule, at the first such tick). An instruction
    /// judged stable on arrival switches at once either way.
    #[arg(long, default_value_t = 1)]
    pub release_ticks: u32,
    /// While a risky instruction waits, run this instruction instead of the previous one when
    /// the detector judges switching to it stable (beyond the paper; e.g. "stop": step in
    /// place until the switch is safe). Default: keep the previous one, the paper's rule.
    #[arg(long, conflicts_with = "gentle_acceleration")]
    pub detour: Option<String>,
    /// Switch a risky instruction at once, gently, instead of deferring it (beyond the paper):
    /// the command sent to the policy approaches the new instruction's at most at this
    /// acceleration (m/s² forward and sideways, rad/s² turning; the default policy's own command
    /// ramp is 0.5). Default: defer, the paper's rule.
    #[arg(long)]
    pub gentle_acceleration: Option<f64>,
    /// A gentle switch's bound while a command component slows down towards zero (m/s² and
    /// rad/s²; `inf`: at once, at the policy's own command ramp). Default: the
    /// `--gentle-acceleration`, the same both ways.
    #[arg(long, requires = "gentle_acceleration")]
    pub gentle_deceleration: Option<f64>,
    /// Watch every instruction after its switch (beyond the paper): at the first tick the
    /// detector gives the running instruction P(unstable) at least this in the current state,
    /// every later change of its commands is made gently, within the gentle switch's bounds, up
    /// to the next instruction. Default: judge an instruction only before its switch.
    #[arg(long, requires = "gentle_acceleration")]
    pub monitor_threshold: Option<f32>,
    /// The monitor also watches a protocol episode's first instruction, which starts without
    /// the gate, from its first tick (in `eval_interruptions`; in `demo` every instruction
    /// passes the gate, so the monitor watches each anyway).
    #[arg(long, requires = "monitor_threshold")]
    pub monitor_first_instruction: bool,
}

impl GateArgs {
    /// Loads the detector, checks that it reads `embedder`'s embeddings, and returns its
    /// configuration and the threshold in use. A detector reads them when it was trained with
    /// `embedder`, or with the same model's mean pooling when `embedder` pools order-aware (it
    /// then reads their mean block, [`ilc_language::Pooling::mean_block`]).
    ///
    /// # Errors
    /// A missing or corrupt detector, or one trained with another embedder.
    pub fn config(&self, embedder: &dyn Embedder) -> anyhow::Result<(DetectorConfig, f32)> {
        let (detector, threshold, _) = self.load(embedder)?;
        Ok((detector.config().clone(), threshold))
    }

    /// As [`GateArgs::config`], with the detector itself and whether it reads mean blocks.
    fn load(&self, embedder: &dyn Embedder) -> anyhow::Result<(Detector, f32, bool)> {
        let detector = Detector::load(&self.detector).with_context(|| {
            format!(
                "loading the detector from {} (train one with `cargo run --release --example train_detector`, or run without the gate)",
                self.detector.display()
            )
        })?;
        let trained_with = detector.config().embedder_id.as_str();
        let reads_mean_blocks = trained_with != embedder.model_id();
        anyhow::ensure!(
            !reads_mean_blocks || embedder.mean_block_model_id() == Some(trained_with),
            "the detector in {} was trained with embedder {trained_with}, not {} (train one for this transformer's embedder with `train_detector`)",
            self.detector.display(),
            embedder.model_id()
        );
        let threshold = self.threshold.unwrap_or(detector.config().threshold);
        Ok((detector, threshold, reads_mean_blocks))
    }

    /// The gentle switch's bounds, if risky instructions switch gently.
    pub fn gentle_bounds(&self) -> Option<GentleBounds> {
        let acceleration = self.gentle_acceleration?;
        Some(GentleBounds {
            speeding_up: [acceleration; 3],
            slowing_down: [self.gentle_deceleration.unwrap_or(acceleration); 3],
        })
    }

    /// A fresh gate (one per robot); `embedder` embeds the detour instruction.
    ///
    /// # Errors
    /// As [`GateArgs::config`]; a gentle acceleration that is not positive and finite; a detour
    /// that is not an instruction of the grammar, or that cannot be embedded.
    pub fn gate(&self, embedder: &dyn Embedder) -> anyhow::Result<DetectorGate> {
        let (detector, threshold, reads_mean_blocks) = self.load(embedder)?;
        let mut gate =
            DetectorGate::new(detector, threshold).with_release_ticks(self.release_ticks);
        if reads_mean_blocks {
            gate = gate.reading_mean_blocks();
        }
        if let Some(bounds) = self.gentle_bounds() {
            bounds.check().context(
                "--gentle-acceleration must be a positive number and --gentle-deceleration a positive number or inf (m/s² and rad/s²)",
            )?;
            gate = gate.with_gentle_switch(bounds);
            if let Some(threshold) = self.monitor_threshold {
                anyhow::ensure!(
                    (0.0..=1.0).contains(&threshold),
                    "--monitor-threshold {threshold} must be a probability, from 0 to 1"
                );
                gate = gate.with_monitor(threshold, bounds);
                if self.monitor_first_instruction {
                    gate = gate.monitoring_first_instructions();
                }
            }
        }
        let Some(detour) = &self.detour else {
            return Ok(gate);
        };
        ilc_behavior::parse(detour)
            .with_context(|| format!("--detour \"{detour}\" is not an instruction"))?;
        Ok(gate.with_detour(embedder.embed(detour)?))
    }
}
