//! The velocity command the policy tracks.

use serde::{Deserialize, Serialize};

/// Target velocities in the heading frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VelocityCommand {
    /// Forward velocity (m/s).
    pub x_velocity: f64,
    /// Leftward velocity (m/s).
    pub y_velocity: f64,
    /// Turn rate, counter-clockwise seen from above (rad/s).
    pub turn_rate: f64,
}

impl VelocityCommand {
    /// A command from its three parts.
    pub const fn new(x_velocity: f64, y_velocity: f64, turn_rate: f64) -> Self {
        Self {
            x_velocity,
            y_velocity,
            turn_rate,
        }
    }

    /// Stepping in place: all zero.
    pub const STOP: Self = Self::new(0.0, 0.0, 0.0);
}

/// The 8 primitive behaviors' commands, by primitive id (the behavior issue's ids).
pub const PRIMITIVES: [(&str, VelocityCommand); 8] = [
    ("stop", VelocityCommand::new(0.0, 0.0, 0.0)),
    ("walk_forward", VelocityCommand::new(0.8, 0.0, 0.0)),
    ("walk_backward", VelocityCommand::new(-0.8, 0.0, 0.0)),
    ("step_left", VelocityCommand::new(0.0, 0.25, 0.0)),
    ("step_right", VelocityCommand::new(0.0, -0.25, 0.0)),
    ("turn_left", VelocityCommand::new(0.0, 0.0, 0.2)),
    ("turn_right", VelocityCommand::new(0.0, 0.0, -0.2)),
    ("run_forward", VelocityCommand::new(2.0, 0.0, 0.0)),
];

/// How a policy's reference velocity follows its command: the command is clamped to what the
/// gait sustains, then approached at bounded acceleration, one control tick at a time. The
/// footstep teacher walks on this reference, and a GRU distilled from it receives the same
/// reference as its command input, so student and teacher see one signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandRamp {
    /// Forward velocity range (m/s), lateral speed bound (m/s), turn-rate bound (rad/s).
    pub limits: ((f64, f64), f64, f64),
    /// Acceleration bounds: x, y (m/s²), turn (rad/s²).
    pub max_acceleration: [f64; 3],
}

impl CommandRamp {
    /// Moves `reference` one tick of `dt` seconds towards `command` (clamped to the limits).
    pub fn advance(&self, reference: &mut VelocityCommand, command: &VelocityCommand, dt: f64) {
        let ((x_min, x_max), y_limit, turn_limit) = self.limits;
        let targets = [
            command.x_velocity.clamp(x_min, x_max),
            command.y_velocity.clamp(-y_limit, y_limit),
            command.turn_rate.clamp(-turn_limit, turn_limit),
        ];
        let values = [
            &mut reference.x_velocity,
            &mut reference.y_velocity,
            &mut reference.turn_rate,
        ];
        for ((value, target), acceleration) in
            values.into_iter().zip(targets).zip(self.max_acceleration)
        {
            let bound = acceleration * dt;
            *value += (target - *value).clamp(-bound, bound);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_clamps_then_limits_the_rate() {
        let ramp = CommandRamp {
            limits: ((-1.0, 1.5), 0.35, 0.4),
            max_acceleration: [0.5, 0.5, 0.5],
        };
        let command = VelocityCommand::new(2.0, 0.5, -1.0);
        let mut reference = VelocityCommand::STOP;
        ramp.advance(&mut reference, &command, 0.02);
        for (got, want) in [
            (reference.x_velocity, 0.01),
            (reference.y_velocity, 0.01),
            (reference.turn_rate, -0.01),
        ] {
            assert!((got - want).abs() < 1e-12, "{reference:?}");
        }
        for _ in 0..1000 {
            ramp.advance(&mut reference, &command, 0.02);
        }
        assert_eq!(reference, VelocityCommand::new(1.5, 0.35, -0.4));
    }
}
