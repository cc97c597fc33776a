//! Reward terms of the locomotion task, each a small named function with values in [0, 1],
//! weighted by [`RewardConfig`] and logged one by one during training.
//!
//! The periodic terms follow Siekmann et al. 2021 ("Sim-to-real learning of all common bipedal
//! gaits via periodic reward composition"): a gait clock splits each cycle into a swing and a
//! stance phase per foot (the right foot half a cycle behind the left); in swing the foot should
//! carry no force, in stance it should not move.

use ilc_sim::CassieState;
use ilc_sim::constants::NUM_MOTORS;
use serde::{Deserialize, Serialize};

use crate::VelocityCommand;

/// Weights and scales of the reward terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// Weight of [`velocity_tracking`].
    pub velocity_tracking: f64,
    /// Weight of [`turn_rate_tracking`].
    pub turn_rate_tracking: f64,
    /// Weight of [`swing_foot_velocity`].
    pub swing_foot_velocity: f64,
    /// Weight of [`stance_foot_speed`].
    pub stance_foot_speed: f64,
    /// Weight of [`swing_foot_force`].
    pub swing_foot_force: f64,
    /// Weight of [`orientation`].
    pub orientation: f64,
    /// Weight of [`pelvis_height`].
    pub pelvis_height: f64,
    /// Weight of [`action_smoothness`].
    pub action_smoothness: f64,
    /// Weight of [`torque`].
    pub torque: f64,
    /// Weight of [`stride_velocity_tracking`]. Default 0.
    pub stride_velocity_tracking: f64,
    /// Weight of [`stride_turn_rate_tracking`]. Default 0.
    pub stride_turn_rate_tracking: f64,
    /// Fraction of the gait cycle each foot swings (the rest is stance). Default 0.4.
    pub swing_ratio: f64,
    /// Pelvis height the gait should keep (m). Default 0.95.
    pub target_height: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            velocity_tracking: 0.3,
            turn_rate_tracking: 0.2,
            swing_foot_velocity: 0.0,
            stance_foot_speed: 0.1,
            swing_foot_force: 0.1,
            orientation: 0.1,
            pelvis_height: 0.05,
            action_smoothness: 0.1,
            torque: 0.05,
            stride_velocity_tracking: 0.0,
            stride_turn_rate_tracking: 0.0,
            swing_ratio: 0.4,
            target_height: 0.95,
        }
    }
}

/// Names of the terms, in [`RewardTerms::values`] order.
pub const TERM_NAMES: [&str; 11] = [
    "velocity_tracking",
    "turn_rate_tracking",
    "swing_foot_velocity",
    "stance_foot_speed",
    "swing_foot_force",
    "orientation",
    "pelvis_height",
    "action_smoothness",
    "torque",
    "stride_velocity_tracking",
    "stride_turn_rate_tracking",
];

/// The value of every term at one tick, each in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardTerms {
    /// See [`velocity_tracking`].
    pub velocity_tracking: f64,
    /// See [`turn_rate_tracking`].
    pub turn_rate_tracking: f64,
    /// See [`swing_foot_velocity`].
    pub swing_foot_velocity: f64,
    /// See [`stance_foot_speed`].
    pub stance_foot_speed: f64,
    /// See [`swing_foot_force`].
    pub swing_foot_force: f64,
    /// See [`orientation`].
    pub orientation: f64,
    /// See [`pelvis_height`].
    pub pelvis_height: f64,
    /// See [`action_smoothness`].
    pub action_smoothness: f64,
    /// See [`torque`].
    pub torque: f64,
    /// See [`stride_velocity_tracking`].
    pub stride_velocity_tracking: f64,
    /// See [`stride_turn_rate_tracking`].
    pub stride_turn_rate_tracking: f64,
}

impl RewardTerms {
    /// Term values in [`TERM_NAMES`] order.
    pub fn values(&self) -> [f64; TERM_NAMES.len()] {
        [
            self.velocity_tracking,
            self.turn_rate_tracking,
            self.swing_foot_velocity,
            self.stance_foot_speed,
            self.swing_foot_force,
            self.orientation,
            self.pelvis_height,
            self.action_smoothness,
            self.torque,
            self.stride_velocity_tracking,
            self.stride_turn_rate_tracking,
        ]
    }

    /// The weighted sum.
    pub fn total(&self, c: &RewardConfig) -> f64 {
        let w = [
            c.velocity_tracking,
            c.turn_rate_tracking,
            c.swing_foot_velocity,
            c.stance_foot_speed,
            c.swing_foot_force,
            c.orientation,
            c.pelvis_height,
            c.action_smoothness,
            c.torque,
            c.stride_velocity_tracking,
            c.stride_turn_rate_tracking,
        ];
        self.values().iter().zip(w).map(|(v, w)| v * w).sum()
    }
}

/// Everything the reward reads at one tick.
pub struct RewardInput<'a> {
    /// True state after the tick.
    pub state: &'a CassieState,
    /// The command being tracked.
    pub command: &'a VelocityCommand,
    /// Gait phase in [0, 1) at the tick.
    pub phase: f64,
    /// Foot velocities over the tick in the world frame (m/s), left then right.
    pub foot_velocity_world: [[f64; 3]; 2],
    /// This tick's and the previous tick's policy outputs.
    pub action: &'a [f64; NUM_MOTORS],
    /// The previous tick's policy output.
    pub previous_action: &'a [f64; NUM_MOTORS],
    /// Means over the last gait cycle, this tick included.
    pub stride: StrideMeans,
}

/// Means over the last gait cycle (or the episode so far, when shorter): measured and
/// commanded heading-frame x- and y-velocity (m/s) and turn-rate (rad/s). A gait sways within
/// each stride, so the per-tick tracking terms average a sharp optimum into a flat one; the means
/// over a stride keep it sharp, and a steady drift or shortfall is what they see.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StrideMeans {
    /// Mean measured `[vx, vy, turn-rate]`.
    pub measured: [f64; 3],
    /// Mean tracked command `[vx, vy, turn-rate]` over the same ticks.
    pub commanded: [f64; 3],
}

/// Smooth indicator of `phase` lying in the swing window `[0, ratio)` (1 inside, 0 outside).
pub fn swing_indicator(phase: f64, ratio: f64) -> f64 {
    let width = 0.03;
    let rise = 1.0 / (1.0 + (-(phase - width) / (0.3 * width)).exp());
    let fall = 1.0 / (1.0 + (-(ratio - width - phase) / (0.3 * width)).exp());
    rise * fall
}

/// Swing indicators of the left and right foot (the right foot half a cycle later).
pub fn swing_indicators(phase: f64, ratio: f64) -> [f64; 2] {
    [
        swing_indicator(phase, ratio),
        swing_indicator((phase + 0.5).rem_euclid(1.0), ratio),
    ]
}

/// `exp(-|v_xy - command_xy| / 0.5 m/s)`: heading-frame planar velocity tracking. The
/// exponent is linear in the error so that a robot far from the target (stepping in place when
/// told to run at 2 m/s) still feels a gradient.
pub fn velocity_tracking(i: &RewardInput) -> f64 {
    let v = i.state.pelvis_linear_velocity_heading_frame;
    let error =
        ((v[0] - i.command.x_velocity).powi(2) + (v[1] - i.command.y_velocity).powi(2)).sqrt();
    (-error / 0.5).exp()
}

/// `exp(-|yaw_rate - command| / 0.25 rad/s)`.
pub fn turn_rate_tracking(i: &RewardInput) -> f64 {
    let error = (i.state.yaw_rate() - i.command.turn_rate).abs();
    (-error / 0.25).exp()
}

/// `exp(-|mean v_xy - mean command_xy| / 0.1 m/s)` over the last stride ([`StrideMeans`]).
pub fn stride_velocity_tracking(i: &RewardInput) -> f64 {
    let [vx, vy, _] = i.stride.measured;
    let [cx, cy, _] = i.stride.commanded;
    let error = ((vx - cx).powi(2) + (vy - cy).powi(2)).sqrt();
    (-error / 0.1).exp()
}

/// `exp(-|mean turn-rate - mean command| / 0.05 rad/s)` over the last stride.
pub fn stride_turn_rate_tracking(i: &RewardInput) -> f64 {
    let error = (i.stride.measured[2] - i.stride.commanded[2]).abs();
    (-error / 0.05).exp()
}

/// `exp(-sum_feet swing(phase) * |v_foot_xy - command_xy / swing_ratio| / 1 m/s)`, foot
/// velocity in the heading frame: a swinging foot carries the stride forward. Over one cycle
/// each foot travels `v T` while swinging for `swing_ratio T`, so it moves at
/// `v / swing_ratio`; stepping in place (command zero) asks for no horizontal foot motion.
/// This shapes the step towards the commanded direction, which the pelvis velocity term alone
/// rewards only once the whole gait has changed.
pub fn swing_foot_velocity(i: &RewardInput, c: &RewardConfig) -> f64 {
    let swing = swing_indicators(i.phase, c.swing_ratio);
    let (sin, cos) = i.state.heading.sin_cos();
    let target = [
        i.command.x_velocity / c.swing_ratio,
        i.command.y_velocity / c.swing_ratio,
    ];
    let cost: f64 = (0..2)
        .map(|f| {
            let [vx, vy, _] = i.foot_velocity_world[f];
            let forward = cos * vx + sin * vy;
            let left = -sin * vx + cos * vy;
            swing[f] * ((forward - target[0]).powi(2) + (left - target[1]).powi(2)).sqrt()
        })
        .sum();
    (-cost).exp()
}

/// `exp(-sum_feet stance(phase) * speed / 0.3 m/s)`: feet in stance stay put.
pub fn stance_foot_speed(i: &RewardInput, c: &RewardConfig) -> f64 {
    let swing = swing_indicators(i.phase, c.swing_ratio);
    let cost: f64 = (0..2)
        .map(|f| {
            let speed = i.foot_velocity_world[f].iter().map(|v| v * v).sum::<f64>();
            (1.0 - swing[f]) * speed.sqrt()
        })
        .sum();
    (-cost / 0.3).exp()
}

/// `exp(-sum_feet swing(phase) * force / 100 N)`: feet in swing carry no load.
pub fn swing_foot_force(i: &RewardInput, c: &RewardConfig) -> f64 {
    let swing = swing_indicators(i.phase, c.swing_ratio);
    let cost: f64 = (0..2).map(|f| swing[f] * i.state.foot_force[f]).sum();
    (-cost / 100.0).exp()
}

/// `exp(-tilt^2 / 0.15^2)`, tilt = rotation angle of the heading-free pelvis orientation.
pub fn orientation(i: &RewardInput) -> f64 {
    let w = i.state.pelvis_orientation_heading_frame[0].abs().min(1.0);
    let tilt = 2.0 * w.acos();
    (-tilt * tilt / 0.0225).exp()
}

/// `exp(-(height - target)^2 / 0.1^2)`.
pub fn pelvis_height(i: &RewardInput, c: &RewardConfig) -> f64 {
    let error = i.state.pelvis_height - c.target_height;
    (-error * error / 0.01).exp()
}

/// `exp(-|a_t - a_{t-1}| / 1 rad)`: no jerky setpoints (Euclidean norm over the 10 outputs).
pub fn action_smoothness(i: &RewardInput) -> f64 {
    let change: f64 = i
        .action
        .iter()
        .zip(i.previous_action)
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    (-change.sqrt()).exp()
}

/// `exp(-mean |tau| / 30 N m)`: economy.
pub fn torque(i: &RewardInput) -> f64 {
    let mean = i.state.motor_torques.iter().map(|t| t.abs()).sum::<f64>() / NUM_MOTORS as f64;
    (-mean / 30.0).exp()
}

/// Every term at once.
pub fn terms(i: &RewardInput, c: &RewardConfig) -> RewardTerms {
    RewardTerms {
        velocity_tracking: velocity_tracking(i),
        turn_rate_tracking: turn_rate_tracking(i),
        swing_foot_velocity: swing_foot_velocity(i, c),
        stance_foot_speed: stance_foot_speed(i, c),
        swing_foot_force: swing_foot_force(i, c),
        orientation: orientation(i),
        pelvis_height: pelvis_height(i, c),
        action_smoothness: action_smoothness(i),
        torque: torque(i),
        stride_velocity_tracking: stride_velocity_tracking(i),
        stride_turn_rate_tracking: stride_turn_rate_tracking(i),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swing_windows_alternate_between_feet() {
        let [l, r] = swing_indicators(0.2, 0.4);
        assert!(l > 0.99 && r < 0.01);
        let [l, r] = swing_indicators(0.7, 0.4);
        assert!(l < 0.01 && r > 0.99);
        let [l, r] = swing_indicators(0.47, 0.4);
        assert!(l < 0.01 && r < 0.01, "double support");
    }

    #[test]
    fn a_swinging_foot_is_asked_to_carry_the_stride_in_the_heading_frame() {
        use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
        let model = CassieModel::embedded().unwrap();
        let mut sim = CassieSim::new(&model, SimConfig::nominal()).unwrap();
        let mut state = sim.reset(0).unwrap().clone();
        state.heading = std::f64::consts::FRAC_PI_2;
        let c = RewardConfig::default();
        let command = VelocityCommand::new(0.8, 0.0, 0.0);
        let zero = [0.0; NUM_MOTORS];
        let input = |left_foot: [f64; 3]| RewardInput {
            state: &state,
            command: &command,
            phase: 0.2,
            foot_velocity_world: [left_foot, [0.0; 3]],
            action: &zero,
            previous_action: &zero,
            stride: StrideMeans::default(),
        };
        // Facing +y in the world: forward at 0.8 / 0.4 = 2 m/s is +y.
        let carried = swing_foot_velocity(&input([0.0, 2.0, 0.0]), &c);
        assert!(carried > 0.99, "{carried}");
        let planted = swing_foot_velocity(&input([0.0; 3]), &c);
        assert!((planted - (-2.0f64).exp()).abs() < 0.01, "{planted}");
        let sideways = swing_foot_velocity(&input([2.0, 0.0, 0.0]), &c);
        assert!(sideways < planted, "{sideways}");
    }

    #[test]
    fn default_weights_sum_to_one() {
        let c = RewardConfig::default();
        let ones = RewardTerms {
            velocity_tracking: 1.0,
            turn_rate_tracking: 1.0,
            swing_foot_velocity: 1.0,
            stance_foot_speed: 1.0,
            swing_foot_force: 1.0,
            orientation: 1.0,
            pelvis_height: 1.0,
            action_smoothness: 1.0,
            torque: 1.0,
            stride_velocity_tracking: 1.0,
            stride_turn_rate_tracking: 1.0,
        };
        assert!((ones.total(&c) - 1.0).abs() < 1e-12);
    }

    /// A side-step that sways by 0.3 m/s around its 0.25 m/s command earns the whole stride
    /// reward, a steady 0.1 m/s shortfall loses most of it; the per-tick term cannot tell the
    /// sway from a shortfall of 0.15 m/s.
    #[test]
    fn stride_terms_see_the_mean_not_the_sway() {
        use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
        let model = CassieModel::embedded().unwrap();
        let mut sim = CassieSim::new(&model, SimConfig::nominal()).unwrap();
        let mut state = sim.reset(0).unwrap().clone();
        let command = VelocityCommand::new(0.0, 0.25, 0.0);
        let zero = [0.0; NUM_MOTORS];
        let input = |state: &CassieState, measured_y: f64| {
            terms(
                &RewardInput {
                    state,
                    command: &command,
                    phase: 0.0,
                    foot_velocity_world: [[0.0; 3]; 2],
                    action: &zero,
                    previous_action: &zero,
                    stride: StrideMeans {
                        measured: [0.0, measured_y, 0.0],
                        commanded: [0.0, 0.25, 0.0],
                    },
                },
                &RewardConfig::default(),
            )
        };
        state.pelvis_linear_velocity_heading_frame = [0.0, 0.25 + 0.15, 0.0];
        let swaying = input(&state, 0.25);
        state.pelvis_linear_velocity_heading_frame = [0.0, 0.25 - 0.15, 0.0];
        let short = input(&state, 0.15);
        assert!((swaying.velocity_tracking - short.velocity_tracking).abs() < 1e-12);
        assert!((swaying.stride_velocity_tracking - 1.0).abs() < 1e-12);
        assert!((short.stride_velocity_tracking - (-1.0f64).exp()).abs() < 1e-9);
        assert!((swaying.stride_turn_rate_tracking - 1.0).abs() < 1e-12);
    }
}
