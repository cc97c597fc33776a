//! A model-based walking controller of Cassie: capture-point (divergent component of motion)
//! footstep placement on the linear inverted pendulum, swing-foot trajectories through the leg
//! kinematics of [`ilc_sim::kinematics`], and torso regulation through the stance hip. It
//! implements [`LocomotionPolicy`] with the same clock and the same PD setpoints as the GRU, so
//! it is the teacher the GRU policy is distilled from ([`crate::distill`]).
//!
//! It reads the true state (centre of mass, foot positions), not the sensors: a teacher may be
//! privileged; the student sees only the proprioceptive observation.
//!
//! Gait: the gait cycle of [`FootstepConfig::clock_period`] has two single-support halves, left
//! stance for phase in [0, 0.5), right stance after. The swing foot is placed where the
//! pendulum's divergent component at touchdown, minus the offset of a periodic gait at the
//! reference velocity, says it must be; the reference velocity follows the command with
//! bounded acceleration, and integrators remove the steady forward-velocity and turn-rate
//! errors.

use ilc_sim::CassieState;
use ilc_sim::constants::NUM_MOTORS;
use ilc_sim::kinematics::{
    HIP_ROLL_ORIGIN, LegAngles, STANDING_FOOT_JOINT, foot_axis_angle, knee_of_length, leg_angles,
};
use ilc_sim::math::{mat_t_vec, mat_vec, quat_from_yaw, quat_to_matrix, roll_pitch_of, yaw_of};
use serde::{Deserialize, Serialize};

use crate::command::CommandRamp;
use crate::{LocomotionPolicy, PolicyError, VelocityCommand};

const GRAVITY: f64 = 9.81;

/// Gains and gait figures of [`FootstepController`] (tuned on the nominal model; units in the
/// field docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FootstepConfig {
    /// Gait cycle (s): two steps.
    pub clock_period: f64,
    /// Control tick (s).
    pub control_dt: f64,
    /// Stance leg length (hip pitch to foot, m) the stance knee is set for.
    pub leg_length: f64,
    /// Swing-foot apex above the stance height (m).
    pub swing_height: f64,
    /// How far below the stance foot the swing foot aims at touchdown (m): the swing foot
    /// follows the ground, not a fixed leg length, so a sagging pelvis does not cut the step
    /// short.
    pub touchdown_depth: f64,
    /// Lateral distance between the feet of the periodic gait (m).
    pub step_width: f64,
    /// How the reference velocity follows the command: the commands the gait can follow
    /// (forward range, lateral speed, turn rate; a command beyond them is followed at the bound:
    /// running at 2 m/s sustains about 1.7 m/s before the torso pitches over, so the bound is
    /// 1.5 m/s) and the acceleration bounds.
    pub command_ramp: CommandRamp,
    /// Forward step-placement gain on the velocity error (s).
    pub forward_velocity_gain: f64,
    /// Lateral step-placement gain on the velocity error (s).
    pub lateral_velocity_gain: f64,
    /// Integral gain of the forward step offset (m of offset per m/s of error per s).
    pub forward_integral_gain: f64,
    /// Multiplier of the forward placement (compensates the swing leg's tracking lag).
    pub forward_placement_scale: f64,
    /// Scale of the commanded lateral displacement per step.
    pub lateral_step_scale: f64,
    /// Multiplier of the lateral placement (compensates the swing leg's tracking lag).
    pub lateral_placement_scale: f64,
    /// Swing hip yaw as a multiple of the heading change the turn rate asks for over half a step
    /// (`yaw = turn_gain * turn_rate * step_time / 2`).
    pub turn_gain: f64,
    /// Integral gain of the hip yaw on the turn-rate error (rad per rad/s per s).
    pub turn_integral_gain: f64,
    /// Bound of the forward step offset integrator (m) and of the yaw integrator (rad).
    pub integrator_limit: f64,
    /// Forward reach of the swing foot from its hip (m).
    pub max_forward_reach: f64,
    /// Outward reach (m) and inward reach (m) of the swing foot from its hip.
    pub lateral_reach: (f64, f64),
    /// Stance hip pitch: proportional (rad/rad) and rate (rad per rad/s) gains on torso pitch,
    /// and constant offset (rad).
    pub pitch_gains: (f64, f64, f64),
    /// Stance hip roll: proportional and rate gains on torso roll, and the outward offset that
    /// carries the unsupported side (rad).
    pub roll_gains: (f64, f64, f64),
    /// Stance knee: offset carrying the body weight (rad), gain on the pelvis height error
    /// (rad/m), gain on the vertical velocity (rad per m/s).
    pub knee_gains: (f64, f64, f64),
    /// Integral gain of the stance hip pitch on the torso pitch (1/s), bounded by
    /// `integrator_limit`: removes the steady lean a shifted centre of mass causes.
    pub pitch_integral_gain: f64,
    /// Integral gain of the stance knee on the pelvis height error (rad per m per s), bounded
    /// by `integrator_limit`: removes the sag a heavier body or weaker motors cause.
    pub height_integral_gain: f64,
    /// Pelvis height the stance knee holds (m).
    pub pelvis_height: f64,
    /// Extra knee flexion at mid-swing (rad, negative bends).
    pub swing_knee_flexion: f64,
}

impl Default for FootstepConfig {
    fn default() -> Self {
        Self {
            clock_period: 0.6,
            control_dt: 0.02,
            leg_length: 0.92,
            swing_height: 0.10,
            touchdown_depth: 0.0,
            step_width: 0.25,
            command_ramp: CommandRamp {
                limits: ((-1.0, 1.5), 0.35, 0.4),
                max_acceleration: [0.5, 0.5, 0.5],
            },
            forward_velocity_gain: 0.3,
            lateral_velocity_gain: 0.1,
            forward_integral_gain: 0.3,
            forward_placement_scale: 1.5,
            lateral_step_scale: 0.7,
            lateral_placement_scale: 1.3,
            turn_gain: 2.0,
            turn_integral_gain: 0.5,
            integrator_limit: 0.15,
            max_forward_reach: 0.55,
            lateral_reach: (0.35, 0.12),
            pitch_gains: (3.0, 0.3, -0.35),
            roll_gains: (3.0, 0.3, 0.5),
            knee_gains: (0.9, 3.0, 0.3),
            pitch_integral_gain: 0.0,
            height_integral_gain: 2.0,
            pelvis_height: 0.95,
            swing_knee_flexion: -0.3,
        }
    }
}

/// The footstep controller (see the module docs). Call [`LocomotionPolicy::act`] with the
/// **true** state once per control tick.
#[derive(Debug, Clone)]
pub struct FootstepController {
    config: FootstepConfig,
    neutral: [f64; NUM_MOTORS],
    reference: VelocityCommand,
    forward_offset: f64,
    yaw_offset: f64,
    pitch_offset: f64,
    height_offset: f64,
    stance: Option<usize>,
    liftoff: [[f64; 3]; 2],
}

impl FootstepController {
    /// A controller with `config`, around the standing pose `neutral` (motor order).
    pub fn new(config: FootstepConfig, neutral: [f64; NUM_MOTORS]) -> Self {
        Self {
            config,
            neutral,
            reference: VelocityCommand::STOP,
            forward_offset: 0.0,
            yaw_offset: 0.0,
            pitch_offset: 0.0,
            height_offset: 0.0,
            stance: None,
            liftoff: [[0.0; 3]; 2],
        }
    }

    /// Its configuration.
    pub fn config(&self) -> &FootstepConfig {
        &self.config
    }

    /// The reference velocity it walked on at the last [`LocomotionPolicy::act`] (the command
    /// after [`FootstepConfig::command_ramp`]).
    pub fn reference(&self) -> VelocityCommand {
        self.reference
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

impl LocomotionPolicy for FootstepController {
    fn reset(&mut self) {
        self.reference = VelocityCommand::STOP;
        self.forward_offset = 0.0;
        self.yaw_offset = 0.0;
        self.pitch_offset = 0.0;
        self.height_offset = 0.0;
        self.stance = None;
    }

    fn act(
        &mut self,
        state: &CassieState,
        phase: f64,
        command: &VelocityCommand,
    ) -> Result<[f64; NUM_MOTORS], PolicyError> {
        if !phase.is_finite()
            || ![command.x_velocity, command.y_velocity, command.turn_rate]
                .iter()
                .all(|v| v.is_finite())
        {
            return Err(PolicyError::NonFiniteInput { field: "command" });
        }
        let c = &self.config;
        let dt = c.control_dt;
        let step_time = 0.5 * c.clock_period;
        let stance = usize::from(phase >= 0.5);
        let swing = 1 - stance;
        let progress = (phase % 0.5) / 0.5;

        let pelvis = quat_to_matrix(state.pelvis_orientation);
        let (roll, pitch) = roll_pitch_of(state.pelvis_orientation);
        let heading = quat_to_matrix(quat_from_yaw(yaw_of(state.pelvis_orientation)));
        let to_heading = |v: [f64; 3]| mat_t_vec(&heading, v);
        let heading_to_pelvis = |v: [f64; 3]| mat_t_vec(&pelvis, mat_vec(&heading, v));
        let angular = state.pelvis_angular_velocity_body;
        let q = state.motor_positions;
        let hips = [0, 1].map(|s| {
            add(
                state.pelvis_position_world,
                mat_vec(&pelvis, HIP_ROLL_ORIGIN[s]),
            )
        });
        let feet = state.foot_position_world;
        if self.stance != Some(stance) {
            self.liftoff[swing] = to_heading(sub(feet[swing], hips[swing]));
            self.stance = Some(stance);
        }

        c.command_ramp.advance(&mut self.reference, command, dt);
        let VelocityCommand {
            x_velocity: vx_ref,
            y_velocity: vy_ref,
            turn_rate: turn_ref,
        } = self.reference;

        // Pendulum over the stance foot, heading frame.
        let com = to_heading(sub(state.center_of_mass_world, feet[stance]));
        let velocity = to_heading(state.pelvis_linear_velocity_world);
        let omega = (GRAVITY / com[2].max(0.5)).sqrt();
        let growth = (omega * step_time).exp();
        let remaining = step_time * (1.0 - progress);
        let (cosh, sinh) = ((omega * remaining).cosh(), (omega * remaining).sinh());
        let divergent_end =
            [0, 1].map(|k| (com[k] + velocity[k] / omega) * (omega * remaining).exp());
        let com_end = [0, 1].map(|k| com[k] * cosh + velocity[k] / omega * sinh);
        // Offsets (divergent component minus foot) of the periodic gait at the reference.
        let forward_offset = vx_ref * step_time / (growth - 1.0);
        let outward = if swing == 0 { 1.0 } else { -1.0 };
        let lateral_step = c.lateral_step_scale * vy_ref * step_time;
        let to_next = outward * c.step_width + lateral_step;
        let after = -outward * c.step_width + lateral_step;
        let current = (to_next * growth + after) / (growth * growth - 1.0);
        let lateral_offset = current * growth - to_next;
        let next_foot = [
            divergent_end[0] - forward_offset,
            divergent_end[1] - lateral_offset,
        ];
        let hip = to_heading(sub(hips[swing], feet[stance]));
        let hip_end = [0, 1].map(|k| hip[k] + com_end[k] - com[k]);

        self.forward_offset = (self.forward_offset
            + c.forward_integral_gain * dt * (velocity[0] - vx_ref))
            .clamp(-c.integrator_limit, c.integrator_limit);
        let reach_x = ((next_foot[0] - hip_end[0]
            + c.forward_velocity_gain * (velocity[0] - vx_ref)
            + self.forward_offset)
            * c.forward_placement_scale)
            .clamp(-c.max_forward_reach, c.max_forward_reach);
        let (out_reach, in_reach) = c.lateral_reach;
        let lateral = (next_foot[1] - hip_end[1]
            + c.lateral_velocity_gain * (velocity[1] - vy_ref))
            * c.lateral_placement_scale;
        let reach_y = if swing == 0 {
            lateral.clamp(-in_reach, out_reach)
        } else {
            lateral.clamp(-out_reach, in_reach)
        };

        // Swing foot: from where it lifted off to the target, with a sine-shaped lift.
        let blend = 0.5 - 0.5 * (std::f64::consts::PI * (progress * 1.25).min(1.0)).cos();
        let start = self.liftoff[swing];
        let swing_foot = [
            start[0] + (reach_x - start[0]) * blend,
            start[1] + (reach_y - start[1]) * blend,
            feet[stance][2] - hips[swing][2] - c.touchdown_depth
                + c.swing_height * (std::f64::consts::PI * progress).sin(),
        ];
        self.yaw_offset = (self.yaw_offset + c.turn_integral_gain * dt * (turn_ref - angular[2]))
            .clamp(-c.integrator_limit, c.integrator_limit);
        let yaw = (c.turn_gain * turn_ref * step_time / 2.0 + self.yaw_offset).clamp(-0.35, 0.35);
        let LegAngles {
            roll: swing_roll,
            pitch: swing_pitch,
            knee: swing_knee,
            ..
        } = leg_angles(swing, heading_to_pelvis(swing_foot), yaw);

        let flat_foot_axis =
            foot_axis_angle(self.neutral[2], self.neutral[3], STANDING_FOOT_JOINT) + pitch;
        let mut setpoints = self.neutral;
        let o = swing * 5;
        setpoints[o] = swing_roll;
        setpoints[o + 1] = yaw;
        setpoints[o + 2] = swing_pitch;
        setpoints[o + 3] =
            swing_knee + c.swing_knee_flexion * (std::f64::consts::PI * progress).sin();
        setpoints[o + 4] = STANDING_FOOT_JOINT + flat_foot_axis
            - foot_axis_angle(swing_pitch, swing_knee, STANDING_FOOT_JOINT);

        let o = stance * 5;
        let (kp_pitch, kd_pitch, pitch_offset) = c.pitch_gains;
        let (kp_roll, kd_roll, roll_offset) = c.roll_gains;
        let (knee_offset, kp_height, kd_height) = c.knee_gains;
        let carry = if stance == 0 {
            roll_offset
        } else {
            -roll_offset
        };
        setpoints[o] = q[o] + kp_roll * roll + kd_roll * angular[0] + carry;
        setpoints[o + 1] = -yaw;
        self.pitch_offset = (self.pitch_offset + c.pitch_integral_gain * dt * pitch)
            .clamp(-c.integrator_limit, c.integrator_limit);
        setpoints[o + 2] =
            q[o + 2] - kp_pitch * pitch - kd_pitch * angular[1] + pitch_offset - self.pitch_offset;
        let height_error = c.pelvis_height - state.pelvis_height;
        self.height_offset = (self.height_offset + c.height_integral_gain * dt * height_error)
            .clamp(-c.integrator_limit, c.integrator_limit);
        setpoints[o + 3] = knee_of_length(c.leg_length)
            + knee_offset
            + self.height_offset
            + kp_height * height_error
            - kd_height * state.pelvis_linear_velocity_world[2];
        setpoints[o + 4] = STANDING_FOOT_JOINT + flat_foot_axis
            - foot_axis_angle(q[o + 2], q[o + 3], STANDING_FOOT_JOINT);
        Ok(setpoints)
    }

    fn clock_period(&self) -> f64 {
        self.config.clock_period
    }

    fn reads_true_state(&self) -> bool {
        true
    }
}
