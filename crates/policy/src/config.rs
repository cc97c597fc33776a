//! The configuration saved beside a policy's weights.

use ilc_sim::SimConfig;
use ilc_sim::constants::NUM_MOTORS;
use serde::{Deserialize, Serialize};

use crate::PolicyError;
use crate::command::CommandRamp;
use crate::observation::{ACTOR_OBS_DIM, ObsNormalizer, VelocityObservation};

/// Everything needed to run a trained [`crate::GruPolicy`]: `policy.json` beside
/// `policy.safetensors`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyConfig {
    /// Observation size (must be [`ACTOR_OBS_DIM`]).
    pub obs_dim: usize,
    /// Hidden size of each GRU layer.
    pub hidden_dim: usize,
    /// Number of stacked GRU layers.
    pub gru_layers: usize,
    /// Output size (must be 10).
    pub action_dim: usize,
    /// Gait cycle duration (s).
    pub clock_period: f64,
    /// Setpoint = neutral + action_scale * output (rad per unit output).
    pub action_scale: f64,
    /// Motor angles of the neutral standing pose the offsets are relative to (rad).
    pub neutral_motor_positions: [f64; NUM_MOTORS],
    /// Observation normalisation (frozen at export).
    pub normalizer: ObsNormalizer,
    /// How the pelvis velocities enter the observation (absent in older files: absolute).
    #[serde(default)]
    pub velocity_observation: VelocityObservation,
    /// When present, the command enters the observation through this ramp (a policy distilled
    /// from the footstep teacher sees the teacher's reference velocity); absent (PPO policies and
    /// older files): the raw command.
    #[serde(default)]
    pub command_ramp: Option<CommandRamp>,
    /// The simulator configuration the policy was trained under (PD gains, rates, randomisation).
    pub sim: SimConfig,
    /// Act with `(pi(o) + mirror pi(mirror o)) / 2` ([`crate::mirror`]): the network also runs
    /// on the mirrored observations, with its own hidden state for the mirrored trajectory, and
    /// the two actions are averaged. The result is left-right symmetric by construction, at
    /// twice the network cost. Absent: false (the network's action as it is).
    #[serde(default)]
    pub mirror_averaged: bool,
    /// Free text: how these weights were produced.
    pub provenance: String,
}

impl PolicyConfig {
    /// Reads and validates `policy.json`.
    ///
    /// # Errors
    /// [`PolicyError::Io`] or [`PolicyError::Config`].
    pub fn load(path: &std::path::Path) -> Result<Self, PolicyError> {
        let config: Self = read_json(path)?;
        let bad = |message: String| PolicyError::Config {
            path: path.display().to_string(),
            message,
        };
        if config.obs_dim != ACTOR_OBS_DIM {
            return Err(bad(format!(
                "obs_dim {} but this build observes {ACTOR_OBS_DIM} values",
                config.obs_dim
            )));
        }
        if config.action_dim != NUM_MOTORS {
            return Err(bad(format!(
                "action_dim {} but Cassie has {NUM_MOTORS} motors",
                config.action_dim
            )));
        }
        if config.normalizer.mean.len() != ACTOR_OBS_DIM
            || config.normalizer.var.len() != ACTOR_OBS_DIM
        {
            return Err(bad("normalizer size does not match obs_dim".into()));
        }
        if config.clock_period.is_nan()
            || config.clock_period <= 0.0
            || config.gru_layers == 0
            || config.hidden_dim == 0
        {
            return Err(bad(
                "clock_period, gru_layers and hidden_dim must be positive".into(),
            ));
        }
        Ok(config)
    }

    /// Gait phase in [0, 1) at simulated `time` (s).
    pub fn phase_at(&self, time: f64) -> f64 {
        (time / self.clock_period).rem_euclid(1.0)
    }
}

/// Reads the JSON file at `path` as a `T`.
///
/// # Errors
/// [`PolicyError::Io`] (unreadable) or [`PolicyError::Config`] (not a valid `T`).
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
) -> Result<T, PolicyError> {
    let text = std::fs::read_to_string(path).map_err(|source| PolicyError::Io {
        path: path.display().to_string(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| PolicyError::Config {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}
