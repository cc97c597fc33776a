//! The recurrent-PPO runner: rollouts over parallel environments (physics on every core, the
//! networks batched over all environments), GAE, clipped-objective updates with BPTT over
//! fixed-length chunks, adaptive learning rate from the KL, checkpoints and policy export.
//!
//! Life cycle per iteration: `act -> step -> store` for `rollout_steps`, then
//! `compute_returns -> update`.

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{AdamW, Optimizer, VarMap};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::PolicyError;
use crate::env::StepOutcome;
use crate::mirror::{TensorMirror, mirror_loss};
use crate::network::{Actor, Critic};
use crate::observation::ObsNormalizer;
use crate::optim::{SeededVarMap, sorted_vars, varmap_tensors};
use crate::ppo::{
    approx_kl, clip_fraction, clipped_surrogate_loss, explained_variance, gae, gaussian_entropy,
    gaussian_log_prob,
};
use crate::reward::TERM_NAMES;
use crate::storage::{RolloutStorage, StorageShape};

/// An environment the runner can train on.
pub trait TrainEnv: Send {
    /// Appends the actor and critic observations (unnormalised).
    ///
    /// # Errors
    /// Non-finite observations.
    fn observe(&self, actor: &mut Vec<f32>, critic: &mut Vec<f32>) -> Result<(), PolicyError>;
    /// Applies one action; resets itself when the episode ends.
    ///
    /// # Errors
    /// Environment failures.
    fn step(&mut self, action: &[f32]) -> Result<StepOutcome, PolicyError>;
}

impl TrainEnv for crate::env::LocomotionEnv {
    fn observe(&self, actor: &mut Vec<f32>, critic: &mut Vec<f32>) -> Result<(), PolicyError> {
        crate::env::LocomotionEnv::observe(self, actor, critic)
    }
    fn step(&mut self, action: &[f32]) -> Result<StepOutcome, PolicyError> {
        crate::env::LocomotionEnv::step(self, action)
    }
}

/// PPO hyper-parameters (one documented struct, cleanrl style).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Seed of everything random in training (environments, action noise, mini-batches).
    pub seed: u64,
    /// Parallel environments. Default 64.
    pub num_envs: usize,
    /// Steps per environment per iteration. Default 64 (so 4096 samples per iteration).
    pub rollout_steps: usize,
    /// BPTT chunk length (ticks); must divide `rollout_steps`. Default 32.
    pub chunk_len: usize,
    /// Passes over each rollout. Default 5.
    pub epochs: usize,
    /// Mini-batches per epoch. Default 2.
    pub mini_batches: usize,
    /// Discount. Default 0.99.
    pub gamma: f32,
    /// GAE lambda. Default 0.95.
    pub lambda: f32,
    /// Ratio clip. Default 0.2.
    pub clip: f64,
    /// Initial Adam learning rate, then adapted to keep the KL near `desired_kl`. Default 3e-4.
    pub learning_rate: f64,
    /// Target approx-KL per update. Default 0.01.
    pub desired_kl: f32,
    /// Value loss weight. Default 1.0.
    pub value_coef: f64,
    /// Entropy bonus weight. Default 0.001.
    pub entropy_coef: f64,
    /// Global gradient-norm clip. Default 1.0.
    pub max_grad_norm: f64,
    /// Initial log standard deviation of the action noise. Default -1.5 (0.22 rad).
    pub init_log_std: f64,
    /// Correlation of consecutive ticks' exploration noise, in [0, 1): each environment's
    /// standard-normal noise follows `z_t = rho z_(t-1) + sqrt(1 - rho^2) xi_t` (fresh at every
    /// episode start), so its marginal is the policy's Gaussian while pushes persist for about
    /// `1 / (1 - rho)` ticks: white per-tick noise averages out within a gait cycle and barely
    /// explores leaning or stepping in a direction. Default 0 (white).
    pub noise_correlation: f64,
    /// Floor of the log standard deviation, enforced after every update, so that exploration
    /// cannot collapse (raising it on a resumed run re-opens exploration). Default -3.0
    /// (0.05 rad).
    pub min_log_std: f64,
    /// GRU hidden size. Default 128.
    pub hidden_dim: usize,
    /// GRU layers. Default 2.
    pub gru_layers: usize,
    /// Critic MLP hidden sizes. Default [256, 256].
    pub critic_hidden: Vec<usize>,
    /// Threads stepping environments. Default 0 = every core.
    pub threads: usize,
    /// Factor on every reward before the returns are computed, so that the critic's targets
    /// are of order one (about `mean reward per tick / (1 - gamma)` unscaled: 120 for a robot
    /// that earns 0.6 a tick at gamma 0.995, far from an untrained critic's zero; `1 - gamma`
    /// brings them to the reward per tick). Logged rewards stay unscaled. Default 1.
    pub reward_scale: f64,
    /// Bounds of the KL-adapted learning rate. Default 1e-5 and 1e-2.
    pub min_learning_rate: f64,
    /// See `min_learning_rate`.
    pub max_learning_rate: f64,
    /// First iterations of a run (counted from iteration 0) in which only the critic learns,
    /// at `critic_warmup_learning_rate`: a policy initialised from trained weights
    /// ([`LocomotionTrainConfig::init_policy`]) would otherwise be pushed around by the
    /// advantages of an untrained critic. Default 0.
    pub critic_warmup_iterations: u64,
    /// Learning rate of the critic warm-up. Default 1e-3.
    pub critic_warmup_learning_rate: f64,
    /// When present, the critic has its own Adam at this fixed rate, apart from the actor's
    /// KL-adapted one (a fine-tune keeps the actor's rate near 1e-5, at which a shared critic
    /// would barely follow the changing policy). Default absent: one optimiser, one rate.
    pub critic_learning_rate: Option<f64>,
    /// Weight of the mirror-symmetry loss ([`crate::mirror::mirror_loss`]): how far the actor's
    /// action for the mirrored observation sequence is from the mirror of its action, in
    /// squared action units (rad^2). Only for environments with the locomotion observation and
    /// action layout. Default 0 (off).
    pub mirror_coef: f64,
    /// Train the mirror-averaged policy ([`crate::PolicyConfig::mirror_averaged`]): the action
    /// mean is `(pi(o) + mirror pi(mirror o)) / 2` in the rollout and in the update, and the
    /// exported `policy.json` acts the same way. Only with the locomotion layout. Default false.
    pub mirror_averaged: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            num_envs: 64,
            rollout_steps: 64,
            chunk_len: 32,
            epochs: 5,
            mini_batches: 2,
            gamma: 0.99,
            lambda: 0.95,
            clip: 0.2,
            learning_rate: 3e-4,
            desired_kl: 0.01,
            value_coef: 1.0,
            entropy_coef: 0.001,
            max_grad_norm: 1.0,
            init_log_std: -1.5,
            min_log_std: -3.0,
            noise_correlation: 0.0,
            hidden_dim: 128,
            gru_layers: 2,
            critic_hidden: vec![256, 256],
            threads: 0,
            reward_scale: 1.0,
            min_learning_rate: 1e-5,
            max_learning_rate: 1e-2,
            critic_warmup_iterations: 0,
            critic_warmup_learning_rate: 1e-3,
            critic_learning_rate: None,
            mirror_coef: 0.0,
            mirror_averaged: false,
        }
    }
}

/// Sizes of an environment's vectors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnvDims {
    /// Actor observation size.
    pub actor: usize,
    /// Critic observation size.
    pub critic: usize,
    /// Action size.
    pub action: usize,
}

/// Where training stands; saved in checkpoints.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Iterations done.
    pub iteration: u64,
    /// Environment samples (ticks) collected.
    pub samples: u64,
    /// Wall time spent training, over all runs (s).
    pub wall_seconds: f64,
    /// Current learning rate.
    pub learning_rate: f64,
}

/// What one iteration measured.
#[derive(Debug, Clone, Default, Serialize)]
pub struct IterationStats {
    /// Samples this iteration.
    pub samples: u64,
    /// Rollout wall time (s).
    pub rollout_seconds: f64,
    /// Of which stepping environments (s).
    pub env_seconds: f64,
    /// Update wall time (s).
    pub update_seconds: f64,
    /// Mean reward per tick.
    pub mean_reward: f64,
    /// Episodes that ended.
    pub episodes: u64,
    /// Of which not by time-out.
    pub failures: u64,
    /// Mean return of ended episodes.
    pub mean_episode_return: f64,
    /// Mean length of ended episodes (ticks).
    pub mean_episode_length: f64,
    /// Mean of each reward term, [`TERM_NAMES`] order.
    pub term_means: [f64; TERM_NAMES.len()],
    /// Least-squares slope of measured on commanded forward velocity over the iteration's
    /// ticks: 0 for a robot that ignores its commands, 1 for one that tracks them (the tracking
    /// reward alone cannot tell tracking from standing still once falls count as zero). NaN
    /// when the commands did not vary.
    pub forward_velocity_slope: f64,
    /// Mean approx-KL over updates.
    pub approx_kl: f64,
    /// Mean clip fraction.
    pub clip_fraction: f64,
    /// Explained variance of the value function on this rollout.
    pub explained_variance: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Mean surrogate loss.
    pub policy_loss: f64,
    /// Mean mirror-symmetry loss (0 when [`PpoConfig::mirror_coef`] is 0).
    pub mirror_loss: f64,
    /// Learning rate after adaptation.
    pub learning_rate: f64,
}

impl IterationStats {
    /// CSV header matching [`IterationStats::csv_row`], after `iteration,samples,wall_seconds`.
    pub fn csv_header() -> String {
        let mut h = String::from(
            "iteration,total_samples,wall_seconds,samples_per_second,env_seconds,update_seconds,mean_reward,episodes,failures,mean_episode_return,mean_episode_length",
        );
        for name in TERM_NAMES {
            h.push(',');
            h.push_str(name);
        }
        h.push_str(",forward_velocity_slope,approx_kl,clip_fraction,explained_variance,entropy,value_loss,policy_loss,mirror_loss,learning_rate");
        h
    }

    /// One CSV row.
    pub fn csv_row(&self, progress: &Progress) -> String {
        let total = self.rollout_seconds + self.update_seconds;
        let mut r = format!(
            "{},{},{:.1},{:.1},{:.3},{:.3},{:.5},{},{},{:.4},{:.1}",
            progress.iteration,
            progress.samples,
            progress.wall_seconds,
            self.samples as f64 / total.max(1e-9),
            self.env_seconds,
            self.update_seconds,
            self.mean_reward,
            self.episodes,
            self.failures,
            self.mean_episode_return,
            self.mean_episode_length
        );
        for v in self.term_means {
            r.push_str(&format!(",{v:.5}"));
        }
        r.push_str(&format!(
            ",{:.4},{:.5},{:.4},{:.4},{:.4},{:.5},{:.5},{:.6},{:.2e}",
            self.forward_velocity_slope,
            self.approx_kl,
            self.clip_fraction,
            self.explained_variance,
            self.entropy,
            self.value_loss,
            self.policy_loss,
            self.mirror_loss,
            self.learning_rate
        ));
        r
    }
}

/// The PPO runner over environments of type `E`.
pub struct Trainer<E: TrainEnv> {
    config: PpoConfig,
    dims: EnvDims,
    envs: Vec<E>,
    device: Device,
    varmap: VarMap,
    actor: Actor,
    critic: Critic,
    log_std: Var,
    /// Every variable, or (with [`PpoConfig::critic_learning_rate`]) the actor's and `log_std`.
    optimizer: AdamW,
    /// The critic's own optimiser, with [`PpoConfig::critic_learning_rate`].
    critic_optimizer: Option<AdamW>,
    actor_normalizer: ObsNormalizer,
    /// The actor's normaliser is part of trained weights the run started from: kept as is.
    actor_normalizer_frozen: bool,
    critic_normalizer: ObsNormalizer,
    hidden: Vec<Tensor>,
    /// The actor's memory of each environment's mirrored trajectory (with a mirror loss or the
    /// mirror average).
    mirror_hidden: Vec<Tensor>,
    next_masks: Vec<f32>,
    /// Each environment's current standard-normal exploration noise (`num_envs x action`).
    noise: Vec<f32>,
    rng: ChaCha8Rng,
    storage: RolloutStorage,
    progress: Progress,
}

/// Checkpoint metadata stored beside the weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CheckpointMeta {
    progress: Progress,
    actor_normalizer: ObsNormalizer,
    critic_normalizer: ObsNormalizer,
    dims: EnvDims,
    config: PpoConfig,
}

pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), PolicyError> {
    let tmp = path.with_extension("tmp");
    let io = |source| PolicyError::Io {
        path: path.display().to_string(),
        source,
    };
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

pub(crate) fn save_tensors_atomically(
    path: &Path,
    tensors: &HashMap<String, Tensor>,
) -> Result<(), PolicyError> {
    let tmp = path.with_extension("tmp");
    candle_core::safetensors::save(tensors, &tmp)?;
    std::fs::rename(&tmp, path).map_err(|source| PolicyError::Io {
        path: path.display().to_string(),
        source,
    })
}

impl<E: TrainEnv> Trainer<E> {
    /// A runner over `envs` (one per parallel environment) with fresh networks.
    ///
    /// # Errors
    /// [`PolicyError::InvalidTrainConfig`] or candle errors.
    pub fn new(config: PpoConfig, dims: EnvDims, envs: Vec<E>) -> Result<Self, PolicyError> {
        if envs.len() != config.num_envs || config.num_envs == 0 {
            return Err(PolicyError::InvalidTrainConfig(format!(
                "{} environments for num_envs = {}",
                envs.len(),
                config.num_envs
            )));
        }
        if config.chunk_len == 0 || !config.rollout_steps.is_multiple_of(config.chunk_len) {
            return Err(PolicyError::InvalidTrainConfig(format!(
                "chunk_len {} must divide rollout_steps {}",
                config.chunk_len, config.rollout_steps
            )));
        }
        if !(0.0..1.0).contains(&config.noise_correlation) {
            return Err(PolicyError::InvalidTrainConfig(format!(
                "noise_correlation {} must be in [0, 1)",
                config.noise_correlation
            )));
        }
        let locomotion_layout = dims.actor == crate::observation::ACTOR_OBS_DIM
            && dims.action == ilc_sim::constants::NUM_MOTORS;
        let mirrored = config.mirror_coef != 0.0 || config.mirror_averaged;
        let valid = config.mirror_coef >= 0.0 && (!mirrored || locomotion_layout);
        if !valid {
            return Err(PolicyError::InvalidTrainConfig(format!(
                "mirror_coef {} needs to be >= 0, and above 0 (or mirror_averaged {}) only with \
                 the locomotion observation ({}) and action ({}) layout (here {} and {})",
                config.mirror_coef,
                config.mirror_averaged,
                crate::observation::ACTOR_OBS_DIM,
                ilc_sim::constants::NUM_MOTORS,
                dims.actor,
                dims.action
            )));
        }
        if config.mini_batches == 0 || config.epochs == 0 {
            return Err(PolicyError::InvalidTrainConfig(
                "epochs and mini_batches must be positive".into(),
            ));
        }
        let device = Device::Cpu;
        let varmap = VarMap::new();
        let vb = SeededVarMap::var_builder(&varmap, config.seed ^ 0x1417, DType::F32, &device);
        let actor = Actor::new(
            dims.actor,
            config.hidden_dim,
            config.gru_layers,
            dims.action,
            vb.pp("actor"),
        )?;
        let critic = Critic::new(dims.critic, &config.critic_hidden, vb.pp("critic"))?;
        let log_std_tensor = vb.get_with_hints(
            dims.action,
            "log_std",
            candle_nn::Init::Const(config.init_log_std),
        )?;
        let log_std = varmap
            .data()
            .lock()
            .map_err(|_| PolicyError::InvalidTrainConfig("variable map poisoned".into()))?
            .get("log_std")
            .cloned()
            .ok_or_else(|| PolicyError::InvalidTrainConfig("log_std was not registered".into()))?;
        drop(log_std_tensor);
        let is_critic = |name: &str| name.starts_with("critic.");
        let (optimizer, critic_optimizer) = match config.critic_learning_rate {
            Some(rate) => (
                crate::optim::adam_over(
                    crate::optim::sorted_vars_where(&varmap, |k| !is_critic(k))?,
                    config.learning_rate,
                )?,
                Some(crate::optim::adam_over(
                    crate::optim::sorted_vars_where(&varmap, is_critic)?,
                    rate,
                )?),
            ),
            None => (crate::optim::adam(&varmap, config.learning_rate)?, None),
        };
        let hidden = actor.zero_hidden(config.num_envs, &device)?;
        let storage = RolloutStorage::new(StorageShape {
            envs: config.num_envs,
            steps: config.rollout_steps,
            actor_dim: dims.actor,
            critic_dim: dims.critic,
            action_dim: dims.action,
            hidden_dim: config.hidden_dim,
            layers: config.gru_layers,
        });
        Ok(Self {
            progress: Progress {
                learning_rate: config.learning_rate,
                ..Progress::default()
            },
            rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x9e37_79b9_7f4a_7c15),
            next_masks: vec![0.0; config.num_envs],
            noise: vec![0.0; config.num_envs * dims.action],
            actor_normalizer: ObsNormalizer::new(dims.actor),
            actor_normalizer_frozen: false,
            critic_normalizer: ObsNormalizer::new(dims.critic),
            config,
            dims,
            envs,
            device,
            varmap,
            actor,
            critic,
            log_std,
            optimizer,
            critic_optimizer,
            mirror_hidden: hidden.clone(),
            hidden,
            storage,
        })
    }

    /// Where training stands.
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// The actor's observation normaliser.
    pub fn actor_normalizer(&self) -> &ObsNormalizer {
        &self.actor_normalizer
    }

    /// Starts the actor from trained weights: every `actor.*` tensor of the actor from
    /// `tensors` (as a deployable policy stores them) and the normaliser they were trained
    /// with, which then stays frozen (the weights expect exactly its scaling).
    ///
    /// # Errors
    /// [`PolicyError::Shape`] naming the first missing or misshapen tensor, or a normaliser of
    /// the wrong size.
    pub fn init_actor(
        &mut self,
        tensors: &HashMap<String, Tensor>,
        normalizer: ObsNormalizer,
        source: &str,
    ) -> Result<(), PolicyError> {
        if normalizer.dim() != self.dims.actor {
            return Err(PolicyError::InvalidTrainConfig(format!(
                "{source}: normaliser of {} values for an actor observing {}",
                normalizer.dim(),
                self.dims.actor
            )));
        }
        crate::optim::set_vars_from(&self.varmap, tensors, |k| k.starts_with("actor."), source)?;
        self.actor_normalizer = normalizer;
        self.actor_normalizer_frozen = true;
        Ok(())
    }

    /// One iteration: a rollout of `num_envs * rollout_steps` samples and the PPO update.
    ///
    /// # Errors
    /// Environment or candle errors.
    pub fn iterate(&mut self) -> Result<IterationStats, PolicyError> {
        let started = Instant::now();
        let mut stats = self.rollout()?;
        stats.rollout_seconds = started.elapsed().as_secs_f64();
        let update_start = Instant::now();
        self.update(&mut stats)?;
        stats.update_seconds = update_start.elapsed().as_secs_f64();
        self.progress.iteration += 1;
        self.progress.samples += stats.samples;
        self.progress.wall_seconds += started.elapsed().as_secs_f64();
        stats.learning_rate = self.progress.learning_rate;
        Ok(stats)
    }

    fn observe_all(&mut self) -> Result<(Vec<f32>, Vec<f32>), PolicyError> {
        let n = self.config.num_envs;
        let mut actor = Vec::with_capacity(n * self.dims.actor);
        let mut critic = Vec::with_capacity(n * self.dims.critic);
        for env in &self.envs {
            env.observe(&mut actor, &mut critic)?;
        }
        Ok((actor, critic))
    }

    fn values_of(&self, critic_obs: &[f32]) -> Result<Vec<f32>, PolicyError> {
        let n = critic_obs.len() / self.dims.critic;
        let t = Tensor::from_slice(critic_obs, (n, self.dims.critic), &self.device)?;
        Ok(self.critic.forward(&t)?.to_vec1::<f32>()?)
    }

    fn rollout(&mut self) -> Result<IterationStats, PolicyError> {
        let n = self.config.num_envs;
        let a = self.dims.action;
        let threads = match self.config.threads {
            0 => std::thread::available_parallelism()
                .map(|t| t.get())
                .unwrap_or(1),
            t => t,
        }
        .min(n);
        self.storage.clear();
        let mut stats = IterationStats::default();
        let mut returns_sum = 0.0;
        let mut lengths_sum = 0.0;
        // Sums for the slope of measured on commanded forward velocity: n, c, v, cc, cv.
        let mut slope_sums = [0.0f64; 5];
        let log_std: Vec<f32> = self.log_std.as_tensor().to_vec1::<f32>()?;
        let std: Vec<f32> = log_std.iter().map(|l| l.exp()).collect();
        let log_norm: f32 =
            log_std.iter().sum::<f32>() + 0.5 * a as f32 * (std::f32::consts::TAU).ln();
        for _ in 0..self.config.rollout_steps {
            let (mut actor_obs, mut critic_obs) = self.observe_all()?;
            if !self.actor_normalizer_frozen {
                self.actor_normalizer.update(&actor_obs);
            }
            self.critic_normalizer.update(&critic_obs);
            self.actor_normalizer.normalize(&mut actor_obs);
            self.critic_normalizer.normalize(&mut critic_obs);

            let masks = Tensor::from_slice(&self.next_masks, (n, 1), &self.device)?;
            let obs = Tensor::from_slice(&actor_obs, (n, self.dims.actor), &self.device)?;
            let (mean, next_hidden) = step_recording(
                &self.actor,
                &self.hidden,
                &masks,
                &obs,
                &mut self.storage.hidden,
            )?;
            self.hidden = next_hidden;
            let mean = match self.mirror()? {
                Some(mirror) => {
                    let mirrored_obs = mirror.observations(&obs)?;
                    self.storage
                        .mirror_actor_obs
                        .extend(mirrored_obs.flatten_all()?.to_vec1::<f32>()?);
                    let (mirrored_mean, next_mirror_hidden) = step_recording(
                        &self.actor,
                        &self.mirror_hidden,
                        &masks,
                        &mirrored_obs,
                        &mut self.storage.mirror_hidden,
                    )?;
                    self.mirror_hidden = next_mirror_hidden;
                    if self.config.mirror_averaged {
                        mirror.average(&mean, &mirrored_mean)?
                    } else {
                        mean
                    }
                }
                None => mean,
            };
            let mean = mean.flatten_all()?.to_vec1::<f32>()?;
            let mut actions = Vec::with_capacity(n * a);
            let mut log_probs = Vec::with_capacity(n);
            let rho = self.config.noise_correlation as f32;
            let fresh = (1.0 - rho * rho).sqrt();
            for e in 0..n {
                let mut quadratic = 0.0;
                let persist = if self.next_masks[e] > 0.0 { rho } else { 0.0 };
                let scale = if self.next_masks[e] > 0.0 { fresh } else { 1.0 };
                for j in 0..a {
                    let xi: f32 = StandardNormal.sample(&mut self.rng);
                    let z = persist * self.noise[e * a + j] + scale * xi;
                    self.noise[e * a + j] = z;
                    actions.push(mean[e * a + j] + std[j] * z);
                    quadratic += z * z;
                }
                log_probs.push(-0.5 * quadratic - log_norm);
            }
            let values = self.values_of(&critic_obs)?;

            let env_start = Instant::now();
            let outcomes = step_parallel(&mut self.envs, &actions, a, threads)?;
            stats.env_seconds += env_start.elapsed().as_secs_f64();

            self.storage.actor_obs.extend_from_slice(&actor_obs);
            self.storage.critic_obs.extend_from_slice(&critic_obs);
            self.storage.masks.extend_from_slice(&self.next_masks);
            self.storage.actions.extend_from_slice(&actions);
            self.storage.log_probs.extend_from_slice(&log_probs);
            self.storage.values.extend_from_slice(&values);
            for (e, outcome) in outcomes.iter().enumerate() {
                let bootstrap = if outcome.timeout {
                    self.config.gamma * values[e]
                } else {
                    0.0
                };
                self.storage
                    .rewards
                    .push((outcome.reward * self.config.reward_scale) as f32 + bootstrap);
                self.storage.dones.push(outcome.done);
                self.next_masks[e] = if outcome.done { 0.0 } else { 1.0 };
                stats.mean_reward += outcome.reward;
                for (m, v) in stats.term_means.iter_mut().zip(outcome.terms.values()) {
                    *m += v;
                }
                if let Some((c, v)) = outcome.forward_velocity {
                    for (sum, x) in slope_sums.iter_mut().zip([1.0, c, v, c * c, c * v]) {
                        *sum += x;
                    }
                }
                if let Some((length, ret)) = outcome.episode {
                    stats.episodes += 1;
                    stats.failures += u64::from(!outcome.timeout);
                    returns_sum += ret;
                    lengths_sum += length as f64;
                }
            }
        }
        let (_, mut last_critic) = self.observe_all()?;
        self.critic_normalizer.normalize(&mut last_critic);
        let last_values = self.values_of(&last_critic)?;
        let (advantages, returns) = gae(
            &self.storage.rewards,
            &self.storage.values,
            &self.storage.dones,
            &last_values,
            n,
            self.config.gamma,
            self.config.lambda,
        );
        stats.explained_variance = explained_variance(&self.storage.values, &returns) as f64;
        self.storage.set_advantages(advantages, returns);
        let samples = (n * self.config.rollout_steps) as f64;
        stats.samples = samples as u64;
        stats.mean_reward /= samples;
        for m in &mut stats.term_means {
            *m /= samples;
        }
        let [n, c, v, cc, cv] = slope_sums;
        let command_variance = cc / n - (c / n).powi(2);
        stats.forward_velocity_slope = if n > 1.0 && command_variance > 1e-12 {
            (cv / n - (c / n) * (v / n)) / command_variance
        } else {
            f64::NAN
        };
        if stats.episodes > 0 {
            stats.mean_episode_return = returns_sum / stats.episodes as f64;
            stats.mean_episode_length = lengths_sum / stats.episodes as f64;
        }
        Ok(stats)
    }

    fn update(&mut self, stats: &mut IterationStats) -> Result<(), PolicyError> {
        let vars = sorted_vars(&self.varmap)?;
        let warming_up = self.progress.iteration < self.config.critic_warmup_iterations;
        let critic_rate = if warming_up {
            self.config.critic_warmup_learning_rate
        } else {
            self.config
                .critic_learning_rate
                .unwrap_or(self.progress.learning_rate)
        };
        match &mut self.critic_optimizer {
            Some(critic) => {
                critic.set_learning_rate(critic_rate);
                self.optimizer
                    .set_learning_rate(self.progress.learning_rate);
            }
            None => self.optimizer.set_learning_rate(critic_rate),
        }
        let symmetry_loss = self.config.mirror_coef > 0.0 && !warming_up;
        let mirror = if symmetry_loss || self.config.mirror_averaged {
            self.mirror()?
        } else {
            None
        };
        let mut updates = 0.0;
        let (mut kl_sum, mut clip_sum, mut value_sum, mut policy_sum) = (0.0, 0.0, 0.0, 0.0);
        let mut mirror_sum = 0.0;
        for _ in 0..self.config.epochs {
            let batches = self.storage.mini_batches(
                self.config.chunk_len,
                self.config.mini_batches,
                &mut self.rng,
                &self.device,
            )?;
            for batch in batches {
                let network_means =
                    self.actor
                        .sequence(&batch.actor_obs, &batch.initial_hidden, &batch.masks)?;
                let mirrored_means = match &mirror {
                    Some(_) => Some(self.actor.sequence(
                        &batch.mirror_actor_obs,
                        &batch.initial_mirror_hidden,
                        &batch.masks,
                    )?),
                    None => None,
                };
                let means = match (&mirror, &mirrored_means) {
                    (Some(mirror), Some(mirrored)) if self.config.mirror_averaged => {
                        mirror.average(&network_means, mirrored)?
                    }
                    _ => network_means.clone(),
                };
                let log_std = self.log_std.as_tensor();
                let log_probs = gaussian_log_prob(&means, log_std, &batch.actions)?;
                let (policy_loss, ratio) = clipped_surrogate_loss(
                    &log_probs,
                    &batch.old_log_probs,
                    &batch.advantages,
                    self.config.clip,
                )?;
                let values = self.critic.forward(&batch.critic_obs)?;
                let value_loss = values.sub(&batch.returns)?.sqr()?.mean_all()?;
                let entropy = gaussian_entropy(log_std)?;
                let value_term = value_loss.affine(self.config.value_coef, 0.0)?;
                // Warming up, the actor and log_std receive no gradient at all.
                let mut loss = if warming_up {
                    value_term
                } else {
                    policy_loss
                        .add(&value_term)?
                        .sub(&entropy.affine(self.config.entropy_coef, 0.0)?)?
                };
                if let (Some(mirror), Some(mirrored), true) =
                    (&mirror, &mirrored_means, symmetry_loss)
                {
                    let symmetry = mirror_loss(mirror, &network_means, mirrored)?;
                    mirror_sum += symmetry.to_scalar::<f32>()? as f64;
                    loss = loss.add(&symmetry.affine(self.config.mirror_coef, 0.0)?)?;
                }
                let mut grads = loss.backward()?;
                crate::optim::clip_grad_norm(&mut grads, &vars, self.config.max_grad_norm)?;
                self.optimizer.step(&grads)?;
                if let Some(critic) = &mut self.critic_optimizer {
                    critic.step(&grads)?;
                }
                self.log_std
                    .set(&self.log_std.as_tensor().maximum(self.config.min_log_std)?)?;

                let ratios = ratio.flatten_all()?.to_vec1::<f32>()?;
                let kl = approx_kl(&ratios);
                kl_sum += kl as f64;
                clip_sum += clip_fraction(&ratios, self.config.clip as f32) as f64;
                value_sum += value_loss.to_scalar::<f32>()? as f64;
                policy_sum += policy_loss.to_scalar::<f32>()? as f64;
                updates += 1.0;
                if warming_up {
                    continue;
                }
                // Adaptive learning rate (rsl_rl): keep the KL near its target.
                let lr = &mut self.progress.learning_rate;
                if kl > 2.0 * self.config.desired_kl {
                    *lr = (*lr / 1.5).max(self.config.min_learning_rate);
                } else if kl < 0.5 * self.config.desired_kl && kl > 0.0 {
                    *lr = (*lr * 1.5).min(self.config.max_learning_rate);
                }
                self.optimizer.set_learning_rate(*lr);
            }
        }
        stats.approx_kl = kl_sum / updates;
        stats.clip_fraction = clip_sum / updates;
        stats.value_loss = value_sum / updates;
        stats.policy_loss = policy_sum / updates;
        stats.mirror_loss = mirror_sum / updates;
        stats.entropy = gaussian_entropy(self.log_std.as_tensor())?.to_scalar::<f32>()? as f64;
        Ok(())
    }

    /// The mirror maps for the current normaliser, when a mirror loss or the mirror average
    /// needs the actor on mirrored observations.
    fn mirror(&self) -> Result<Option<TensorMirror>, PolicyError> {
        if self.config.mirror_coef > 0.0 || self.config.mirror_averaged {
            Ok(Some(TensorMirror::new(
                &self.actor_normalizer,
                &self.device,
            )?))
        } else {
            Ok(None)
        }
    }

    /// Writes `checkpoint.safetensors` and `checkpoint.json` into `dir`, each atomically.
    /// (Adam's moment estimates are not saved: a resumed run re-estimates them.)
    ///
    /// # Errors
    /// I/O or candle errors.
    pub fn save_checkpoint(&self, dir: &Path) -> Result<(), PolicyError> {
        std::fs::create_dir_all(dir).map_err(|source| PolicyError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        let tensors = varmap_tensors(&self.varmap, |_| true)?;
        save_tensors_atomically(&dir.join("checkpoint.safetensors"), &tensors)?;
        let meta = CheckpointMeta {
            progress: self.progress.clone(),
            actor_normalizer: self.actor_normalizer.clone(),
            critic_normalizer: self.critic_normalizer.clone(),
            dims: self.dims,
            config: self.config.clone(),
        };
        let json = serde_json::to_vec_pretty(&meta).map_err(|e| PolicyError::Config {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        write_atomically(&dir.join("checkpoint.json"), &json)
    }

    /// Restores weights, normalisers and progress from a checkpoint written by
    /// [`Trainer::save_checkpoint`] with the same network sizes.
    ///
    /// # Errors
    /// [`PolicyError::Io`], [`PolicyError::Config`], [`PolicyError::Shape`].
    pub fn load_checkpoint(&mut self, dir: &Path) -> Result<(), PolicyError> {
        let meta_path = dir.join("checkpoint.json");
        let meta: CheckpointMeta = crate::config::read_json(&meta_path)?;
        if meta.dims != self.dims {
            return Err(PolicyError::Config {
                path: meta_path.display().to_string(),
                message: format!(
                    "checkpoint dims {:?} differ from {:?}",
                    meta.dims, self.dims
                ),
            });
        }
        crate::optim::load_into_varmap(
            &self.varmap,
            &dir.join("checkpoint.safetensors"),
            &self.device,
        )?;
        self.actor_normalizer = meta.actor_normalizer;
        self.critic_normalizer = meta.critic_normalizer;
        self.progress = meta.progress;
        self.optimizer
            .set_learning_rate(self.progress.learning_rate);
        Ok(())
    }

    /// The actor's tensors (`actor.*`), for export as a deployable policy.
    ///
    /// # Errors
    /// candle errors.
    pub fn actor_tensors(&self) -> Result<HashMap<String, Tensor>, PolicyError> {
        varmap_tensors(&self.varmap, |k| k.starts_with("actor."))
    }

    /// Writes a deployable policy (`policy.safetensors` + `policy.json`) into `dir`, atomically.
    ///
    /// # Errors
    /// I/O or candle errors.
    pub fn export_policy(
        &self,
        dir: &Path,
        config: &crate::PolicyConfig,
    ) -> Result<(), PolicyError> {
        std::fs::create_dir_all(dir).map_err(|source| PolicyError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        save_tensors_atomically(&dir.join("policy.safetensors"), &self.actor_tensors()?)?;
        let json = serde_json::to_vec_pretty(config).map_err(|e| PolicyError::Config {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        write_atomically(&dir.join("policy.json"), &json)
    }
}

/// One batched actor step from `hidden` (each row reset where `masks` `[n, 1]` is 0), with the
/// hidden state entering it appended to `record`; returns the action means and the next hidden
/// state, detached (the rollout needs no gradients, and a hidden state that kept its graph would
/// chain every tick's graph to the next, growing memory without bound).
fn step_recording(
    actor: &Actor,
    hidden: &[Tensor],
    masks: &Tensor,
    obs: &Tensor,
    record: &mut Vec<f32>,
) -> candle_core::Result<(Tensor, Vec<Tensor>)> {
    for layer in hidden {
        record.extend(layer.flatten_all()?.to_vec1::<f32>()?);
    }
    let masked: Vec<Tensor> = hidden
        .iter()
        .map(|h| h.broadcast_mul(masks))
        .collect::<candle_core::Result<_>>()?;
    let (mean, next) = actor.step(obs, &masked)?;
    Ok((mean, next.iter().map(Tensor::detach).collect()))
}

/// Steps every environment with its slice of `actions`, the environments split over `threads`.
fn step_parallel<E: TrainEnv>(
    envs: &mut [E],
    actions: &[f32],
    action_dim: usize,
    threads: usize,
) -> Result<Vec<StepOutcome>, PolicyError> {
    let per_thread = envs.len().div_ceil(threads.max(1));
    std::thread::scope(|scope| {
        let handles: Vec<_> = envs
            .chunks_mut(per_thread)
            .zip(actions.chunks(per_thread * action_dim))
            .map(|(chunk, acts)| {
                scope.spawn(move || {
                    chunk
                        .iter_mut()
                        .zip(acts.chunks(action_dim))
                        .map(|(env, a)| env.step(a))
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        let mut out = Vec::new();
        for h in handles {
            let part = h.join().map_err(|_| {
                PolicyError::InvalidTrainConfig("an environment thread panicked".into())
            })??;
            out.extend(part);
        }
        Ok(out)
    })
}

/// The whole configuration of a locomotion training run (the `train_policy` config file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocomotionTrainConfig {
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// The environment (simulator rates, randomisation, commands, rewards).
    pub env: crate::env::EnvConfig,
    /// Stop after this many samples. Default 60 million.
    pub total_samples: u64,
    /// Minutes between checkpoints. Default 5.
    pub checkpoint_minutes: f64,
    /// A deployable policy folder (`policy.json` + `policy.safetensors`) whose actor and
    /// normaliser the run starts from (a PPO fine-tune of the distilled policy); its sizes,
    /// clock, action scale, velocity observation and command ramp must equal this
    /// configuration's, except the ramp's limits: widening them teaches the policy a larger
    /// command range (the run at 2 m/s), and the exported policy carries the configuration's
    /// ramp. Default absent: a fresh actor.
    pub init_policy: Option<std::path::PathBuf>,
}

impl Default for LocomotionTrainConfig {
    fn default() -> Self {
        Self {
            ppo: PpoConfig::default(),
            env: crate::env::EnvConfig::default(),
            total_samples: 60_000_000,
            checkpoint_minutes: 5.0,
            init_policy: None,
        }
    }
}

/// Builds the locomotion trainer: `num_envs` environments seeded from `ppo.seed`.
///
/// # Errors
/// Simulator or configuration errors.
pub fn locomotion_trainer(
    model: &ilc_sim::CassieModel,
    config: &LocomotionTrainConfig,
) -> Result<Trainer<crate::env::LocomotionEnv>, PolicyError> {
    let envs = (0..config.ppo.num_envs)
        .map(|k| {
            crate::env::LocomotionEnv::new(
                model,
                config.env.clone(),
                config
                    .ppo
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add(k as u64),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let dims = EnvDims {
        actor: crate::observation::ACTOR_OBS_DIM,
        critic: crate::observation::CRITIC_OBS_DIM,
        action: ilc_sim::constants::NUM_MOTORS,
    };
    let mut trainer = Trainer::new(config.ppo.clone(), dims, envs)?;
    if let Some(dir) = &config.init_policy {
        let (policy, tensors) = crate::network::load_policy_files(dir)?;
        let source = dir.display().to_string();
        let env = &config.env;
        let mismatches = [
            ("hidden_dim", policy.hidden_dim != config.ppo.hidden_dim),
            ("gru_layers", policy.gru_layers != config.ppo.gru_layers),
            ("clock_period", policy.clock_period != env.clock_period),
            ("action_scale", policy.action_scale != env.action_scale),
            (
                "velocity_observation",
                policy.velocity_observation != env.velocity_observation,
            ),
            (
                "command_ramp",
                policy.command_ramp.map(|ramp| ramp.max_acceleration)
                    != env.command_ramp.map(|ramp| ramp.max_acceleration),
            ),
        ];
        if let Some((field, _)) = mismatches.iter().find(|(_, differs)| *differs) {
            return Err(PolicyError::InvalidTrainConfig(format!(
                "init_policy {source}: its {field} differs from the training config's; set the \
                 config's {field} to the policy's"
            )));
        }
        trainer.init_actor(&tensors, policy.normalizer, &source)?;
    }
    Ok(trainer)
}

/// The [`crate::PolicyConfig`] for exporting a locomotion trainer's actor.
pub fn locomotion_policy_config(
    model: &ilc_sim::CassieModel,
    config: &LocomotionTrainConfig,
    normalizer: &ObsNormalizer,
    provenance: String,
) -> crate::PolicyConfig {
    crate::PolicyConfig {
        obs_dim: crate::observation::ACTOR_OBS_DIM,
        hidden_dim: config.ppo.hidden_dim,
        gru_layers: config.ppo.gru_layers,
        action_dim: ilc_sim::constants::NUM_MOTORS,
        clock_period: config.env.clock_period,
        action_scale: config.env.action_scale,
        neutral_motor_positions: model.neutral_motor_positions(),
        normalizer: normalizer.clone(),
        velocity_observation: config.env.velocity_observation,
        command_ramp: config.env.command_ramp,
        sim: config.env.sim.clone(),
        mirror_averaged: config.ppo.mirror_averaged,
        provenance,
    }
}
