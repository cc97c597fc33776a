//! Cassie's left-right mirror symmetry, as maps of the actor's observation and action, and the
//! mirror-symmetry loss of PPO training (Yu, Turk and Liu 2018, "Learning Symmetric and
//! Low-Energy Locomotion").
//!
//! Reflecting the world in the pelvis' sagittal plane swaps the legs, negates every hip roll and
//! hip yaw (the pitch-axis joints keep their sign), negates the roll and yaw parts of the
//! orientation and of the angular velocity, the sideways velocity, and the y-velocity and
//! turn-rate commands, and shifts the gait clock by half a cycle (the right foot swings half a
//! cycle after the left, so `sin` and `cos` change sign). Each map is a signed permutation:
//! entry `i` of the mirror is `sign * x[source]`.

use candle_core::{Device, Tensor};

use crate::observation::{ACTOR_OBS_DIM, ObsNormalizer};
use ilc_sim::constants::NUM_MOTORS;

/// One leg's 5 motors (hip roll, hip yaw, hip pitch, knee, foot): signs under the mirror.
const MOTOR_SIGNS: [f32; 5] = [-1.0, -1.0, 1.0, 1.0, 1.0];

/// `(source, sign)` of each of the 10 actions (motor order: left leg, then right leg).
pub fn action_mirror() -> [(usize, f32); NUM_MOTORS] {
    std::array::from_fn(|i| ((i + 5) % 10, MOTOR_SIGNS[i % 5]))
}

/// `(source, sign)` of each of the [`ACTOR_OBS_DIM`] observation entries (layout in
/// [`crate::observation`]).
pub fn observation_mirror() -> [(usize, f32); ACTOR_OBS_DIM] {
    std::array::from_fn(|i| match i {
        // Orientation [w, x, y, z]: roll (x) and yaw (z) parts change sign.
        0 | 2 => (i, 1.0),
        1 | 3 => (i, -1.0),
        // Angular velocity, body frame: about x and z change sign.
        4 | 6 => (i, -1.0),
        5 => (i, 1.0),
        // Linear velocity, heading frame: sideways changes sign.
        7 | 9 => (i, 1.0),
        8 => (i, -1.0),
        // Motor positions and velocities: the other leg's, roll and yaw negated.
        10..30 => {
            let block = 10 + (i - 10) / 10 * 10;
            let k = i - block;
            (block + (k + 5) % 10, MOTOR_SIGNS[k % 5])
        }
        // Passive positions and velocities (shin, tarsus per leg): the other leg's.
        30..38 => {
            let block = 30 + (i - 30) / 4 * 4;
            (block + (i - block + 2) % 4, 1.0)
        }
        // Clock half a cycle on: sin and cos change sign.
        38 | 39 => (i, -1.0),
        // Command: x stays, y and turn-rate change sign.
        40 => (i, 1.0),
        _ => (i, -1.0),
    })
}

/// Applies a signed permutation to one row.
pub fn apply(map: &[(usize, f32)], row: &[f32]) -> Vec<f32> {
    map.iter()
        .map(|&(source, sign)| sign * row[source])
        .collect()
}

/// The mirror as a map of batched tensors: of normalised actor observations (the network's
/// input) and of action means (its output).
///
/// With normalisation `n = (x - mean) / std`, the normalised mirror of `n` is
/// `(sign * (n[source] std[source] + mean[source]) - mean) / std`, an affine map of the
/// gathered entries, clamped as the normaliser clamps.
#[derive(Debug, Clone)]
pub struct TensorMirror {
    observation_source: Tensor,
    observation_scale: Tensor,
    observation_offset: Tensor,
    action_source: Tensor,
    action_sign: Tensor,
}

impl TensorMirror {
    /// The maps for observations normalised by `normalizer`.
    ///
    /// # Errors
    /// A normaliser not of [`ACTOR_OBS_DIM`] values, or candle errors.
    pub fn new(normalizer: &ObsNormalizer, device: &Device) -> candle_core::Result<Self> {
        if normalizer.dim() != ACTOR_OBS_DIM {
            return Err(candle_core::Error::Msg(format!(
                "the mirror needs a normaliser of the {ACTOR_OBS_DIM} actor observations, not {}",
                normalizer.dim()
            )));
        }
        let std = normalizer.std();
        let mean = &normalizer.mean;
        let observation = observation_mirror();
        let source: Vec<u32> = observation.iter().map(|&(s, _)| s as u32).collect();
        let scale: Vec<f32> = observation
            .iter()
            .enumerate()
            .map(|(i, &(s, sign))| (sign as f64 * std[s] / std[i]) as f32)
            .collect();
        let offset: Vec<f32> = observation
            .iter()
            .enumerate()
            .map(|(i, &(s, sign))| ((sign as f64 * mean[s] - mean[i]) / std[i]) as f32)
            .collect();
        let action = action_mirror();
        let action_source: Vec<u32> = action.iter().map(|&(s, _)| s as u32).collect();
        let action_sign: Vec<f32> = action.iter().map(|&(_, sign)| sign).collect();
        Ok(Self {
            observation_source: Tensor::new(source, device)?,
            observation_scale: Tensor::new(scale, device)?,
            observation_offset: Tensor::new(offset, device)?,
            action_source: Tensor::new(action_source, device)?,
            action_sign: Tensor::new(action_sign, device)?,
        })
    }

    /// Mirrors normalised observations `[.., ACTOR_OBS_DIM]`.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn observations(&self, normalized: &Tensor) -> candle_core::Result<Tensor> {
        let last = normalized.rank() - 1;
        normalized
            .index_select(&self.observation_source, last)?
            .broadcast_mul(&self.observation_scale)?
            .broadcast_add(&self.observation_offset)?
            .clamp(-ObsNormalizer::CLIP, ObsNormalizer::CLIP)
    }

    /// Mirrors action means `[.., NUM_MOTORS]`.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn actions(&self, means: &Tensor) -> candle_core::Result<Tensor> {
        let last = means.rank() - 1;
        means
            .index_select(&self.action_source, last)?
            .broadcast_mul(&self.action_sign)
    }

    /// The mirror-averaged action `(pi(o) + mirror pi(mirror o)) / 2` from the means for the
    /// observations and for their mirror (both `[.., NUM_MOTORS]`): left-right symmetric by
    /// construction.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn average(&self, means: &Tensor, mirrored_means: &Tensor) -> candle_core::Result<Tensor> {
        means.add(&self.actions(mirrored_means)?)?.affine(0.5, 0.0)
    }
}

/// The mirror-symmetry loss `mean |pi(mirror o) - mirror pi(o)|^2`: `means` `[.., NUM_MOTORS]`
/// are the actor's means for the normalised observations, `mirrored_means` its means for their
/// mirror (over sequences, run from the memory the actor built on the mirrored trajectory during
/// the rollout). Gradients flow through both sides.
///
/// # Errors
/// candle shape errors.
pub fn mirror_loss(
    mirror: &TensorMirror,
    means: &Tensor,
    mirrored_means: &Tensor,
) -> candle_core::Result<Tensor> {
    mirrored_means
        .sub(&mirror.actions(means)?)?
        .sqr()?
        .mean_all()
}
