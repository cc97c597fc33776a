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
