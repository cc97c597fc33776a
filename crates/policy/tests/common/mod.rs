//! Helpers shared by the policy crate's integration tests.

use ilc_policy::env::EnvConfig;
use ilc_policy::train::{LocomotionTrainConfig, PpoConfig};
use ilc_sim::SimConfig;

/// A locomotion training run small enough for a test: 2 environments, 8-tick rollouts, an
/// 8-unit GRU and physics at 1 kHz.
pub fn small_config() -> LocomotionTrainConfig {
    LocomotionTrainConfig {
        ppo: PpoConfig {
            num_envs: 2,
            rollout_steps: 8,
            chunk_len: 4,
            epochs: 1,
            mini_batches: 1,
            hidden_dim: 8,
            gru_layers: 2,
            critic_hidden: vec![16],
            ..PpoConfig::default()
        },
        env: EnvConfig {
            sim: SimConfig {
                physics_rate_hz: 1000.0,
                ..SimConfig::default()
            },
            ..EnvConfig::default()
        },
        ..LocomotionTrainConfig::default()
    }
}
