//! Leg odometry: the pelvis linear velocity estimated from what a deployed Cassie measures
//! (motor and spring encoders and their velocities, the IMU's orientation and gyro, and which
//! foot bears weight), so that a policy observing the pelvis velocity can be run without the
//! simulator's true value.
//!
//! A foot in stance is assumed not to slide. With `p` the stance foot's position relative to
//! the pelvis (pelvis frame, by forward kinematics of the measured joint angles through the
//! model's chain, springs included: [`ilc_sim::encoder_kinematics`]) and `w` the gyro's angular
//! velocity, the pelvis moves at `v = -(w x p + dp/dt)` in its own frame; `dp/dt` is the central
//! difference of the kinematics along the measured joint velocities. The foot used is the one
//! longest in stance, once it has borne weight for more than one tick (a foot that lands this
//! tick is still bouncing); stance is a measured foot force above a tenth of the robot's weight
//! (Cassie infers it from its heel-spring deflection; here the force stands in for it). With no
//! such foot (a running flight phase, the tick of a landing) the last estimate is held. The
//! IMU's orientation turns the result into the heading frame. No filter: the estimate is of the
//! same tick, as the true value is.

use std::sync::{Arc, Mutex};

use ilc_sim::constants::{NUM_MOTORS, NUM_PASSIVE};
use ilc_sim::encoder_kinematics::EncoderKinematics;
use ilc_sim::math::{mat_vec, quat_to_matrix};
use ilc_sim::{CassieModel, CassieState};

use crate::{LocomotionPolicy, PolicyError, VelocityCommand};

/// Measured force (N) above which a foot counts as in stance: a tenth of the robot's weight.
const STANCE_FORCE: f64 = 0.1 * 33.3 * 9.81;

/// Step (s) of the central difference along the joint velocities.
const DIFFERENCE_STEP: f64 = 1e-3;

/// The leg-odometry estimator of the pelvis velocity (see the module docs).
pub struct LegOdometry {
    kinematics: EncoderKinematics,
    /// Consecutive ticks each foot has been in stance, this one included.
    stance_ticks: [u32; 2],
    last: [f64; 3],
}

impl LegOdometry {
    /// An estimator for robots of `model`.
    pub fn new(model: &CassieModel) -> Self {
        Self {
            kinematics: EncoderKinematics::new(model),
            stance_ticks: [0; 2],
            last: [0.0; 3],
        }
    }

    /// Forgets the held estimate (a new episode).
    pub fn reset(&mut self) {
        self.stance_ticks = [0; 2];
        self.last = [0.0; 3];
    }

    /// The feet (pelvis frame, m) with every joint moved `seconds` along its measured velocity.
    fn feet_after(&mut self, state: &CassieState, seconds: f64) -> [[f64; 3]; 2] {
        let motors: [f64; NUM_MOTORS] =
            std::array::from_fn(|i| state.motor_positions[i] + seconds * state.motor_velocities[i]);
        let passive: [f64; NUM_PASSIVE] = std::array::from_fn(|i| {
            state.passive_positions[i] + seconds * state.passive_velocities[i]
        });
        self.kinematics.feet_in_pelvis_frame(&motors, &passive)
    }

    /// The pelvis linear velocity (m/s) in the heading frame, from the measured `state`.
    pub fn estimate(&mut self, state: &CassieState) -> [f64; 3] {
        for (ticks, force) in self.stance_ticks.iter_mut().zip(state.foot_force) {
            *ticks = if force > STANCE_FORCE { *ticks + 1 } else { 0 };
        }
        // The foot longest in stance, once it has been down for a tick: a foot landing this tick
        // is still bouncing off the ground.
        let side = if self.stance_ticks[0] >= self.stance_ticks[1] {
            0
        } else {
            1
        };
        if self.stance_ticks[side] < 2 {
            return self.last;
        }
        let p = self.feet_after(state, 0.0)[side];
        let ahead = self.feet_after(state, DIFFERENCE_STEP)[side];
        let behind = self.feet_after(state, -DIFFERENCE_STEP)[side];
        let w = state.pelvis_angular_velocity_body;
        let w_cross_p = [
            w[1] * p[2] - w[2] * p[1],
            w[2] * p[0] - w[0] * p[2],
            w[0] * p[1] - w[1] * p[0],
        ];
        let body: [f64; 3] = std::array::from_fn(|k| {
            let foot_rate = (ahead[k] - behind[k]) / (2.0 * DIFFERENCE_STEP);
            -(w_cross_p[k] + foot_rate)
        });
        let rotation = quat_to_matrix(state.pelvis_orientation_heading_frame);
        self.last = mat_vec(&rotation, body);
        self.last
    }
}

/// What the odometry's estimates were off by, over every tick of an evaluation (the measured
/// state's pelvis velocity is the simulator's true one: Cassie's sensors do not measure it).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct OdometryError {
    /// Ticks estimated.
    pub ticks: u64,
    /// Root-mean-square error of the x, y and z velocity (m/s).
    pub rms: [f64; 3],
    /// Mean error (estimate minus true) of the x, y and z velocity (m/s): the bias.
    pub mean: [f64; 3],
}

/// Running sums behind an [`OdometryError`], shared by the evaluation threads.
#[derive(Debug, Default)]
pub struct OdometryErrorSums {
    sums: Mutex<([f64; 3], [f64; 3], u64)>,
}

impl OdometryErrorSums {
    fn add(&self, estimate: [f64; 3], truth: [f64; 3]) {
        if let Ok(mut sums) = self.sums.lock() {
            for k in 0..3 {
                let error = estimate[k] - truth[k];
                sums.0[k] += error;
                sums.1[k] += error * error;
            }
            sums.2 += 1;
        }
    }

    /// The error so far.
    pub fn error(&self) -> OdometryError {
        let Ok(sums) = self.sums.lock() else {
            return OdometryError::default();
        };
        let n = sums.2.max(1) as f64;
        OdometryError {
            ticks: sums.2,
            rms: sums.1.map(|s| (s / n).sqrt()),
            mean: sums.0.map(|s| s / n),
        }
    }
}

/// A policy that observes the pelvis velocity through [`LegOdometry`] instead of the measured
/// state's true value: everything else it observes is unchanged.
pub struct WithLegOdometry {
    inner: Box<dyn LocomotionPolicy>,
    odometry: LegOdometry,
    errors: Arc<OdometryErrorSums>,
    observed: Option<CassieState>,
}

impl WithLegOdometry {
    /// Wraps `inner`, adding each tick's estimation error to `errors`.
    pub fn new(
        inner: Box<dyn LocomotionPolicy>,
        model: &CassieModel,
        errors: Arc<OdometryErrorSums>,
    ) -> Self {
        Self {
            inner,
            odometry: LegOdometry::new(model),
            errors,
            observed: None,
        }
    }
}

impl LocomotionPolicy for WithLegOdometry {
    fn reset(&mut self) {
        self.inner.reset();
        self.odometry.reset();
    }

    fn act(
        &mut self,
        state: &CassieState,
        phase: f64,
        command: &VelocityCommand,
    ) -> Result<[f64; NUM_MOTORS], PolicyError> {
        let estimate = self.odometry.estimate(state);
        self.errors
            .add(estimate, state.pelvis_linear_velocity_heading_frame);
        let observed = self.observed.get_or_insert_with(|| state.clone());
        observed.clone_from(state);
        observed.pelvis_linear_velocity_heading_frame = estimate;
        self.inner.act(observed, phase, command)
    }

    fn clock_period(&self) -> f64 {
        self.inner.clock_period()
    }
}
