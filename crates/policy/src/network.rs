//! The actor (stacked GRU + linear head), the critic (MLP on the privileged observation), and the
//! deployable [`GruPolicy`].
//!
//! Tensor names follow the checkpoint layout: `actor.gru{k}.{weight_ih_l0, weight_hh_l0,
//! bias_ih_l0, bias_hh_l0}` (PyTorch GRU gate order r, z, n), `actor.head.{weight, bias}`,
//! `critic.layer{k}.{weight, bias}`, and `log_std` (the Gaussian's state-independent log
//! standard deviation, training only).

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, IndexOp, Module, Tensor};
use candle_nn::rnn::{GRU, GRUConfig, GRUState};
use candle_nn::{Init, Linear, RNN, VarBuilder};
use ilc_sim::CassieState;
use ilc_sim::constants::NUM_MOTORS;

use crate::mirror::TensorMirror;
use crate::observation::{ACTOR_OBS_DIM, actor_observation};
use crate::{LocomotionPolicy, PolicyConfig, PolicyError, VelocityCommand};

/// Standard deviation of the head's initial weights: actions start near the neutral pose.
const HEAD_INIT_STD: f64 = 0.01;

/// The recurrent actor: `layers` GRUs of `hidden_dim`, then a linear head to the action mean.
pub struct Actor {
    grus: Vec<GRU>,
    head: Linear,
    hidden_dim: usize,
}

impl Actor {
    /// Builds (or loads, through `vb`) an actor.
    ///
    /// # Errors
    /// candle errors (shape mismatch when loading).
    pub fn new(
        obs_dim: usize,
        hidden_dim: usize,
        layers: usize,
        action_dim: usize,
        vb: VarBuilder,
    ) -> candle_core::Result<Self> {
        let grus = (0..layers)
            .map(|k| {
                let input = if k == 0 { obs_dim } else { hidden_dim };
                candle_nn::rnn::gru(
                    input,
                    hidden_dim,
                    GRUConfig::default(),
                    vb.pp(format!("gru{k}")),
                )
            })
            .collect::<candle_core::Result<Vec<_>>>()?;
        let head_vb = vb.pp("head");
        let weight = head_vb.get_with_hints(
            (action_dim, hidden_dim),
            "weight",
            Init::Randn {
                mean: 0.0,
                stdev: HEAD_INIT_STD,
            },
        )?;
        let bias = head_vb.get_with_hints(action_dim, "bias", Init::Const(0.0))?;
        Ok(Self {
            grus,
            head: Linear::new(weight, Some(bias)),
            hidden_dim,
        })
    }

    /// The tensors an actor of this size has, with their shapes.
    pub fn expected_tensors(
        obs_dim: usize,
        hidden_dim: usize,
        layers: usize,
        action_dim: usize,
    ) -> Vec<(String, Vec<usize>)> {
        let mut out = Vec::new();
        for k in 0..layers {
            let input = if k == 0 { obs_dim } else { hidden_dim };
            out.push((
                format!("actor.gru{k}.weight_ih_l0"),
                vec![3 * hidden_dim, input],
            ));
            out.push((
                format!("actor.gru{k}.weight_hh_l0"),
                vec![3 * hidden_dim, hidden_dim],
            ));
            out.push((format!("actor.gru{k}.bias_ih_l0"), vec![3 * hidden_dim]));
            out.push((format!("actor.gru{k}.bias_hh_l0"), vec![3 * hidden_dim]));
        }
        out.push(("actor.head.weight".into(), vec![action_dim, hidden_dim]));
        out.push(("actor.head.bias".into(), vec![action_dim]));
        out
    }

    /// Zero hidden state for `batch` robots: one `[batch, hidden_dim]` tensor per layer.
    ///
    /// # Errors
    /// candle allocation errors.
    pub fn zero_hidden(&self, batch: usize, device: &Device) -> candle_core::Result<Vec<Tensor>> {
        (0..self.grus.len())
            .map(|_| Tensor::zeros((batch, self.hidden_dim), DType::F32, device))
            .collect()
    }

    /// One tick: `obs` `[batch, obs_dim]` (normalised) and the hidden state; returns the action
    /// mean `[batch, action_dim]` and the next hidden state.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn step(
        &self,
        obs: &Tensor,
        hidden: &[Tensor],
    ) -> candle_core::Result<(Tensor, Vec<Tensor>)> {
        let mut input = obs.clone();
        let mut next = Vec::with_capacity(self.grus.len());
        for (gru, h) in self.grus.iter().zip(hidden) {
            let state = gru.step(&input, &GRUState { h: h.clone() })?;
            input = state.h.clone();
            next.push(state.h);
        }
        Ok((self.head.forward(&input)?, next))
    }

    /// A sequence for BPTT: `obs` `[batch, len, obs_dim]`, initial hidden per layer
    /// `[batch, hidden]`, `masks` `[batch, len]` (0 where a new episode starts, resetting the
    /// hidden state before that tick). Returns the action means `[batch, len, action_dim]`.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn sequence(
        &self,
        obs: &Tensor,
        initial: &[Tensor],
        masks: &Tensor,
    ) -> candle_core::Result<Tensor> {
        let len = obs.dim(1)?;
        let mut hidden: Vec<Tensor> = initial.to_vec();
        let mut means = Vec::with_capacity(len);
        for t in 0..len {
            let mask = masks.i((.., t))?.unsqueeze(1)?;
            let masked: Vec<Tensor> = hidden
                .iter()
                .map(|h| h.broadcast_mul(&mask))
                .collect::<candle_core::Result<_>>()?;
            let (mean, next) = self.step(&obs.i((.., t, ..))?, &masked)?;
            hidden = next;
            means.push(mean);
        }
        Tensor::stack(&means, 1)
    }
}

/// `hidden` (one `[batch, hidden_dim]` tensor per layer) with row `index` zeroed: a new
/// episode of that robot only.
///
/// # Errors
/// candle errors.
pub fn clear_hidden_row(hidden: &[Tensor], index: usize) -> candle_core::Result<Vec<Tensor>> {
    let Some(first) = hidden.first() else {
        return Ok(Vec::new());
    };
    let batch = first.dim(0)?;
    let mask: Vec<f32> = (0..batch)
        .map(|i| if i == index { 0.0 } else { 1.0 })
        .collect();
    let mask = Tensor::from_vec(mask, (batch, 1), first.device())?;
    hidden.iter().map(|h| h.broadcast_mul(&mask)).collect()
}

/// The critic: an MLP with ELU activations on the privileged observation.
pub struct Critic {
    layers: Vec<Linear>,
}

impl Critic {
    /// Builds a critic with the given hidden sizes.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(input_dim: usize, hidden: &[usize], vb: VarBuilder) -> candle_core::Result<Self> {
        let mut layers = Vec::new();
        let mut input = input_dim;
        for (k, &width) in hidden.iter().chain(std::iter::once(&1)).enumerate() {
            layers.push(candle_nn::linear(input, width, vb.pp(format!("layer{k}")))?);
            input = width;
        }
        Ok(Self { layers })
    }

    /// Values `[batch]` of critic observations `[batch, input_dim]`.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn forward(&self, obs: &Tensor) -> candle_core::Result<Tensor> {
        let mut x = obs.clone();
        for (k, layer) in self.layers.iter().enumerate() {
            x = layer.forward(&x)?;
            if k + 1 < self.layers.len() {
                x = x.elu(1.0)?;
            }
        }
        x.squeeze(1)
    }
}

/// Reads a deployable policy folder: `policy.json` (validated) and the tensors of
/// `policy.safetensors` (shapes not yet checked).
///
/// # Errors
/// [`PolicyError::Io`], [`PolicyError::Config`] or [`PolicyError::Weights`].
pub fn load_policy_files(
    dir: &Path,
) -> Result<(PolicyConfig, HashMap<String, Tensor>), PolicyError> {
    let config = PolicyConfig::load(&dir.join("policy.json"))?;
    let weights_path = dir.join("policy.safetensors");
    let bytes = std::fs::read(&weights_path).map_err(|source| PolicyError::Io {
        path: weights_path.display().to_string(),
        source,
    })?;
    let tensors = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| {
        PolicyError::Weights {
            path: weights_path.display().to_string(),
            message: e.to_string(),
        }
    })?;
    Ok((config, tensors))
}

/// A trained GRU policy for deployment: deterministic (the Gaussian's mean), batched over
/// `batch` robots that each keep their own hidden state.
pub struct GruPolicy {
    actor: Actor,
    config: PolicyConfig,
    /// Per layer `[batch, hidden]`, or with [`PolicyConfig::mirror_averaged`] `[2 batch, hidden]`:
    /// the robots' memories, then those of their mirrored trajectories.
    hidden: Vec<Tensor>,
    /// The mirror maps, with [`PolicyConfig::mirror_averaged`].
    mirror: Option<TensorMirror>,
    /// Per robot: the command after [`PolicyConfig::command_ramp`] (unused without a ramp).
    references: Vec<VelocityCommand>,
    device: Device,
    batch: usize,
    scratch: Vec<f32>,
}

impl GruPolicy {
    /// Loads `policy.safetensors` and `policy.json` from `dir`, checking every tensor's shape.
    ///
    /// # Errors
    /// [`PolicyError::Io`], [`PolicyError::Config`], [`PolicyError::Weights`] or
    /// [`PolicyError::Shape`].
    pub fn load(dir: &Path) -> Result<Self, PolicyError> {
        let (config, tensors) = load_policy_files(dir)?;
        let weights_path = dir.join("policy.safetensors");
        Self::from_tensors(config, tensors, &weights_path.display().to_string())
    }

    /// Builds a policy from named tensors (e.g. a training checkpoint's actor).
    ///
    /// # Errors
    /// [`PolicyError::Shape`] naming the first missing or misshapen tensor.
    pub fn from_tensors(
        config: PolicyConfig,
        tensors: HashMap<String, Tensor>,
        source: &str,
    ) -> Result<Self, PolicyError> {
        for (name, expected) in Actor::expected_tensors(
            config.obs_dim,
            config.hidden_dim,
            config.gru_layers,
            config.action_dim,
        ) {
            let found = match tensors.get(&name) {
                Some(t) if t.dims() == expected.as_slice() => continue,
                Some(t) => format!("{:?}", t.dims()),
                None => "nothing (missing)".to_string(),
            };
            return Err(PolicyError::Shape {
                path: source.to_string(),
                name,
                expected,
                found,
            });
        }
        let device = Device::Cpu;
        let tensors = tensors
            .into_iter()
            .map(|(k, v)| Ok((k, v.to_dtype(DType::F32)?)))
            .collect::<candle_core::Result<HashMap<_, _>>>()?;
        let vb = VarBuilder::from_tensors(tensors, DType::F32, &device);
        let actor = Actor::new(
            config.obs_dim,
            config.hidden_dim,
            config.gru_layers,
            config.action_dim,
            vb.pp("actor"),
        )?;
        let mirror = if config.mirror_averaged {
            Some(TensorMirror::new(&config.normalizer, &device)?)
        } else {
            None
        };
        let hidden = actor.zero_hidden(if mirror.is_some() { 2 } else { 1 }, &device)?;
        Ok(Self {
            actor,
            config,
            hidden,
            mirror,
            references: vec![VelocityCommand::STOP],
            device,
            batch: 1,
            scratch: Vec::new(),
        })
    }

    /// Rows of the hidden state: one per robot, two with the mirror average.
    fn hidden_rows(&self) -> usize {
        if self.mirror.is_some() {
            2 * self.batch
        } else {
            self.batch
        }
    }

    /// The configuration the policy was trained and exported with.
    pub fn config(&self) -> &PolicyConfig {
        &self.config
    }

    /// Sets how many robots one [`GruPolicy::act_batch`] call serves, resetting every hidden state.
    ///
    /// # Errors
    /// candle allocation errors.
    pub fn set_batch_size(&mut self, batch: usize) -> Result<(), PolicyError> {
        self.batch = batch;
        self.hidden = self.actor.zero_hidden(self.hidden_rows(), &self.device)?;
        self.references = vec![VelocityCommand::STOP; batch];
        Ok(())
    }

    /// Clears the hidden state of robot `index` only.
    ///
    /// # Errors
    /// candle errors.
    pub fn reset_index(&mut self, index: usize) -> Result<(), PolicyError> {
        self.hidden = clear_hidden_row(&self.hidden, index)?;
        if self.mirror.is_some() {
            self.hidden = clear_hidden_row(&self.hidden, self.batch + index)?;
        }
        if let Some(reference) = self.references.get_mut(index) {
            *reference = VelocityCommand::STOP;
        }
        Ok(())
    }

    /// Setpoints for every robot of the batch: `inputs[i] = (measured state, phase, command)`.
    ///
    /// # Errors
    /// [`PolicyError::BatchSize`], [`PolicyError::NonFiniteInput`], [`PolicyError::NonFiniteOutput`].
    pub fn act_batch(
        &mut self,
        inputs: &[(&CassieState, f64, VelocityCommand)],
    ) -> Result<Vec<[f64; NUM_MOTORS]>, PolicyError> {
        if inputs.len() != self.batch {
            return Err(PolicyError::BatchSize {
                expected: self.batch,
                got: inputs.len(),
            });
        }
        self.scratch.clear();
        let dt = 1.0 / self.config.sim.control_rate_hz;
        for ((state, phase, command), reference) in inputs.iter().zip(&mut self.references) {
            let observed_command = match &self.config.command_ramp {
                Some(ramp) => {
                    ramp.advance(reference, command, dt);
                    *reference
                }
                None => *command,
            };
            actor_observation(
                &mut self.scratch,
                state,
                *phase,
                &observed_command,
                self.config.velocity_observation,
            )?;
        }
        self.config.normalizer.normalize(&mut self.scratch);
        let obs = Tensor::from_slice(&self.scratch, (self.batch, ACTOR_OBS_DIM), &self.device)?;
        let (mean, next) = match &self.mirror {
            Some(mirror) => {
                let both = Tensor::cat(&[&obs, &mirror.observations(&obs)?], 0)?;
                let (means, next) = self.actor.step(&both, &self.hidden)?;
                let average = mirror.average(
                    &means.narrow(0, 0, self.batch)?,
                    &means.narrow(0, self.batch, self.batch)?,
                )?;
                (average, next)
            }
            None => self.actor.step(&obs, &self.hidden)?,
        };
        self.hidden = next.iter().map(Tensor::detach).collect();
        let rows = mean.to_vec2::<f32>()?;
        let neutral = self.config.neutral_motor_positions;
        let scale = self.config.action_scale;
        rows.iter()
            .map(|row| {
                let mut out = [0.0; NUM_MOTORS];
                for i in 0..NUM_MOTORS {
                    let v = neutral[i] + scale * row[i] as f64;
                    if !v.is_finite() {
                        return Err(PolicyError::NonFiniteOutput { index: i });
                    }
                    out[i] = v;
                }
                Ok(out)
            })
            .collect()
    }
}

impl LocomotionPolicy for GruPolicy {
    fn reset(&mut self) {
        if let Ok(hidden) = self.actor.zero_hidden(self.hidden_rows(), &self.device) {
            self.hidden = hidden;
        }
        self.references = vec![VelocityCommand::STOP; self.batch];
    }

    fn act(
        &mut self,
        state: &CassieState,
        phase: f64,
        command: &VelocityCommand,
    ) -> Result<[f64; NUM_MOTORS], PolicyError> {
        if self.batch != 1 {
            self.set_batch_size(1)?;
        }
        let mut out = self.act_batch(&[(state, phase, *command)])?;
        Ok(out.remove(0))
    }

    fn clock_period(&self) -> f64 {
        self.config.clock_period
    }
}
