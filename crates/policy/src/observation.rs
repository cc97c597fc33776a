//! The policy's input vector and the critic's privileged input, built from named state parts.
//!
//! Actor observation ([`ACTOR_OBS_DIM`] = 43), from the *measured* state:
//! | part | dim |
//! |---|---|
//! | pelvis orientation, heading removed, quaternion `[w, x, y, z]` | 4 |
//! | pelvis angular velocity, body frame (rad/s) | 3 |
//! | pelvis linear velocity, heading frame (m/s): the simulator's value; [`crate::odometry`] estimates it from the encoders, gyro and stance as a deployed robot would | 3 |
//! | motor positions (rad) | 10 |
//! | motor velocities (rad/s) | 10 |
//! | passive joint positions (rad) | 4 |
//! | passive joint velocities (rad/s) | 4 |
//! | clock `sin(2 pi phase)`, `cos(2 pi phase)` | 2 |
//! | command x-velocity, y-velocity (m/s), turn-rate (rad/s) | 3 |
//!
//! Critic observation ([`CRITIC_OBS_DIM`] = 48), privileged, from the *true* state: the same
//! 38 state values without noise, pelvis height (1), foot normal forces / body weight (2), foot
//! contact flags (2), clock (2), command (3).

use ilc_sim::CassieState;
use serde::{Deserialize, Serialize};

use crate::{PolicyError, VelocityCommand};

/// Size of the actor's input.
pub const ACTOR_OBS_DIM: usize = 43;
/// Size of the critic's input.
pub const CRITIC_OBS_DIM: usize = 48;
/// Robot-state part of the actor observation (everything before the clock).
pub const STATE_DIM: usize = 38;

/// Body weight used to scale foot forces (N): 33.3 kg times g.
const BODY_WEIGHT: f64 = 33.3 * 9.81;

/// Appends the 38 proprioceptive values of `s` (the first [`STATE_DIM`] entries of the actor
/// observation, in its order).
pub fn push_state(out: &mut Vec<f32>, s: &CassieState) {
    let parts: [&[f64]; 7] = [
        &s.pelvis_orientation_heading_frame,
        &s.pelvis_angular_velocity_body,
        &s.pelvis_linear_velocity_heading_frame,
        &s.motor_positions,
        &s.motor_velocities,
        &s.passive_positions,
        &s.passive_velocities,
    ];
    for part in parts {
        out.extend(part.iter().map(|&v| v as f32));
    }
}

fn push_clock_and_command(out: &mut Vec<f32>, phase: f64, command: &VelocityCommand) {
    let angle = std::f64::consts::TAU * phase;
    out.extend([
        angle.sin() as f32,
        angle.cos() as f32,
        command.x_velocity as f32,
        command.y_velocity as f32,
        command.turn_rate as f32,
    ]);
}

/// How the actor sees the pelvis velocities.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityObservation {
    /// As measured (the original observation).
    #[default]
    Absolute,
    /// Relative to the command: forward and leftward velocity minus the commanded ones, each
    /// error saturated at `limit` m/s (the command itself is still observed;
    /// the yaw rate stays absolute: offsetting it destabilised the stepping policy in a probe,
    /// 2 of 3 runs fell even at a third of the command). A policy that
    /// learned to hold still by driving its observed velocity to zero then drives it to the
    /// command instead: the warm start that turns a stepping-in-place policy into one that
    /// moves the commanded way. The saturation bounds the push a large command (run at 2 m/s)
    /// gives such a policy; raising it is a curriculum from gentle to full pushes.
    RelativeToCommand {
        /// Saturation of the velocity errors (m/s).
        limit: f64,
    },
}

/// Appends the actor observation (unnormalised) of `measured` to `out`.
///
/// # Errors
/// [`PolicyError::NonFiniteInput`] if any part is NaN or infinite.
pub fn actor_observation(
    out: &mut Vec<f32>,
    measured: &CassieState,
    phase: f64,
    command: &VelocityCommand,
    velocity: VelocityObservation,
) -> Result<(), PolicyError> {
    let start = out.len();
    push_state(out, measured);
    if let VelocityObservation::RelativeToCommand { limit } = velocity {
        let limit = limit as f32;
        let relative = |measured: f32, commanded: f64| {
            measured - (commanded as f32).clamp(measured - limit, measured + limit)
        };
        out[start + 7] = relative(out[start + 7], command.x_velocity);
        out[start + 8] = relative(out[start + 8], command.y_velocity);
    }
    push_clock_and_command(out, phase, command);
    if let Some(k) = out[start..].iter().position(|v| !v.is_finite()) {
        out.truncate(start);
        return Err(PolicyError::NonFiniteInput {
            field: actor_field_name(k),
        });
    }
    Ok(())
}

/// Appends the critic observation of the true `state` to `out`.
pub fn critic_observation(
    out: &mut Vec<f32>,
    state: &CassieState,
    phase: f64,
    command: &VelocityCommand,
) {
    push_state(out, state);
    out.push(state.pelvis_height as f32);
    out.extend(state.foot_force.iter().map(|&f| (f / BODY_WEIGHT) as f32));
    out.extend(
        state
            .foot_contact
            .iter()
            .map(|&c| if c { 1.0 } else { 0.0 }),
    );
    push_clock_and_command(out, phase, command);
}

/// The name of the actor observation part that index `k` falls in.
pub fn actor_field_name(k: usize) -> &'static str {
    match k {
        0..4 => "pelvis_orientation_heading_frame",
        4..7 => "pelvis_angular_velocity_body",
        7..10 => "pelvis_linear_velocity_heading_frame",
        10..20 => "motor_positions",
        20..30 => "motor_velocities",
        30..34 => "passive_positions",
        34..38 => "passive_velocities",
        38..40 => "clock",
        _ => "command",
    }
}

/// Running mean and variance of observations (parallel Welford), applied as
/// `clamp((x - mean) / sqrt(var + eps), -clip, clip)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNormalizer {
    /// Per-dimension mean.
    pub mean: Vec<f64>,
    /// Per-dimension variance.
    pub var: Vec<f64>,
    /// Number of samples seen.
    pub count: f64,
}

const NORMALIZER_EPS: f64 = 1e-8;

impl ObsNormalizer {
    /// Bound of normalised values: `[-CLIP, CLIP]`.
    pub const CLIP: f32 = 10.0;

    /// Identity-like start: mean 0, variance 1, no samples.
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 0.0,
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Merges a batch of rows (`rows.len()` a multiple of the dimension) into the statistics.
    pub fn update(&mut self, rows: &[f32]) {
        let d = self.dim();
        let n = (rows.len() / d) as f64;
        if n == 0.0 {
            return;
        }
        for j in 0..d {
            let column = rows.iter().skip(j).step_by(d).map(|&v| v as f64);
            let batch_mean = column.clone().sum::<f64>() / n;
            let batch_var = column.map(|v| (v - batch_mean).powi(2)).sum::<f64>() / n;
            let total = self.count + n;
            let delta = batch_mean - self.mean[j];
            let m2 =
                self.var[j] * self.count + batch_var * n + delta * delta * self.count * n / total;
            self.mean[j] += delta * n / total;
            self.var[j] = m2 / total;
        }
        self.count += n;
    }

    /// Per-dimension scale `sqrt(var + eps)` that normalised values are divided by.
    pub fn std(&self) -> Vec<f64> {
        self.var
            .iter()
            .map(|v| (v + NORMALIZER_EPS).sqrt())
            .collect()
    }

    /// Normalises rows in place.
    pub fn normalize(&self, rows: &mut [f32]) {
        let d = self.dim();
        let scale: Vec<f32> = self.std().iter().map(|s| (1.0 / s) as f32).collect();
        for row in rows.chunks_mut(d) {
            for j in 0..d {
                row[j] = ((row[j] - self.mean[j] as f32) * scale[j]).clamp(-Self::CLIP, Self::CLIP);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_matches_direct_statistics() {
        let mut norm = ObsNormalizer::new(2);
        let data: Vec<f32> = (0..20).flat_map(|i| [i as f32, (i * i) as f32]).collect();
        norm.update(&data[..14]);
        norm.update(&data[14..]);
        for j in 0..2 {
            let col: Vec<f64> = data.iter().skip(j).step_by(2).map(|&v| v as f64).collect();
            let mean = col.iter().sum::<f64>() / 20.0;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 20.0;
            assert!((norm.mean[j] - mean).abs() < 1e-9 && (norm.var[j] - var).abs() < 1e-6);
        }
    }

    #[test]
    fn relative_velocities_subtract_the_saturated_command_and_nothing_else() {
        use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
        let model = CassieModel::embedded().unwrap();
        let mut sim = CassieSim::new(&model, SimConfig::nominal()).unwrap();
        let state = sim.reset(3).unwrap().clone();
        // Forward error 0.8 saturates at 0.5, leftward is within the limit, turn stays absolute.
        let command = VelocityCommand::new(
            state.pelvis_linear_velocity_heading_frame[0] + 0.8,
            state.pelvis_linear_velocity_heading_frame[1] - 0.25,
            state.pelvis_angular_velocity_body[2] + 0.2,
        );
        let (mut absolute, mut relative) = (Vec::new(), Vec::new());
        actor_observation(
            &mut absolute,
            &state,
            0.3,
            &command,
            VelocityObservation::Absolute,
        )
        .unwrap();
        let mode = VelocityObservation::RelativeToCommand { limit: 0.5 };
        actor_observation(&mut relative, &state, 0.3, &command, mode).unwrap();
        for (k, (a, r)) in absolute.iter().zip(&relative).enumerate() {
            let expected = match k {
                7 => -0.5,
                8 => 0.25,
                _ => *a,
            };
            assert!(
                (r - expected).abs() < 1e-5,
                "{k} ({}): {r}",
                actor_field_name(k)
            );
        }
        assert_eq!(
            &relative[40..],
            &[0.8, -0.25, 0.2],
            "the command is still observed"
        );
    }
}
