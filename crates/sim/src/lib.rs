//! MuJoCo simulation of the Cassie biped with the paper's control loop: a controller sets 10 PD
//! setpoints once per control tick (50 Hz), and the PD law `tau = kp (q_target - q) - kd qdot`
//! runs at every physics step (2 kHz), torques clipped to the motor limits.
//!
//! - [`CassieModel`]: the compiled MJCF (embedded `assets/cassie/cassie.xml`, or a file) with
//!   every id resolved once. It is `Sync`: build it once and share it between threads.
//! - [`CassieSim`]: one simulation (one per thread), implementing the narrow [`RobotSim`] trait.
//!   It owns a copy of the compiled model because dynamics randomisation writes per-episode
//!   masses, centres of mass, damping, friction and motor strength into it.
//! - [`kinematics`]: closed-form leg kinematics for model-based controllers;
//!   [`encoder_kinematics`]: the feet from measured joint angles through the model's own chain.
//!
//! Guarantees: same model, same config, same seed and same setpoints give bit-identical states;
//! a NaN or a MuJoCo instability warning becomes [`SimError::Unstable`], never garbage.

pub mod config;
pub mod constants;
pub mod encoder_kinematics;
mod error;
pub mod kinematics;
pub mod math;
pub mod parallel;
mod state;

use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub use config::{
    ContactConfig, DynamicsRandomization, FallConfig, PdGains, SimConfig, StartConfig,
};
use constants::{
    FLOOR_GEOM, FOOT_GEOMS, MOTOR_JOINTS, NUM_MOTORS, NUM_PASSIVE, PASSIVE_JOINTS, PELVIS_JOINT,
    STAND_KEYFRAME,
};
pub use error::SimError;
pub use state::{CassieState, FallReason};

/// The Cassie MJCF shipped with the project, embedded so it works from any directory.
pub const CASSIE_MJCF: &str = include_str!("../../../assets/cassie/cassie.xml");

/// What a controller needs from a robot simulation.
pub trait RobotSim {
    /// Starts a new episode from `seed` (randomised start and dynamics as configured).
    ///
    /// # Errors
    /// [`SimError::Unstable`] if the initial state is not finite.
    fn reset(&mut self, seed: u64) -> Result<&CassieState, SimError>;
    /// Holds the 10 PD setpoints (rad, motor order) for one control tick and returns the state.
    ///
    /// # Errors
    /// [`SimError::NonFiniteTarget`], [`SimError::Unstable`], or [`SimError::Fallen`] when
    /// stepped after a fall.
    fn step(&mut self, pd_targets: &[f64; NUM_MOTORS]) -> Result<&CassieState, SimError>;
    /// The true state after the last reset or tick.
    fn state(&self) -> &CassieState;
    /// The state as the robot's sensors report it (encoder and IMU noise added when the
    /// dynamics randomisation asks for it; otherwise equal to [`RobotSim::state`]).
    fn measured_state(&self) -> &CassieState;
    /// Duration of one control tick (s).
    fn control_dt(&self) -> f64;
}

/// Resolved MuJoCo addresses of everything the simulator reads or writes.
#[derive(Debug, Clone)]
struct CassieIds {
    motor_qpos: [usize; NUM_MOTORS],
    motor_dof: [usize; NUM_MOTORS],
    motor_actuator: [usize; NUM_MOTORS],
    passive_qpos: [usize; NUM_PASSIVE],
    passive_dof: [usize; NUM_PASSIVE],
    pelvis_qpos: usize,
    pelvis_dof: usize,
    pelvis_body: usize,
    floor_geom: usize,
    foot_geoms: [usize; 2],
    stand_key: usize,
}

/// The compiled Cassie model with resolved ids and its nominal dynamics parameters.
pub struct CassieModel {
    model: MjModel,
    ids: CassieIds,
}

// SAFETY: the model is never mutated after construction; `CassieSim` works on its own copy.
unsafe impl Sync for CassieModel {}
// SAFETY: `MjModel` owns its memory; moving it between threads is sound.
unsafe impl Send for CassieModel {}

fn id_of(
    model: &MjModel,
    kind: MjtObjBase,
    kind_name: &'static str,
    name: &str,
) -> Result<usize, SimError> {
    model
        .name_to_id(kind, name)
        .ok_or_else(|| SimError::MissingName {
            kind: kind_name,
            name: name.to_string(),
        })
}

impl CassieModel {
    /// Compiles the embedded `assets/cassie/cassie.xml`.
    ///
    /// # Errors
    /// [`SimError::ModelLoad`] with MuJoCo's message (should not happen for the shipped model).
    pub fn embedded() -> Result<Self, SimError> {
        Self::from_xml_string(CASSIE_MJCF)
    }

    /// Compiles an MJCF file that uses the names in [`constants`].
    ///
    /// # Errors
    /// [`SimError::ModelFile`], [`SimError::ModelLoad`] or [`SimError::MissingName`].
    pub fn from_file(path: &std::path::Path) -> Result<Self, SimError> {
        let xml = std::fs::read_to_string(path).map_err(|source| SimError::ModelFile {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_xml_string(&xml)
    }

    /// Compiles MJCF text that uses the names in [`constants`].
    ///
    /// # Errors
    /// [`SimError::ModelLoad`] with MuJoCo's message, or [`SimError::MissingName`].
    pub fn from_xml_string(xml: &str) -> Result<Self, SimError> {
        let model = MjModel::from_xml_string(xml).map_err(|e| SimError::ModelLoad {
            message: e.to_string(),
        })?;
        let joint = |name: &str| id_of(&model, MjtObjBase::mjOBJ_JOINT, "joint", name);
        let mut motor_qpos = [0; NUM_MOTORS];
        let mut motor_dof = [0; NUM_MOTORS];
        let mut motor_actuator = [0; NUM_MOTORS];
        for (i, name) in MOTOR_JOINTS.iter().enumerate() {
            let j = joint(name)?;
            motor_qpos[i] = model.jnt_qposadr()[j] as usize;
            motor_dof[i] = model.jnt_dofadr()[j] as usize;
            motor_actuator[i] = id_of(&model, MjtObjBase::mjOBJ_ACTUATOR, "actuator", name)?;
        }
        let mut passive_qpos = [0; NUM_PASSIVE];
        let mut passive_dof = [0; NUM_PASSIVE];
        for (i, name) in PASSIVE_JOINTS.iter().enumerate() {
            let j = joint(name)?;
            passive_qpos[i] = model.jnt_qposadr()[j] as usize;
            passive_dof[i] = model.jnt_dofadr()[j] as usize;
        }
        let pelvis = joint(PELVIS_JOINT)?;
        let geom = |name: &str| id_of(&model, MjtObjBase::mjOBJ_GEOM, "geom", name);
        let ids = CassieIds {
            motor_qpos,
            motor_dof,
            motor_actuator,
            passive_qpos,
            passive_dof,
            pelvis_qpos: model.jnt_qposadr()[pelvis] as usize,
            pelvis_dof: model.jnt_dofadr()[pelvis] as usize,
            pelvis_body: id_of(&model, MjtObjBase::mjOBJ_BODY, "body", "pelvis")?,
            floor_geom: geom(FLOOR_GEOM)?,
            foot_geoms: [geom(FOOT_GEOMS[0])?, geom(FOOT_GEOMS[1])?],
            stand_key: id_of(&model, MjtObjBase::mjOBJ_KEY, "keyframe", STAND_KEYFRAME)?,
        };
        Ok(Self { model, ids })
    }

    /// The compiled MuJoCo model (nominal parameters).
    pub fn mujoco(&self) -> &MjModel {
        &self.model
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.model.body_mass().iter().sum()
    }

    /// Motor joint angles of the standing keyframe (rad): the neutral pose that PD setpoint
    /// offsets are relative to.
    pub fn neutral_motor_positions(&self) -> [f64; NUM_MOTORS] {
        let nq = self.model.ffi().nq as usize;
        let key = &self.model.key_qpos()[self.ids.stand_key * nq..(self.ids.stand_key + 1) * nq];
        std::array::from_fn(|i| key[self.ids.motor_qpos[i]])
    }

    /// The bare physics bound: simulated seconds per wall second of unactuated `mj_step`s from
    /// the standing keyframe on one thread, measured for about `wall_seconds`. Whatever runs on
    /// top of the physics (PD, policy, transformer) can only be slower; throughput figures are
    /// reported against this.
    ///
    /// # Errors
    /// [`SimError::ModelLoad`] if the keyframe cannot be loaded.
    pub fn bare_physics_realtime_factor(&self, wall_seconds: f64) -> Result<f64, SimError> {
        let mut data = MjData::new(Box::new(self.model.clone()));
        let start = std::time::Instant::now();
        let mut steps = 0u64;
        while start.elapsed().as_secs_f64() < wall_seconds {
            if steps.is_multiple_of(1000) {
                data.reset_keyframe(self.ids.stand_key)
                    .map_err(|e| SimError::ModelLoad {
                        message: e.to_string(),
                    })?;
            }
            data.step();
            steps += 1;
        }
        Ok(steps as f64 * self.model.opt().timestep / start.elapsed().as_secs_f64())
    }

    /// Joint torque limit of each motor (N m): motor torque limit times gear ratio.
    pub fn motor_torque_limits(&self) -> [f64; NUM_MOTORS] {
        std::array::from_fn(|i| {
            let a = self.ids.motor_actuator[i];
            self.model.actuator_ctrlrange()[a][1] * self.model.actuator_gear()[a][0]
        })
    }
}

/// A piece of the robot's geometry in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Capsule segment or sphere centre (m).
    pub kind: ShapeKind,
    /// Radius (m).
    pub radius: f64,
    /// Display colour, red, green, blue, alpha in [0, 1].
    pub rgba: [f32; 4],
}

/// The form of a [`Shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// A capsule between two points.
    Capsule { from: [f64; 3], to: [f64; 3] },
    /// A sphere around a point (other primitive types are drawn as spheres too).
    Sphere { centre: [f64; 3] },
}

/// One Cassie simulation: a data instance over its own copy of the compiled model.
pub struct CassieSim {
    data: MjData<Box<MjModel>>,
    nominal: NominalParameters,
    ids: CassieIds,
    config: SimConfig,
    substeps: usize,
    noise_rng: ChaCha8Rng,
    state: CassieState,
    measured: CassieState,
    swing_time: [f64; 2],
    warnings_at_reset: [i32; 3],
}

/// Parameters that randomisation overwrites, as compiled.
#[derive(Debug, Clone)]
struct NominalParameters {
    body_mass: Vec<f64>,
    body_ipos: Vec<[f64; 3]>,
    dof_damping: Vec<f64>,
    floor_friction: [f64; 3],
    motor_gear: [f64; NUM_MOTORS],
    motor_ctrl_limit: [[f64; 2]; NUM_MOTORS],
}

const INSTABILITY_WARNINGS: [mjtWarning; 3] = [
    mjtWarning::mjWARN_BADQACC,
    mjtWarning::mjWARN_BADQPOS,
    mjtWarning::mjWARN_BADQVEL,
];

impl CassieSim {
    /// A simulation of `model` under `config`, reset with seed 0.
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] for rates that do not divide, or a reset error.
    pub fn new(model: &CassieModel, config: SimConfig) -> Result<Self, SimError> {
        let substeps = config.substeps()?;
        let mut own_model = Box::new(model.model.clone());
        own_model.opt_mut().timestep = 1.0 / config.physics_rate_hz;
        let ids = model.ids.clone();
        let nominal = NominalParameters {
            body_mass: own_model.body_mass().to_vec(),
            body_ipos: own_model.body_ipos().to_vec(),
            dof_damping: own_model.dof_damping().to_vec(),
            floor_friction: own_model.geom_friction()[ids.floor_geom],
            motor_gear: std::array::from_fn(|i| {
                own_model.actuator_gear()[ids.motor_actuator[i]][0]
            }),
            motor_ctrl_limit: std::array::from_fn(|i| {
                own_model.actuator_ctrlrange()[ids.motor_actuator[i]]
            }),
        };
        let data = MjData::new(own_model);
        let empty = empty_state();
        let mut sim = Self {
            data,
            nominal,
            ids,
            config,
            substeps,
            noise_rng: ChaCha8Rng::seed_from_u64(0),
            state: empty.clone(),
            measured: empty,
            swing_time: [0.0; 2],
            warnings_at_reset: [0; 3],
        };
        sim.reset(0)?;
        Ok(sim)
    }

    /// The configuration this simulation runs under.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// Physics steps per control tick.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Restarts the footstep count of [`CassieState::footsteps_since_mark`] from zero.
    pub fn mark_footsteps(&mut self) {
        self.state.footsteps_since_mark = 0;
        self.measured.footsteps_since_mark = 0;
    }

    /// The MuJoCo data (for inspection).
    pub fn mujoco_data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// The robot's geometry now, in world coordinates (m): every capsule and sphere with its
    /// radius and display colour, for renderers that need no OpenGL.
    pub fn shapes(&self) -> Vec<Shape> {
        let model = self.data.model();
        let positions = self.data.geom_xpos();
        let rotations = self.data.geom_xmat();
        let mut out = Vec::new();
        for g in 0..model.ffi().ngeom as usize {
            if g == self.ids.floor_geom {
                continue;
            }
            let size = model.geom_size()[g];
            let centre = positions[g];
            let matid = model.geom_matid()[g];
            let rgba = if matid >= 0 {
                model.mat_rgba()[matid as usize]
            } else {
                model.geom_rgba()[g]
            };
            let kind = match model.geom_type()[g] as i32 {
                t if t == mujoco_rs::mujoco_c::mjtGeom::mjGEOM_CAPSULE as i32 => {
                    let m = rotations[g];
                    let axis = [m[2], m[5], m[8]];
                    let half = size[1];
                    ShapeKind::Capsule {
                        from: std::array::from_fn(|k| centre[k] - half * axis[k]),
                        to: std::array::from_fn(|k| centre[k] + half * axis[k]),
                    }
                }
                _ => ShapeKind::Sphere { centre },
            };
            out.push(Shape {
                kind,
                radius: size[0],
                rgba,
            });
        }
        out
    }

    fn apply_dynamics(&mut self, rng: &mut ChaCha8Rng) {
        let nominal = &self.nominal;
        let floor = self.ids.floor_geom;
        let actuators = self.ids.motor_actuator;
        // SAFETY: only parameter values are written (masses, centres of mass, damping,
        // friction, gears); every size, index and address stays as compiled.
        let model = unsafe { self.data.model_mut() };
        match &self.config.randomization {
            Some(r) => {
                let uniform = |rng: &mut ChaCha8Rng, half: f64| {
                    if half > 0.0 {
                        rng.random_range(-half..=half)
                    } else {
                        0.0
                    }
                };
                for (mass, &m0) in model.body_mass_mut().iter_mut().zip(&nominal.body_mass) {
                    *mass = m0 * (1.0 + uniform(rng, r.mass_scale));
                }
                for (ipos, p0) in model.body_ipos_mut().iter_mut().zip(&nominal.body_ipos) {
                    for axis in 0..3 {
                        ipos[axis] = p0[axis] + uniform(rng, r.com_offset);
                    }
                }
                for (damping, &d0) in model.dof_damping_mut().iter_mut().zip(&nominal.dof_damping) {
                    *damping = d0 * (1.0 + uniform(rng, r.damping_scale));
                }
                let [lo, hi] = r.friction_range;
                let friction = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
                model.geom_friction_mut()[floor][0] = friction;
                for (i, &a) in actuators.iter().enumerate() {
                    model.actuator_gear_mut()[a][0] =
                        nominal.motor_gear[i] * (1.0 + uniform(rng, r.motor_strength_scale));
                }
            }
            None => {
                model.body_mass_mut().copy_from_slice(&nominal.body_mass);
                model.body_ipos_mut().copy_from_slice(&nominal.body_ipos);
                model
                    .dof_damping_mut()
                    .copy_from_slice(&nominal.dof_damping);
                model.geom_friction_mut()[floor] = nominal.floor_friction;
                for (i, &a) in actuators.iter().enumerate() {
                    model.actuator_gear_mut()[a][0] = nominal.motor_gear[i];
                }
            }
        }
    }

    fn warning_counts(&self) -> [i32; 3] {
        let warnings = self.data.warning();
        INSTABILITY_WARNINGS.map(|w| warnings[w as usize].number)
    }

    /// Reads contacts: per-foot normal force, and the first non-foot geom touching the floor.
    fn read_contacts(&self) -> ([f64; 2], Option<usize>) {
        let mut foot_force = [0.0; 2];
        let mut other = None;
        let floor = self.ids.floor_geom as i32;
        for (i, contact) in self.data.contact().iter().enumerate() {
            let [g1, g2] = contact.geom;
            let touching = if g1 == floor {
                g2
            } else if g2 == floor {
                g1
            } else {
                continue;
            };
            let touching = touching as usize;
            match self.ids.foot_geoms.iter().position(|&f| f == touching) {
                Some(foot) => {
                    if let Ok(force) = self.data.try_contact_force(i) {
                        foot_force[foot] += force[0].abs();
                    }
                }
                None => {
                    if other.is_none() && contact.dist < 0.0 {
                        other = Some(touching);
                    }
                }
            }
        }
        (foot_force, other)
    }

    /// Rebuilds the state from MuJoCo data after a reset (`dt = 0`) or a tick.
    fn update_state(&mut self, tick_dt: f64, torques: [f64; NUM_MOTORS]) -> Result<(), SimError> {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let time = self.data.time();
        if qpos.iter().chain(qvel.iter()).any(|v| !v.is_finite()) {
            return Err(SimError::Unstable {
                time,
                reason: "non-finite joint positions or velocities".into(),
            });
        }
        let warnings = self.warning_counts();
        if let Some(k) = (0..3).find(|&k| warnings[k] > self.warnings_at_reset[k]) {
            return Err(SimError::Unstable {
                time,
                reason: format!("MuJoCo warning {:?}", INSTABILITY_WARNINGS[k]),
            });
        }
        let ids = &self.ids;
        let p = ids.pelvis_qpos;
        let v = ids.pelvis_dof;
        let position = [qpos[p], qpos[p + 1], qpos[p + 2]];
        let orientation =
            math::quat_normalize([qpos[p + 3], qpos[p + 4], qpos[p + 5], qpos[p + 6]]);
        let heading = math::yaw_of(orientation);
        let velocity_world = [qvel[v], qvel[v + 1], qvel[v + 2]];
        let angular_body = [qvel[v + 3], qvel[v + 4], qvel[v + 5]];
        let motor_positions = ids.motor_qpos.map(|a| qpos[a]);
        let motor_velocities = ids.motor_dof.map(|a| qvel[a]);
        let passive_positions = ids.passive_qpos.map(|a| qpos[a]);
        let passive_velocities = ids.passive_dof.map(|a| qvel[a]);
        let (foot_force, non_foot) = self.read_contacts();
        let geom_xpos = self.data.geom_xpos();
        let foot_position_world = ids.foot_geoms.map(|g| geom_xpos[g]);
        let center_of_mass_world = self.data.subtree_com()[ids.pelvis_body];

        let threshold = self.config.contact.force_threshold;
        let foot_contact = foot_force.map(|f| f > threshold);
        let mut touchdown = [false; 2];
        for foot in 0..2 {
            if foot_contact[foot] {
                touchdown[foot] = tick_dt > 0.0
                    && !self.state.foot_contact[foot]
                    && self.swing_time[foot] + tick_dt >= self.config.contact.min_swing_time;
                self.swing_time[foot] = 0.0;
            } else {
                self.swing_time[foot] += tick_dt;
            }
        }
        let steps = touchdown.iter().filter(|&&t| t).count() as u32;

        let fall_config = &self.config.fall;
        let tilt = math::up_alignment(orientation).clamp(-1.0, 1.0).acos();
        let fall = self
            .state
            .fall
            .or(if position[2] < fall_config.min_pelvis_height {
                Some(FallReason::PelvisTooLow {
                    height: position[2],
                })
            } else if tilt > fall_config.max_tilt {
                Some(FallReason::Tilted { tilt })
            } else if fall_config.non_foot_contact {
                non_foot.map(|geom| FallReason::NonFootContact { geom })
            } else {
                None
            });

        let tick = if tick_dt > 0.0 {
            self.state.tick + 1
        } else {
            0
        };
        let footsteps = if tick_dt > 0.0 {
            self.state.footsteps_since_mark + steps
        } else {
            0
        };
        self.state = CassieState {
            time,
            tick,
            pelvis_orientation: orientation,
            pelvis_orientation_heading_frame: math::quat_mul(
                math::quat_from_yaw(-heading),
                orientation,
            ),
            pelvis_angular_velocity_body: angular_body,
            pelvis_linear_velocity_world: velocity_world,
            pelvis_linear_velocity_heading_frame: math::world_to_heading(velocity_world, heading),
            pelvis_position_world: position,
            pelvis_height: position[2],
            heading,
            motor_positions,
            motor_velocities,
            passive_positions,
            passive_velocities,
            foot_contact,
            foot_force,
            foot_position_world,
            center_of_mass_world,
            touchdown,
            footsteps_since_mark: footsteps,
            motor_torques: torques,
            fall,
        };
        self.measured = self.state.clone();
        self.add_sensor_noise();
        Ok(())
    }

    fn add_sensor_noise(&mut self) {
        let Some(r) = &self.config.randomization else {
            return;
        };
        let rng = &mut self.noise_rng;
        let mut gaussian = |sigma: f64| {
            if sigma > 0.0 {
                Normal::new(0.0, sigma)
                    .map(|n| n.sample(rng))
                    .unwrap_or(0.0)
            } else {
                0.0
            }
        };
        let m = &mut self.measured;
        for q in m
            .motor_positions
            .iter_mut()
            .chain(m.passive_positions.iter_mut())
        {
            *q += gaussian(r.encoder_noise);
        }
        for qd in m
            .motor_velocities
            .iter_mut()
            .chain(m.passive_velocities.iter_mut())
        {
            *qd += gaussian(r.joint_velocity_noise);
        }
        for w in m.pelvis_angular_velocity_body.iter_mut() {
            *w += gaussian(r.gyro_noise);
        }
        let tilt_noise = [
            gaussian(r.orientation_noise),
            gaussian(r.orientation_noise),
            gaussian(r.orientation_noise),
        ];
        m.pelvis_orientation = math::quat_normalize(math::quat_mul(
            m.pelvis_orientation,
            math::quat_from_rotation_vector(tilt_noise),
        ));
        m.heading = math::yaw_of(m.pelvis_orientation);
        m.pelvis_orientation_heading_frame =
            math::quat_mul(math::quat_from_yaw(-m.heading), m.pelvis_orientation);
    }
}

fn empty_state() -> CassieState {
    CassieState {
        time: 0.0,
        tick: 0,
        pelvis_orientation: [1.0, 0.0, 0.0, 0.0],
        pelvis_orientation_heading_frame: [1.0, 0.0, 0.0, 0.0],
        pelvis_angular_velocity_body: [0.0; 3],
        pelvis_linear_velocity_world: [0.0; 3],
        pelvis_linear_velocity_heading_frame: [0.0; 3],
        pelvis_position_world: [0.0; 3],
        pelvis_height: 0.0,
        heading: 0.0,
        motor_positions: [0.0; NUM_MOTORS],
        motor_velocities: [0.0; NUM_MOTORS],
        passive_positions: [0.0; NUM_PASSIVE],
        passive_velocities: [0.0; NUM_PASSIVE],
        foot_contact: [false; 2],
        foot_force: [0.0; 2],
        foot_position_world: [[0.0; 3]; 2],
        center_of_mass_world: [0.0; 3],
        touchdown: [false; 2],
        footsteps_since_mark: 0,
        motor_torques: [0.0; NUM_MOTORS],
        fall: None,
    }
}

impl RobotSim for CassieSim {
    fn reset(&mut self, seed: u64) -> Result<&CassieState, SimError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.apply_dynamics(&mut rng);
        self.noise_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed0f_5e45_0a15);
        self.data
            .reset_keyframe(self.ids.stand_key)
            .map_err(|e| SimError::ModelLoad {
                message: e.to_string(),
            })?;
        let start = self.config.start.clone();
        let ids = self.ids.clone();
        let half = |rng: &mut ChaCha8Rng, h: f64| {
            if h > 0.0 {
                rng.random_range(-h..=h)
            } else {
                0.0
            }
        };
        {
            let qpos = self.data.qpos_mut();
            for &a in &ids.motor_qpos {
                qpos[a] += half(&mut rng, start.joint_noise);
            }
            if start.random_heading {
                let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let q = math::quat_from_yaw(yaw);
                qpos[ids.pelvis_qpos + 3..ids.pelvis_qpos + 7].copy_from_slice(&q);
            }
        }
        {
            let qvel = self.data.qvel_mut();
            for &a in &ids.motor_dof {
                qvel[a] = half(&mut rng, start.joint_velocity_noise);
            }
            for axis in 0..3 {
                qvel[ids.pelvis_dof + axis] = half(&mut rng, start.pelvis_velocity_noise);
            }
        }
        self.data.forward();
        self.warnings_at_reset = self.warning_counts();
        self.swing_time = [0.0; 2];
        self.state.fall = None;
        self.state.foot_contact = [false; 2];
        self.update_state(0.0, [0.0; NUM_MOTORS])?;
        Ok(&self.state)
    }

    fn step(&mut self, pd_targets: &[f64; NUM_MOTORS]) -> Result<&CassieState, SimError> {
        if let Some(reason) = self.state.fall {
            return Err(SimError::Fallen { reason });
        }
        if let Some(index) = pd_targets.iter().position(|t| !t.is_finite()) {
            return Err(SimError::NonFiniteTarget {
                index,
                joint: MOTOR_JOINTS[index],
                value: pd_targets[index],
            });
        }
        let ids = &self.ids;
        let kp = self.config.pd.kp;
        let kd = self.config.pd.kd;
        let gear = self.nominal.motor_gear;
        let limits = self.nominal.motor_ctrl_limit;
        let mut torques = [0.0; NUM_MOTORS];
        for _ in 0..self.substeps {
            let mut ctrl = [0.0; NUM_MOTORS];
            {
                let qpos = self.data.qpos();
                let qvel = self.data.qvel();
                for i in 0..NUM_MOTORS {
                    let tau = kp[i] * (pd_targets[i] - qpos[ids.motor_qpos[i]])
                        - kd[i] * qvel[ids.motor_dof[i]];
                    ctrl[i] = (tau / gear[i]).clamp(limits[i][0], limits[i][1]);
                }
            }
            let data_ctrl = self.data.ctrl_mut();
            for i in 0..NUM_MOTORS {
                data_ctrl[ids.motor_actuator[i]] = ctrl[i];
            }
            self.data.step();
            torques = std::array::from_fn(|i| ctrl[i] * gear[i]);
        }
        self.update_state(1.0 / self.config.control_rate_hz, torques)?;
        Ok(&self.state)
    }

    fn state(&self) -> &CassieState {
        &self.state
    }

    fn measured_state(&self) -> &CassieState {
        &self.measured
    }

    fn control_dt(&self) -> f64 {
        1.0 / self.config.control_rate_hz
    }
}
