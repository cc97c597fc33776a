//! Distillation of the footstep teacher ([`crate::footstep::FootstepController`]) into the GRU
//! policy by DAgger (Ross et al. 2011): robots are driven by the teacher or by the current
//! student, every visited tick is labelled with the teacher's setpoints, and the student is
//! trained by truncated backpropagation through time on the aggregate.
//!
//! The student sees only the proprioceptive observation of [`crate::observation`] (with sensor
//! noise); the teacher reads the true state. Per episode the teacher drives with probability
//! `teacher_probability * teacher_decay^iteration`, so the first iteration is pure teacher
//! data (its observations also fix the normaliser) and later ones visit the states the
//! student's own mistakes lead to.

use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::{AdamW, Optimizer, VarMap};
use ilc_sim::constants::NUM_MOTORS;
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::command::PRIMITIVES;
use crate::config::read_json;
use crate::footstep::{FootstepConfig, FootstepController};
use crate::network::Actor;
use crate::network::clear_hidden_row;
use crate::observation::{ACTOR_OBS_DIM, ObsNormalizer, VelocityObservation, actor_observation};
use crate::optim::{SeededVarMap, clip_grad_norm, load_into_varmap, sorted_vars, varmap_tensors};
use crate::train::{save_tensors_atomically, write_atomically};
use crate::{LocomotionPolicy, PolicyConfig, PolicyError, VelocityCommand};

/// Smallest variance the frozen normaliser divides by (keeps near-constant inputs from being
/// amplified into noise).
const MIN_NORMALIZER_VARIANCE: f64 = 1e-3;

/// Everything a distillation run needs (`configs/distill.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DistillConfig {
    /// Robots simulated in parallel.
    pub num_envs: usize,
    /// DAgger iterations.
    pub iterations: usize,
    /// Control ticks each robot runs per iteration.
    pub ticks_per_iteration: usize,
    /// Episode length (s) before a reset.
    pub episode_seconds: f64,
    /// Seconds between command changes: uniform in this range.
    pub command_interval: (f64, f64),
    /// Probability that a new command is one of the paper's eight primitives (else uniform in
    /// `command_ranges`).
    pub primitive_probability: f64,
    /// Ranges of the uniform commands: forward (m/s), lateral (m/s), turn (rad/s).
    pub command_ranges: [(f64, f64); 3],
    /// Probability that the teacher drives an episode at iteration 0.
    pub teacher_probability: f64,
    /// Its decay per iteration.
    pub teacher_decay: f64,
    /// Length of a training sequence (ticks).
    pub chunk_len: usize,
    /// Sequences per gradient step.
    pub batch_chunks: usize,
    /// Gradient steps per iteration.
    pub updates_per_iteration: usize,
    /// Most sequences kept (the oldest are dropped first).
    pub max_chunks: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Gradient-norm clip.
    pub max_grad_norm: f64,
    /// GRU width.
    pub hidden_dim: usize,
    /// GRU layers.
    pub gru_layers: usize,
    /// Setpoint = neutral + action_scale * output.
    pub action_scale: f64,
    /// Root of every random choice.
    pub seed: u64,
    /// Simulation threads.
    pub threads: usize,
    /// The simulator (rates, PD gains, randomisation) the policy is distilled and deployed under.
    pub sim: SimConfig,
    /// The teacher's gains.
    pub teacher: FootstepConfig,
}

impl Default for DistillConfig {
    fn default() -> Self {
        let sim = SimConfig {
            physics_rate_hz: 2000.0,
            ..SimConfig::default()
        };
        Self {
            num_envs: 32,
            iterations: 60,
            ticks_per_iteration: 150,
            episode_seconds: 10.0,
            command_interval: (1.0, 3.0),
            primitive_probability: 0.6,
            command_ranges: [(-0.8, 1.2), (-0.25, 0.25), (-0.2, 0.2)],
            teacher_probability: 1.0,
            teacher_decay: 0.7,
            chunk_len: 50,
            batch_chunks: 32,
            updates_per_iteration: 60,
            max_chunks: 6000,
            learning_rate: 1e-3,
            max_grad_norm: 1.0,
            hidden_dim: 128,
            gru_layers: 2,
            action_scale: 1.0,
            seed: 7,
            threads: 2,
            sim,
            teacher: FootstepConfig::default(),
        }
    }
}

impl DistillConfig {
    fn validate(&self) -> Result<(), PolicyError> {
        let bad = |m: &str| Err(PolicyError::InvalidTrainConfig(m.into()));
        if self.num_envs == 0 || self.ticks_per_iteration == 0 || self.chunk_len == 0 {
            return bad("num_envs, ticks_per_iteration and chunk_len must be positive");
        }
        if self.batch_chunks == 0 || self.max_chunks < self.batch_chunks {
            return bad("batch_chunks must be positive and at most max_chunks");
        }
        if !(0.0..=1.0).contains(&self.teacher_probability)
            || !(0.0..=1.0).contains(&self.teacher_decay)
        {
            return bad("teacher_probability and teacher_decay must lie in [0, 1]");
        }
        if self.command_interval.0 <= 0.0 || self.command_interval.1 < self.command_interval.0 {
            return bad("command_interval must be a positive (min, max) range");
        }
        Ok(())
    }
}

/// One training sequence: raw observations, teacher labels (network units), the student's
/// hidden state before its first tick, and how many ticks are real (the rest is padding).
#[derive(Clone)]
struct Chunk {
    observations: Vec<f32>,
    labels: Vec<f32>,
    initial_hidden: Vec<Vec<f32>>,
    len: usize,
}

/// One robot of the run.
struct Robot {
    sim: CassieSim,
    teacher: FootstepController,
    rng: ChaCha8Rng,
    command: VelocityCommand,
    next_switch: f64,
    teacher_drives: bool,
    episode_start_tick: u64,
    chunk: Option<Chunk>,
}

/// What one iteration measured.
#[derive(Debug, Clone, Serialize)]
pub struct DistillStats {
    /// Iteration index (0-based).
    pub iteration: usize,
    /// Probability that the teacher drove an episode.
    pub teacher_probability: f64,
    /// Ticks collected in total so far.
    pub samples: u64,
    /// Sequences in the aggregate.
    pub chunks: usize,
    /// Mean squared error of the student on the sampled batches (network units).
    pub loss: f64,
    /// Ticks the student drove this iteration.
    pub student_ticks: u64,
    /// Falls while the student drove.
    pub student_falls: u64,
    /// Ticks the teacher drove this iteration.
    pub teacher_ticks: u64,
    /// Falls while the teacher drove.
    pub teacher_falls: u64,
    /// Wall seconds of the iteration.
    pub wall_seconds: f64,
}

/// The progress a checkpoint carries.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct DistillCheckpoint {
    iteration: usize,
    samples: u64,
    normalizer: Option<ObsNormalizer>,
    config: DistillConfig,
}

/// A DAgger run (see the module docs).
pub struct Distiller {
    config: DistillConfig,
    neutral: [f64; NUM_MOTORS],
    robots: Vec<Robot>,
    actor: Actor,
    varmap: VarMap,
    optimizer: AdamW,
    hidden: Vec<Tensor>,
    normalizer: Option<ObsNormalizer>,
    chunks: Vec<Chunk>,
    iteration: usize,
    samples: u64,
    rng: ChaCha8Rng,
    device: Device,
}

fn sample_command(config: &DistillConfig, rng: &mut ChaCha8Rng) -> VelocityCommand {
    if rng.random::<f64>() < config.primitive_probability {
        return PRIMITIVES[rng.random_range(0..PRIMITIVES.len())].1;
    }
    let [x, y, turn] = config.command_ranges.map(|(lo, hi)| {
        if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        }
    });
    VelocityCommand::new(x, y, turn)
}

impl Distiller {
    /// A fresh run.
    ///
    /// # Errors
    /// [`PolicyError::InvalidTrainConfig`], simulator or candle errors.
    pub fn new(model: &CassieModel, config: DistillConfig) -> Result<Self, PolicyError> {
        config.validate()?;
        let device = Device::Cpu;
        let varmap = VarMap::new();
        let vb = SeededVarMap::var_builder(&varmap, config.seed ^ 0xd1a, DType::F32, &device);
        let actor = Actor::new(
            ACTOR_OBS_DIM,
            config.hidden_dim,
            config.gru_layers,
            NUM_MOTORS,
            vb.pp("actor"),
        )?;
        let optimizer = crate::optim::adam(&varmap, config.learning_rate)?;
        let neutral = model.neutral_motor_positions();
        let robots = (0..config.num_envs)
            .map(|k| {
                let mut rng = ChaCha8Rng::seed_from_u64(
                    config.seed.wrapping_mul(0x9e37_79b9).wrapping_add(k as u64),
                );
                let mut sim = CassieSim::new(model, config.sim.clone())?;
                sim.reset(rng.random())?;
                Ok(Robot {
                    sim,
                    teacher: FootstepController::new(config.teacher.clone(), neutral),
                    command: sample_command(&config, &mut rng),
                    next_switch: rng
                        .random_range(config.command_interval.0..=config.command_interval.1),
                    teacher_drives: true,
                    episode_start_tick: 0,
                    chunk: None,
                    rng,
                })
            })
            .collect::<Result<Vec<_>, PolicyError>>()?;
        let hidden = actor.zero_hidden(config.num_envs, &device)?;
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed),
            config,
            neutral,
            robots,
            actor,
            varmap,
            optimizer,
            hidden,
            normalizer: None,
            chunks: Vec::new(),
            iteration: 0,
            samples: 0,
            device,
        })
    }

    /// Iterations done.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// The run's configuration.
    pub fn config(&self) -> &DistillConfig {
        &self.config
    }

    /// Probability that the teacher drives an episode started in the current iteration.
    pub fn teacher_probability(&self) -> f64 {
        self.config.teacher_probability * self.config.teacher_decay.powi(self.iteration as i32)
    }

    fn hidden_rows(&self) -> Result<Vec<Vec<f32>>, PolicyError> {
        self.hidden
            .iter()
            .map(|h| Ok(h.flatten_all()?.to_vec1::<f32>()?))
            .collect()
    }

    /// Starts a new episode of robot `k` (new seed, command, driver) and clears its hidden state.
    fn restart(&mut self, k: usize, beta: f64) -> Result<(), PolicyError> {
        let config = &self.config;
        let robot = &mut self.robots[k];
        robot.sim.reset(robot.rng.random())?;
        robot.teacher.reset();
        robot.command = sample_command(config, &mut robot.rng);
        robot.next_switch = robot
            .rng
            .random_range(config.command_interval.0..=config.command_interval.1);
        robot.teacher_drives = robot.rng.random::<f64>() < beta;
        robot.episode_start_tick = 0;
        if let Some(chunk) = robot.chunk.take() {
            self.chunks.push(chunk);
        }
        self.hidden = clear_hidden_row(&self.hidden, k)?;
        Ok(())
    }

    /// Runs one DAgger iteration: collection, then training.
    ///
    /// # Errors
    /// Simulator, policy or candle errors.
    pub fn iterate(&mut self) -> Result<DistillStats, PolicyError> {
        let started = std::time::Instant::now();
        let beta = self.teacher_probability();
        let n = self.config.num_envs;
        let chunk_len = self.config.chunk_len;
        let scale = self.config.action_scale;
        let mut stats = DistillStats {
            iteration: self.iteration,
            teacher_probability: beta,
            samples: 0,
            chunks: 0,
            loss: f64::NAN,
            student_ticks: 0,
            student_falls: 0,
            teacher_ticks: 0,
            teacher_falls: 0,
            wall_seconds: 0.0,
        };
        let mut raw_rows: Vec<f32> = Vec::new();
        for _ in 0..self.config.ticks_per_iteration {
            let mut observations = Vec::with_capacity(n * ACTOR_OBS_DIM);
            let mut teacher_setpoints = Vec::with_capacity(n);
            for robot in &mut self.robots {
                let time = robot.sim.state().time;
                if time >= robot.next_switch {
                    robot.command = sample_command(&self.config, &mut robot.rng);
                    robot.next_switch = time
                        + robot.rng.random_range(
                            self.config.command_interval.0..=self.config.command_interval.1,
                        );
                }
                let phase = (time / self.config.teacher.clock_period).rem_euclid(1.0);
                teacher_setpoints.push(robot.teacher.act(
                    robot.sim.state(),
                    phase,
                    &robot.command,
                )?);
                actor_observation(
                    &mut observations,
                    robot.sim.measured_state(),
                    phase,
                    &robot.teacher.reference(),
                    VelocityObservation::Absolute,
                )?;
            }
            raw_rows.extend_from_slice(&observations);
            let hidden_before = self.hidden_rows()?;
            let student_outputs = match &self.normalizer {
                Some(normalizer) => {
                    let mut normalized = observations.clone();
                    normalizer.normalize(&mut normalized);
                    let input = Tensor::from_vec(normalized, (n, ACTOR_OBS_DIM), &self.device)?;
                    let (mean, next) = self.actor.step(&input, &self.hidden)?;
                    self.hidden = next;
                    Some(mean.flatten_all()?.to_vec1::<f32>()?)
                }
                None => None,
            };
            let mut executed = Vec::with_capacity(n);
            for (k, robot) in self.robots.iter_mut().enumerate() {
                let label: Vec<f32> = (0..NUM_MOTORS)
                    .map(|j| ((teacher_setpoints[k][j] - self.neutral[j]) / scale) as f32)
                    .collect();
                let chunk = robot.chunk.get_or_insert_with(|| Chunk {
                    observations: Vec::with_capacity(chunk_len * ACTOR_OBS_DIM),
                    labels: Vec::with_capacity(chunk_len * NUM_MOTORS),
                    initial_hidden: hidden_before
                        .iter()
                        .map(|layer| {
                            let h = layer.len() / n;
                            layer[k * h..(k + 1) * h].to_vec()
                        })
                        .collect(),
                    len: 0,
                });
                chunk
                    .observations
                    .extend_from_slice(&observations[k * ACTOR_OBS_DIM..(k + 1) * ACTOR_OBS_DIM]);
                chunk.labels.extend_from_slice(&label);
                chunk.len += 1;
                let setpoints = match (&student_outputs, robot.teacher_drives) {
                    (Some(outputs), false) => {
                        let mut s = [0.0; NUM_MOTORS];
                        for j in 0..NUM_MOTORS {
                            s[j] = self.neutral[j] + scale * outputs[k * NUM_MOTORS + j] as f64;
                        }
                        s
                    }
                    _ => teacher_setpoints[k],
                };
                executed.push(setpoints);
            }
            let fell = step_all(&mut self.robots, &executed, self.config.threads)?;
            for (k, &robot_fell) in fell.iter().enumerate() {
                let robot = &mut self.robots[k];
                if robot.teacher_drives || student_outputs.is_none() {
                    stats.teacher_ticks += 1;
                    stats.teacher_falls += u64::from(robot_fell);
                } else {
                    stats.student_ticks += 1;
                    stats.student_falls += u64::from(robot_fell);
                }
                robot.episode_start_tick += 1;
                let timeout = robot.episode_start_tick as f64 * robot.sim.control_dt()
                    >= self.config.episode_seconds;
                if robot_fell || timeout {
                    self.restart(k, beta)?;
                } else if let Some(chunk) = robot.chunk.take_if(|c| c.len == chunk_len) {
                    self.chunks.push(chunk);
                }
            }
            stats.samples += n as u64;
        }
        if self.normalizer.is_none() {
            let mut normalizer = ObsNormalizer::new(ACTOR_OBS_DIM);
            normalizer.update(&raw_rows);
            for v in &mut normalizer.var {
                *v = v.max(MIN_NORMALIZER_VARIANCE);
            }
            self.normalizer = Some(normalizer);
        }
        if self.chunks.len() > self.config.max_chunks {
            let excess = self.chunks.len() - self.config.max_chunks;
            self.chunks.drain(..excess);
        }
        stats.loss = self.train()?;
        self.samples += stats.samples;
        self.iteration += 1;
        stats.samples = self.samples;
        stats.chunks = self.chunks.len();
        stats.wall_seconds = started.elapsed().as_secs_f64();
        Ok(stats)
    }

    /// Gradient steps on random batches of the aggregate; returns the mean loss.
    fn train(&mut self) -> Result<f64, PolicyError> {
        let Some(normalizer) = &self.normalizer else {
            return Ok(f64::NAN);
        };
        if self.chunks.is_empty() {
            return Ok(f64::NAN);
        }
        let b = self.config.batch_chunks.min(self.chunks.len());
        let len = self.config.chunk_len;
        let layers = self.config.gru_layers;
        let hidden_dim = self.config.hidden_dim;
        let vars = sorted_vars(&self.varmap)?;
        let mut loss_sum = 0.0;
        for _ in 0..self.config.updates_per_iteration {
            let mut observations = vec![0.0f32; b * len * ACTOR_OBS_DIM];
            let mut labels = vec![0.0f32; b * len * NUM_MOTORS];
            let mut weights = vec![0.0f32; b * len];
            let mut initial = vec![vec![0.0f32; b * hidden_dim]; layers];
            for row in 0..b {
                let chunk = &self.chunks[self.rng.random_range(0..self.chunks.len())];
                let obs =
                    &mut observations[row * len * ACTOR_OBS_DIM..][..chunk.len * ACTOR_OBS_DIM];
                obs.copy_from_slice(&chunk.observations);
                normalizer.normalize(obs);
                labels[row * len * NUM_MOTORS..][..chunk.len * NUM_MOTORS]
                    .copy_from_slice(&chunk.labels);
                weights[row * len..][..chunk.len].fill(1.0);
                for (layer, h) in initial.iter_mut().zip(&chunk.initial_hidden) {
                    layer[row * hidden_dim..(row + 1) * hidden_dim].copy_from_slice(h);
                }
            }
            let obs = Tensor::from_vec(observations, (b, len, ACTOR_OBS_DIM), &self.device)?;
            let labels = Tensor::from_vec(labels, (b, len, NUM_MOTORS), &self.device)?;
            let weights = Tensor::from_vec(weights, (b, len, 1), &self.device)?;
            let initial = initial
                .into_iter()
                .map(|h| Tensor::from_vec(h, (b, hidden_dim), &self.device))
                .collect::<candle_core::Result<Vec<_>>>()?;
            let masks = Tensor::ones((b, len), DType::F32, &self.device)?;
            let predicted = self.actor.sequence(&obs, &initial, &masks)?;
            let squared = predicted.sub(&labels)?.sqr()?.broadcast_mul(&weights)?;
            let count = weights.sum_all()?.to_scalar::<f32>()? as f64 * NUM_MOTORS as f64;
            let loss = squared.sum_all()?.affine(1.0 / count.max(1.0), 0.0)?;
            let mut grads = loss.backward()?;
            clip_grad_norm(&mut grads, &vars, self.config.max_grad_norm)?;
            self.optimizer.step(&grads)?;
            loss_sum += loss.to_scalar::<f32>()? as f64;
        }
        Ok(loss_sum / self.config.updates_per_iteration.max(1) as f64)
    }

    /// The deployable policy's configuration (`None` before the first iteration fixed the
    /// normaliser).
    pub fn policy_config(&self, provenance: String) -> Option<PolicyConfig> {
        Some(PolicyConfig {
            obs_dim: ACTOR_OBS_DIM,
            hidden_dim: self.config.hidden_dim,
            gru_layers: self.config.gru_layers,
            action_dim: NUM_MOTORS,
            clock_period: self.config.teacher.clock_period,
            action_scale: self.config.action_scale,
            neutral_motor_positions: self.neutral,
            normalizer: self.normalizer.clone()?,
            velocity_observation: VelocityObservation::Absolute,
            command_ramp: Some(self.config.teacher.command_ramp),
            sim: self.config.sim.clone(),
            mirror_averaged: false,
            provenance,
        })
    }

    /// Writes the student as a deployable policy (`policy.safetensors` + `policy.json`) and the
    /// run's progress (`distill.json`) into `dir`, each file atomically. Resuming restores the
    /// weights, normaliser and iteration count; the aggregate is rebuilt by the iterations that
    /// follow (it is not saved).
    ///
    /// # Errors
    /// I/O or candle errors; [`PolicyError::InvalidTrainConfig`] before the first iteration.
    pub fn save(&self, dir: &Path, provenance: String) -> Result<(), PolicyError> {
        let config = self.policy_config(provenance).ok_or_else(|| {
            PolicyError::InvalidTrainConfig("nothing to save before the first iteration".into())
        })?;
        std::fs::create_dir_all(dir).map_err(|source| PolicyError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        save_tensors_atomically(
            &dir.join("policy.safetensors"),
            &varmap_tensors(&self.varmap, |_| true)?,
        )?;
        let json_error = |e: serde_json::Error| PolicyError::Config {
            path: dir.display().to_string(),
            message: e.to_string(),
        };
        let checkpoint = DistillCheckpoint {
            iteration: self.iteration,
            samples: self.samples,
            normalizer: self.normalizer.clone(),
            config: self.config.clone(),
        };
        write_atomically(
            &dir.join("policy.json"),
            &serde_json::to_vec_pretty(&config).map_err(json_error)?,
        )?;
        write_atomically(
            &dir.join("distill.json"),
            &serde_json::to_vec_pretty(&checkpoint).map_err(json_error)?,
        )?;
        Ok(())
    }

    /// Restores weights, normaliser and progress written by [`Distiller::save`].
    ///
    /// # Errors
    /// [`PolicyError::Io`], [`PolicyError::Config`], [`PolicyError::Shape`].
    pub fn resume(&mut self, dir: &Path) -> Result<(), PolicyError> {
        let checkpoint: DistillCheckpoint = read_json(&dir.join("distill.json"))?;
        load_into_varmap(&self.varmap, &dir.join("policy.safetensors"), &self.device)?;
        self.iteration = checkpoint.iteration;
        self.samples = checkpoint.samples;
        self.normalizer = checkpoint.normalizer;
        let beta = self.teacher_probability();
        for robot in &mut self.robots {
            robot.teacher_drives = robot.rng.random::<f64>() < beta;
        }
        Ok(())
    }
}

/// Steps every robot with its setpoints on `threads` threads; returns which fell (a fall or an
/// unstable simulation).
fn step_all(
    robots: &mut [Robot],
    setpoints: &[[f64; NUM_MOTORS]],
    threads: usize,
) -> Result<Vec<bool>, PolicyError> {
    let count = robots.len();
    let per_thread = count.div_ceil(threads.max(1));
    std::thread::scope(|scope| {
        let handles: Vec<_> = robots
            .chunks_mut(per_thread)
            .zip(setpoints.chunks(per_thread))
            .map(|(part, targets)| {
                scope.spawn(move || {
                    part.iter_mut()
                        .zip(targets)
                        .map(|(robot, target)| match robot.sim.step(target) {
                            Ok(state) => Ok(state.fallen()),
                            Err(ilc_sim::SimError::Unstable { .. }) => Ok(true),
                            Err(e) => Err(PolicyError::from(e)),
                        })
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        let mut fell = Vec::with_capacity(count);
        for handle in handles {
            let part = handle.join().map_err(|_| {
                PolicyError::InvalidTrainConfig("a simulation thread panicked".into())
            })??;
            fell.extend(part);
        }
        Ok(fell)
    })
}
