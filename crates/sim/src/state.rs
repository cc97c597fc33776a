//! The robot state after a control tick, as named fields with units.

use serde::{Deserialize, Serialize};

use crate::constants::{NUM_MOTORS, NUM_PASSIVE};

/// Why an episode ended in a fall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum FallReason {
    /// Pelvis height (m) below the configured minimum.
    PelvisTooLow { height: f64 },
    /// Pelvis tilt from vertical (rad) above the configured maximum.
    Tilted { tilt: f64 },
    /// A geom other than a foot touched the ground; `geom` is its MuJoCo id.
    NonFootContact { geom: usize },
}

impl std::fmt::Display for FallReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::PelvisTooLow { height } => write!(f, "pelvis height {height:.3} m too low"),
            Self::Tilted { tilt } => write!(f, "pelvis tilted {tilt:.3} rad"),
            Self::NonFootContact { geom } => {
                write!(f, "geom {geom} (not a foot) touched the ground")
            }
        }
    }
}

/// Cassie's state at the end of a control tick.
///
/// Observable on the real robot (encoders and IMU): `motor_*`, `passive_*`,
/// `pelvis_orientation*`, `pelvis_angular_velocity_body` and, through a state estimator,
/// `pelvis_linear_velocity_*` (Cassie's onboard EKF fuses IMU and leg kinematics; the velocity
/// is an estimate there). Simulation-only (for rewards and evaluation): `pelvis_position_world`,
/// `foot_force`, `foot_position_world` and exact contacts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CassieState {
    /// Simulated time since reset (s).
    pub time: f64,
    /// Control ticks since reset.
    pub tick: u64,
    /// Pelvis orientation in the world frame, quaternion `[w, x, y, z]`.
    pub pelvis_orientation: [f64; 4],
    /// Pelvis orientation with the heading (yaw) removed, `[w, x, y, z]`.
    pub pelvis_orientation_heading_frame: [f64; 4],
    /// Pelvis angular velocity in the pelvis (body) frame (rad/s).
    pub pelvis_angular_velocity_body: [f64; 3],
    /// Pelvis linear velocity in the world frame (m/s).
    pub pelvis_linear_velocity_world: [f64; 3],
    /// Pelvis linear velocity in the heading frame (yaw removed): x forward, y left (m/s).
    pub pelvis_linear_velocity_heading_frame: [f64; 3],
    /// Pelvis position in the world frame (m).
    pub pelvis_position_world: [f64; 3],
    /// Pelvis height above the ground (m).
    pub pelvis_height: f64,
    /// Heading: yaw of the pelvis x-axis (rad, in (-pi, pi]).
    pub heading: f64,
    /// Motor joint positions (rad), [`crate::constants::MOTOR_JOINTS`] order.
    pub motor_positions: [f64; NUM_MOTORS],
    /// Motor joint velocities (rad/s).
    pub motor_velocities: [f64; NUM_MOTORS],
    /// Passive joint positions (rad): left shin, left tarsus, right shin, right tarsus.
    pub passive_positions: [f64; NUM_PASSIVE],
    /// Passive joint velocities (rad/s).
    pub passive_velocities: [f64; NUM_PASSIVE],
    /// Whether each foot (left, right) is in contact with the ground.
    pub foot_contact: [bool; 2],
    /// Normal force of the ground on each foot (N).
    pub foot_force: [f64; 2],
    /// Centre of each foot's collision capsule in the world frame (m), left then right.
    pub foot_position_world: [[f64; 3]; 2],
    /// Centre of mass of the whole robot, world frame (m).
    pub center_of_mass_world: [f64; 3],
    /// Whether each foot touched down during this tick (a footstep event).
    pub touchdown: [bool; 2],
    /// Footsteps (touchdowns of either foot) since the last [`crate::CassieSim::mark_footsteps`].
    pub footsteps_since_mark: u32,
    /// Joint torques applied during the last physics step (N m), motor order.
    pub motor_torques: [f64; NUM_MOTORS],
    /// Set once the robot has fallen.
    pub fall: Option<FallReason>,
}

impl CassieState {
    /// Whether the robot has fallen.
    pub fn fallen(&self) -> bool {
        self.fall.is_some()
    }

    /// Turn rate about the world z-axis (rad/s), from the body angular velocity.
    pub fn yaw_rate(&self) -> f64 {
        let [w, x, y, z] = self.pelvis_orientation;
        // Third row of the body-to-world rotation matrix.
        let r20 = 2.0 * (x * z - w * y);
        let r21 = 2.0 * (y * z + w * x);
        let r22 = 1.0 - 2.0 * (x * x + y * y);
        let [ox, oy, oz] = self.pelvis_angular_velocity_body;
        r20 * ox + r21 * oy + r22 * oz
    }
}
