//! The locomotion control policy of the paper: a GRU network that maps Cassie's proprioceptive
//! state, a periodic gait clock and a velocity command (x, y, turn-rate) to 10 PD setpoints at
//! 50 Hz, and its recurrent-PPO training.
//!
//! - [`LocomotionPolicy`]: the narrow trait other crates depend on.
//! - [`GruPolicy`]: the trained network in candle, loaded from `policy.safetensors` +
//!   `policy.json` (see [`PolicyConfig`]), with shape checks that name what does not match.
//! - [`observation`]: the input vector, part by part with dimensions.
//! - [`footstep`]: a model-based walking controller (capture-point footstep placement), the
//!   teacher the shipped GRU is distilled from; [`distill`]: that DAgger distillation.
//! - [`env`], [`reward`], [`ppo`], [`storage`], [`train`]: the PPO training environment, reward
//!   terms, PPO maths, rollout storage and the runner; [`mirror`]: Cassie's left-right mirror
//!   maps and the mirror-symmetry loss.
//! - [`evaluation`]: the acceptance evaluation of any [`LocomotionPolicy`]; [`odometry`]: the
//!   pelvis velocity estimated from the legs, for a policy run without the true velocity.

pub mod command;
mod config;
pub mod distill;
pub mod env;
mod error;
pub mod evaluation;
pub mod footstep;
pub mod mirror;
pub mod network;
pub mod observation;
pub mod odometry;
pub mod optim;
pub mod ppo;
pub mod reward;
pub mod storage;
pub mod train;

pub use command::VelocityCommand;
pub use config::PolicyConfig;
pub use error::PolicyError;
pub use network::GruPolicy;

use ilc_sim::CassieState;
use ilc_sim::constants::NUM_MOTORS;

/// What every controller of Cassie's legs offers: a recurrent map from (state, gait clock,
/// command) to PD setpoints.
pub trait LocomotionPolicy {
    /// Clears the recurrent state (start of an episode).
    fn reset(&mut self);
    /// PD setpoints (rad, motor order of [`ilc_sim::constants::MOTOR_JOINTS`]) for the next
    /// control tick, from the measured `state`, the gait `phase` in [0, 1) and the `command`.
    ///
    /// # Errors
    /// [`PolicyError`] on non-finite inputs or a candle failure.
    fn act(
        &mut self,
        state: &CassieState,
        phase: f64,
        command: &VelocityCommand,
    ) -> Result<[f64; NUM_MOTORS], PolicyError>;
    /// Duration of one gait cycle (s); `phase = (time / period) mod 1`.
    fn clock_period(&self) -> f64;
    /// Whether [`LocomotionPolicy::act`] wants the simulator's true state rather than the
    /// sensors' (a privileged teacher such as [`footstep::FootstepController`]).
    fn reads_true_state(&self) -> bool {
        false
    }
}
