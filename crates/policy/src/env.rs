//! The training environment: one Cassie simulation with randomised starts and dynamics, a
//! velocity command re-drawn at random moments (abruptly: no smoothing, since the interruption
//! study measures exactly what abrupt changes do), the gait clock and the reward.

use ilc_sim::constants::NUM_MOTORS;
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig, SimError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::command::{CommandRamp, PRIMITIVES};
use crate::observation::{VelocityObservation, actor_observation, critic_observation};
use crate::reward::{RewardConfig, RewardInput, RewardTerms, StrideMeans, terms};
use crate::{PolicyError, VelocityCommand};

/// The environment's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Simulator configuration (physics rate, PD gains, randomisation).
    pub sim: SimConfig,
    /// Episode length limit in control ticks (a time-out, bootstrapped). Default 500 (10 s).
    pub episode_ticks: u64,
    /// A new command is drawn after a uniform time in this range (s). Default [1, 3].
    pub command_interval: [f64; 2],
    /// Probability that a drawn command is one of the 8 primitives; otherwise a translation
    /// (walk forward/backward, run, side-step) together with a turn. Default 0.6.
    pub primitive_probability: f64,
    /// Probability that a drawn command is instead uniform in `continuous_ranges`: small
    /// commands give the largest reward gradient for a robot that steps in place, a foothold
    /// for learning to follow commands at all. Default 0 (only the behaviors' commands).
    pub continuous_probability: f64,
    /// Ranges of the continuous commands: x (m/s), y (m/s), turn rate (rad/s).
    /// Default [-0.8, 2.0], [-0.25, 0.25], [-0.2, 0.2].
    pub continuous_ranges: [[f64; 2]; 3],
    /// How the actor sees the pelvis velocities. Default absolute.
    pub velocity_observation: VelocityObservation,
    /// Gait cycle duration (s). Default 0.8.
    pub clock_period: f64,
    /// Setpoint = neutral + action_scale * action (rad). Default 1.0.
    pub action_scale: f64,
    /// Reward weights.
    pub reward: RewardConfig,
    /// When present, the policy tracks the command through this ramp, as the policy distilled
    /// from the footstep teacher does: the actor and the critic observe the ramped reference
    /// and the reward measures tracking of it. The command itself still changes abruptly; the
    /// ramp is part of the policy (its `policy.json` carries the same ramp). Default absent:
    /// the raw command.
    pub command_ramp: Option<CommandRamp>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            sim: SimConfig::default(),
            episode_ticks: 500,
            command_interval: [1.0, 3.0],
            primitive_probability: 0.6,
            continuous_probability: 0.0,
            continuous_ranges: [[-0.8, 2.0], [-0.25, 0.25], [-0.2, 0.2]],
            velocity_observation: VelocityObservation::Absolute,
            clock_period: 0.8,
            action_scale: 1.0,
            reward: RewardConfig::default(),
            command_ramp: None,
        }
    }
}

/// Draws a command: a primitive, or a translation with a turn.
pub fn sample_command(rng: &mut impl Rng, primitive_probability: f64) -> VelocityCommand {
    if rng.random::<f64>() < primitive_probability {
        return PRIMITIVES[rng.random_range(0..PRIMITIVES.len())].1;
    }
    let translations = [
        (0.8, 0.0),
        (-0.8, 0.0),
        (2.0, 0.0),
        (0.0, 0.25),
        (0.0, -0.25),
    ];
    let (x, y) = translations[rng.random_range(0..translations.len())];
    let turn = if rng.random::<bool>() { 0.2 } else { -0.2 };
    VelocityCommand::new(x, y, turn)
}

/// What one environment tick produced.
#[derive(Debug, Clone, Copy)]
pub struct StepOutcome {
    /// Weighted reward of the tick.
    pub reward: f64,
    /// The individual terms.
    pub terms: RewardTerms,
    /// The episode ended (fall, instability or time-out); the environment has been reset.
    pub done: bool,
    /// The end was a time-out (bootstrap the value), not a failure.
    pub timeout: bool,
    /// Length (ticks) and return of the episode that ended, when `done`.
    pub episode: Option<(u64, f64)>,
    /// Tracked (the command after any ramp) and measured forward velocity of the tick (m/s),
    /// for the tracking slope of the learning curve; `None` for a failed tick or an
    /// environment without velocities.
    pub forward_velocity: Option<(f64, f64)>,
}

/// One training environment.
pub struct LocomotionEnv {
    sim: CassieSim,
    config: EnvConfig,
    neutral: [f64; NUM_MOTORS],
    rng: ChaCha8Rng,
    command: VelocityCommand,
    /// The command after [`EnvConfig::command_ramp`] (the command itself without a ramp).
    reference: VelocityCommand,
    ticks_to_next_command: u64,
    previous_action: [f64; NUM_MOTORS],
    previous_feet: [[f64; 3]; 2],
    /// The last gait cycle's ticks: measured `[vx, vy, turn-rate]` then the tracked command's.
    stride: std::collections::VecDeque<[f64; 6]>,
    episode_return: f64,
    instabilities: u64,
}

impl LocomotionEnv {
    /// A new environment whose episodes are drawn from `seed`.
    ///
    /// # Errors
    /// Simulator construction errors.
    pub fn new(model: &CassieModel, config: EnvConfig, seed: u64) -> Result<Self, PolicyError> {
        let sim = CassieSim::new(model, config.sim.clone())?;
        let mut env = Self {
            sim,
            neutral: model.neutral_motor_positions(),
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
            command: VelocityCommand::STOP,
            reference: VelocityCommand::STOP,
            ticks_to_next_command: 0,
            previous_action: [0.0; NUM_MOTORS],
            previous_feet: [[0.0; 3]; 2],
            stride: std::collections::VecDeque::new(),
            episode_return: 0.0,
            instabilities: 0,
        };
        env.reset()?;
        Ok(env)
    }

    /// Starts a new episode.
    ///
    /// # Errors
    /// Simulator reset errors.
    pub fn reset(&mut self) -> Result<(), PolicyError> {
        let episode_seed = self.rng.random::<u64>();
        let state = self.sim.reset(episode_seed)?;
        self.previous_feet = state.foot_position_world;
        self.previous_action = [0.0; NUM_MOTORS];
        self.stride.clear();
        self.episode_return = 0.0;
        self.reference = VelocityCommand::STOP;
        self.draw_command();
        self.advance_reference();
        Ok(())
    }

    /// Moves the reference one tick towards the command (as `GruPolicy` does before it
    /// observes), or sets it to the command without a ramp.
    fn advance_reference(&mut self) {
        match &self.config.command_ramp {
            Some(ramp) => ramp.advance(
                &mut self.reference,
                &self.command,
                1.0 / self.config.sim.control_rate_hz,
            ),
            None => self.reference = self.command,
        }
    }

    fn draw_command(&mut self) {
        self.command = if self.rng.random::<f64>() < self.config.continuous_probability {
            let [x, y, turn] = self.config.continuous_ranges.map(|[lo, hi]| {
                if hi > lo {
                    self.rng.random_range(lo..hi)
                } else {
                    lo
                }
            });
            VelocityCommand::new(x, y, turn)
        } else {
            sample_command(&mut self.rng, self.config.primitive_probability)
        };
        let [lo, hi] = self.config.command_interval;
        let seconds = if hi > lo {
            self.rng.random_range(lo..hi)
        } else {
            lo
        };
        self.ticks_to_next_command =
            (seconds * self.config.sim.control_rate_hz).round().max(1.0) as u64;
    }

    /// The command drawn (what a user asked for).
    pub fn command(&self) -> VelocityCommand {
        self.command
    }

    /// What the policy tracks: the command after the ramp (the command without one).
    pub fn tracked_command(&self) -> VelocityCommand {
        self.reference
    }

    /// Gait phase in [0, 1).
    pub fn phase(&self) -> f64 {
        (self.sim.state().time / self.config.clock_period).rem_euclid(1.0)
    }

    /// Simulation failures (NaN, MuJoCo warnings) met so far; each ended its episode.
    pub fn instabilities(&self) -> u64 {
        self.instabilities
    }

    /// Appends the actor (measured, unnormalised) and critic (true) observations.
    ///
    /// # Errors
    /// [`PolicyError::NonFiniteInput`].
    pub fn observe(&self, actor: &mut Vec<f32>, critic: &mut Vec<f32>) -> Result<(), PolicyError> {
        let phase = self.phase();
        actor_observation(
            actor,
            self.sim.measured_state(),
            phase,
            &self.reference,
            self.config.velocity_observation,
        )?;
        critic_observation(critic, self.sim.state(), phase, &self.reference);
        Ok(())
    }

    /// Applies `action` (policy output, 10 values) for one tick; resets itself when the episode ends.
    ///
    /// # Errors
    /// Reset errors after an episode end.
    pub fn step(&mut self, action: &[f32]) -> Result<StepOutcome, PolicyError> {
        let scale = self.config.action_scale;
        let action: [f64; NUM_MOTORS] = std::array::from_fn(|i| action[i] as f64);
        let targets: [f64; NUM_MOTORS] =
            std::array::from_fn(|i| self.neutral[i] + scale * action[i]);
        let dt = self.sim.control_dt();
        let result = self.sim.step(&targets);
        let mut forward_velocity = None;
        let (reward, reward_terms, failed) = match result {
            Ok(state) => {
                let foot_velocity_world: [[f64; 3]; 2] = std::array::from_fn(|f| {
                    let p = state.foot_position_world[f];
                    let q = self.previous_feet[f];
                    std::array::from_fn(|k| (p[k] - q[k]) / dt)
                });
                self.previous_feet = state.foot_position_world;
                let stride = push_stride(
                    &mut self.stride,
                    (self.config.clock_period * self.config.sim.control_rate_hz).round() as usize,
                    state,
                    &self.reference,
                );
                let input = RewardInput {
                    state,
                    command: &self.reference,
                    phase: (state.time / self.config.clock_period).rem_euclid(1.0),
                    foot_velocity_world,
                    action: &action,
                    previous_action: &self.previous_action,
                    stride,
                };
                if state.fallen() {
                    (0.0, RewardTerms::default(), true)
                } else {
                    forward_velocity = Some((
                        self.reference.x_velocity,
                        state.pelvis_linear_velocity_heading_frame[0],
                    ));
                    let t = terms(&input, &self.config.reward);
                    (t.total(&self.config.reward), t, false)
                }
            }
            Err(SimError::Unstable { .. }) => {
                self.instabilities += 1;
                (0.0, RewardTerms::default(), true)
            }
            Err(e) => return Err(e.into()),
        };
        self.previous_action = action;
        self.episode_return += reward;
        let tick = self.sim.state().tick;
        let timeout = !failed && tick >= self.config.episode_ticks;
        let done = failed || timeout;
        let episode = done.then_some((tick, self.episode_return));
        if done {
            self.reset()?;
        } else {
            self.ticks_to_next_command -= 1;
            if self.ticks_to_next_command == 0 {
                self.draw_command();
            }
            self.advance_reference();
        }
        Ok(StepOutcome {
            reward,
            terms: reward_terms,
            done,
            timeout,
            episode,
            forward_velocity,
        })
    }
}

/// Appends this tick's measured and commanded velocities to the stride window (keeping its last
/// `ticks`, at least one) and returns the window's means.
fn push_stride(
    window: &mut std::collections::VecDeque<[f64; 6]>,
    ticks: usize,
    state: &ilc_sim::CassieState,
    command: &VelocityCommand,
) -> StrideMeans {
    let [vx, vy, _] = state.pelvis_linear_velocity_heading_frame;
    window.push_back([
        vx,
        vy,
        state.yaw_rate(),
        command.x_velocity,
        command.y_velocity,
        command.turn_rate,
    ]);
    while window.len() > ticks.max(1) {
        window.pop_front();
    }
    let n = window.len() as f64;
    let mean = |k: usize| window.iter().map(|row| row[k]).sum::<f64>() / n;
    StrideMeans {
        measured: [mean(0), mean(1), mean(2)],
        commanded: [mean(3), mean(4), mean(5)],
    }
}
