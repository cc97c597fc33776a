//! Typed configuration of the simulator: rates, PD gains, fall detection, randomised starts and
//! dynamics randomisation. Every field has a documented default with its source.

use serde::{Deserialize, Serialize};

use crate::constants::NUM_MOTORS;

/// Everything a [`crate::CassieSim`] needs besides the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Physics (PD) rate in Hz. Default 2000 (the paper: PD at 2 kHz, MuJoCo timestep 0.5 ms).
    pub physics_rate_hz: f64,
    /// Control (policy) rate in Hz. Default 50 (the paper). Must divide `physics_rate_hz`.
    pub control_rate_hz: f64,
    /// PD gains at the joint (output) side.
    pub pd: PdGains,
    /// When the episode counts as a fall.
    pub fall: FallConfig,
    /// Contact flag and footstep (touchdown) detection.
    pub contact: ContactConfig,
    /// Perturbation of the standing pose at reset.
    pub start: StartConfig,
    /// Dynamics randomisation drawn at every reset; `None` keeps the nominal model.
    pub randomization: Option<DynamicsRandomization>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            physics_rate_hz: 2000.0,
            control_rate_hz: 50.0,
            pd: PdGains::default(),
            fall: FallConfig::default(),
            contact: ContactConfig::default(),
            start: StartConfig::default(),
            randomization: Some(DynamicsRandomization::default()),
        }
    }
}

impl SimConfig {
    /// The nominal model from the standing pose with no randomisation or noise: for tests and
    /// reproducing one exact trajectory.
    pub fn nominal() -> Self {
        Self {
            start: StartConfig::none(),
            randomization: None,
            ..Self::default()
        }
    }

    /// Physics steps per control tick (`physics_rate_hz / control_rate_hz`).
    ///
    /// # Errors
    /// [`crate::SimError::InvalidConfig`] when the rates are not positive or do not divide.
    pub fn substeps(&self) -> Result<usize, crate::SimError> {
        let ratio = self.physics_rate_hz / self.control_rate_hz;
        let rounded = ratio.round();
        if !(self.physics_rate_hz > 0.0 && self.control_rate_hz > 0.0)
            || rounded < 1.0
            || (ratio - rounded).abs() > 1e-9
        {
            return Err(crate::SimError::InvalidConfig(format!(
                "physics rate {} Hz must be a positive multiple of the control rate {} Hz",
                self.physics_rate_hz, self.control_rate_hz
            )));
        }
        Ok(rounded as usize)
    }
}

/// PD gains of the 10 motors in [`crate::constants::MOTOR_JOINTS`] order, at the joint side:
/// `tau = kp (q_target - q) - kd qdot` in N m.
///
/// Defaults: the gains of the Cassie RL literature (Xie et al. 2019, "Iterative reinforcement
/// learning based design of dynamic locomotion skills for Cassie"; Siekmann et al. 2021,
/// "Sim-to-real learning of all common bipedal gaits via periodic reward composition"):
/// kp = 100, 100, 88, 96, 50 and kd = 10, 10, 8, 9.6, 5 per leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    /// Proportional gains, N m / rad.
    pub kp: [f64; NUM_MOTORS],
    /// Derivative gains, N m s / rad.
    pub kd: [f64; NUM_MOTORS],
}

impl Default for PdGains {
    fn default() -> Self {
        let kp_leg = [100.0, 100.0, 88.0, 96.0, 50.0];
        let kd_leg = [10.0, 10.0, 8.0, 9.6, 5.0];
        let mut kp = [0.0; NUM_MOTORS];
        let mut kd = [0.0; NUM_MOTORS];
        for leg in 0..2 {
            kp[leg * 5..leg * 5 + 5].copy_from_slice(&kp_leg);
            kd[leg * 5..leg * 5 + 5].copy_from_slice(&kd_leg);
        }
        Self { kp, kd }
    }
}

/// Fall detection, checked at the end of every control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FallConfig {
    /// The pelvis below this height (m) is a fall. Default 0.55 m: standing is about 1.0 m, a
    /// deep crouching gait about 0.75 m.
    pub min_pelvis_height: f64,
    /// Tilt of the pelvis z-axis from vertical above this (rad) is a fall. Default 0.8 rad (46°).
    pub max_tilt: f64,
    /// Whether contact of any geom but a foot with the ground is a fall. Default true.
    pub non_foot_contact: bool,
}

impl Default for FallConfig {
    fn default() -> Self {
        Self {
            min_pelvis_height: 0.55,
            max_tilt: 0.8,
            non_foot_contact: true,
        }
    }
}

/// How foot contact and footsteps are read from the contacts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// A foot is in contact when its normal force exceeds this (N). Default 20 N (6% of body weight).
    pub force_threshold: f64,
    /// A touchdown (footstep) counts only after the foot was in the air for at least this long (s).
    /// Default 0.06 s (3 ticks), so contact chatter is not counted as steps.
    pub min_swing_time: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            force_threshold: 20.0,
            min_swing_time: 0.06,
        }
    }
}

/// Randomised start: the standing keyframe with uniform perturbations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartConfig {
    /// Uniform perturbation half-width of each motor joint angle (rad). Default 0.05.
    pub joint_noise: f64,
    /// Uniform half-width of each motor joint velocity (rad/s). Default 0.2.
    pub joint_velocity_noise: f64,
    /// Uniform half-width of the pelvis linear velocity, per axis (m/s). Default 0.1.
    pub pelvis_velocity_noise: f64,
    /// Whether the initial heading is drawn uniformly in [-pi, pi). Default true.
    pub random_heading: bool,
}

impl Default for StartConfig {
    fn default() -> Self {
        Self {
            joint_noise: 0.05,
            joint_velocity_noise: 0.2,
            pelvis_velocity_noise: 0.1,
            random_heading: true,
        }
    }
}

impl StartConfig {
    /// The exact standing keyframe, heading 0.
    pub fn none() -> Self {
        Self {
            joint_noise: 0.0,
            joint_velocity_noise: 0.0,
            pelvis_velocity_noise: 0.0,
            random_heading: false,
        }
    }
}

/// Dynamics randomisation, redrawn at every reset from the episode seed. Scales are uniform in
/// `[1 - x, 1 + x]`, offsets uniform in `[-x, x]`.
///
/// The defaults are of the size used in Cassie sim-to-real work (Xie et al. 2020, "Learning
/// locomotion skills for Cassie: iterative design and sim-to-real", CoRL 2019; Siekmann et al.
/// 2021, RSS, "Blind bipedal stair traversal via sim-to-real reinforcement learning"), which
/// randomise link masses, centres of mass, joint damping, ground friction and sensor noise;
/// here kept moderate so that a policy trained on two CPU cores can cover them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamicsRandomization {
    /// Relative half-range of every link mass. Default 0.1 (±10%).
    pub mass_scale: f64,
    /// Half-range of every centre-of-mass offset, per axis (m). Default 0.01.
    pub com_offset: f64,
    /// Relative half-range of every joint damping. Default 0.3 (±30%).
    pub damping_scale: f64,
    /// Range of the ground friction coefficient. Default [0.6, 1.2].
    pub friction_range: [f64; 2],
    /// Relative half-range of each motor's torque constant. Default 0.1 (±10%).
    pub motor_strength_scale: f64,
    /// Standard deviation of joint encoder noise (rad). Default 0.002.
    pub encoder_noise: f64,
    /// Standard deviation of joint velocity noise (rad/s). Default 0.02.
    pub joint_velocity_noise: f64,
    /// Standard deviation of IMU orientation noise, per axis (rad). Default 0.01.
    pub orientation_noise: f64,
    /// Standard deviation of gyro noise (rad/s). Default 0.02.
    pub gyro_noise: f64,
}

impl Default for DynamicsRandomization {
    fn default() -> Self {
        Self {
            mass_scale: 0.1,
            com_offset: 0.01,
            damping_scale: 0.3,
            friction_range: [0.6, 1.2],
            motor_strength_scale: 0.1,
            encoder_noise: 0.002,
            joint_velocity_noise: 0.02,
            orientation_noise: 0.01,
            gyro_noise: 0.02,
        }
    }
}
