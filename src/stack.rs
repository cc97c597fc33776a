//! Loading the whole language-controlled stack for the examples: the locomotion policy's
//! config, the behavior transformer, the embedder (cached in memory) checked against the
//! transformer, the compiled robot, and the simulator configuration at the paper's 2 kHz.

use std::path::{Path, PathBuf};

use anyhow::Context;
use ilc_behavior::training::TrainedBehavior;
use ilc_eval::grid::Stack;
use ilc_interrupt::classifier::{Detector, DetectorConfig};
use ilc_interrupt::gate::DetectorGate;
use ilc_language::{CachedEmbedder, Device, Embedder, ModelSource};
use ilc_policy::PolicyConfig;
use ilc_sim::{CassieModel, SimConfig};

/// The command-line options that pick the stack, shared by the protocol examples.
#[derive(Debug, Clone, clap::Args)]
pub struct StackArgs {
    /// Locomotion policy folder.
    #[arg(long, default_value = "assets/policy")]
    pub policy: PathBuf,
    /// Behavior transformer folder.
    #[arg(long, default_value = "assets/behavior")]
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
    /// Run the behavior transformer's layers with f16 weights (faster; its logits move by the
    /// rounding, see `BehaviorTransformer::half_precision`).
    #[arg(long)]
    pub half_precision: bool,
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
        if self.half_precision {
            stack.into_half_precision()
        } else {
            Ok(stack)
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
        let source = match model {
            Some(m) => ModelSource::parse(m)?,
            None => ModelSource::default_model()?,
        };
        let embedder = CachedEmbedder::in_memory(ilc_language::load(&source, &Device::Cpu)?);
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

    /// The same stack with the behavior transformer's layers in f16
    /// ([`TrainedBehavior::half_precision`]).
    ///
    /// # Errors
    /// candle errors.
    pub fn into_half_precision(self) -> anyhow::Result<Self> {
        Ok(Self {
            behavior: self
                .behavior
                .half_precision()
                .context("rounding the behavior transformer to f16")?,
            ..self
        })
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

/// The command-line options that pick the learned detector gate.
#[derive(Debug, Clone, clap::Args)]
pub struct GateArgs {
    /// Detector folder (detector.safetensors + detector.json, from `train_detector`).
    #[arg(long, default_value = "assets/detector/adversarial")]
    pub detector: PathBuf,
    /// Decision threshold on P(unstable); default: the one stored with the detector.
    #[arg(long)]
    pub threshold: Option<f32>,
}

impl GateArgs {
    /// Loads the detector, checks it was trained with `embedder_id`, and returns its
    /// configuration and the threshold in use.
    ///
    /// # Errors
    /// A missing or corrupt detector, or one trained with another embedder.
    pub fn config(&self, embedder_id: &str) -> anyhow::Result<(DetectorConfig, f32)> {
        let detector = Detector::load(&self.detector).with_context(|| {
            format!(
                "loading the detector from {} (train one with `cargo run --release --example train_detector`, or run without the gate)",
                self.detector.display()
            )
        })?;
        let config = detector.config().clone();
        anyhow::ensure!(
            config.embedder_id == embedder_id,
            "the detector in {} was trained with embedder {}, not {embedder_id}",
            self.detector.display(),
            config.embedder_id
        );
        let threshold = self.threshold.unwrap_or(config.threshold);
        Ok((config, threshold))
    }

    /// A fresh gate (one per robot).
    ///
    /// # Errors
    /// As [`GateArgs::config`].
    pub fn gate(&self, embedder_id: &str) -> anyhow::Result<DetectorGate> {
        let (_, threshold) = self.config(embedder_id)?;
        Ok(DetectorGate::new(
            Detector::load(&self.detector)?,
            threshold,
        ))
    }
}
