//! The compiled Cassie model keeps the real robot's figures, and its dynamics match Agility
//! Robotics' reference model (meshes removed) under the same PD control.

use ilc_sim::constants::{MOTOR_JOINTS, PASSIVE_JOINTS};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};

fn joint_id(model: &MjModel, name: &str) -> usize {
    model
        .name_to_id(MjtObjBase::mjOBJ_JOINT, name)
        .unwrap_or_else(|| panic!("joint {name}"))
}

#[test]
fn mass_actuators_springs_and_closed_chains_match_cassie() {
    let cassie = CassieModel::embedded().expect("model compiles");
    let m = cassie.mujoco();
    let mass = cassie.total_mass();
    assert!((mass - 33.3).abs() / 33.3 < 0.01, "total mass {mass} kg");

    assert_eq!(m.ffi().nu, 10, "10 actuated joints");
    let gears = [25.0, 25.0, 16.0, 16.0, 50.0];
    let motor_limits = [4.5, 4.5, 12.2, 12.2, 0.9];
    for (i, name) in MOTOR_JOINTS.iter().enumerate() {
        let a = m
            .name_to_id(MjtObjBase::mjOBJ_ACTUATOR, name)
            .expect("actuator");
        assert_eq!(m.actuator_gear()[a][0], gears[i % 5], "{name} gear");
        assert_eq!(
            m.actuator_ctrlrange()[a],
            [-motor_limits[i % 5], motor_limits[i % 5]],
            "{name} limit"
        );
        let j = joint_id(m, name);
        assert_eq!(
            m.actuator_trnid()[a][0] as usize,
            j,
            "{name} drives its joint"
        );
        assert!(m.jnt_limited()[j], "{name} has a range");
    }
    let torque_limits = cassie.motor_torque_limits();
    assert!((torque_limits[2] - 195.2).abs() < 1e-9 && (torque_limits[4] - 45.0).abs() < 1e-9);

    let deg = std::f64::consts::PI / 180.0;
    let knee = joint_id(m, "left-knee");
    assert!((m.jnt_range()[knee][0] + 164.0 * deg).abs() < 1e-9);
    assert!((m.jnt_range()[knee][1] + 37.0 * deg).abs() < 1e-9);
    for name in PASSIVE_JOINTS.iter().filter(|n| n.contains("shin")) {
        assert_eq!(
            m.jnt_stiffness()[joint_id(m, name)],
            1500.0,
            "{name} spring"
        );
    }
    for name in ["left-heel-spring", "right-heel-spring"] {
        assert_eq!(
            m.jnt_stiffness()[joint_id(m, name)],
            1250.0,
            "{name} spring"
        );
    }
    for name in ["left-tarsus", "right-tarsus"] {
        assert_eq!(
            m.jnt_stiffness()[joint_id(m, name)],
            0.0,
            "{name} is passive, unsprung"
        );
    }
    assert_eq!(m.ffi().neq, 4, "achilles and plantar rods of both legs");
    assert_eq!(m.ffi().opt.timestep, 0.0005);
    assert_eq!(
        m.ffi().opt.solver,
        mujoco_rs::mujoco_c::mjtSolver::mjSOL_NEWTON as i32
    );
    // Geometry is primitives only: no meshes.
    assert_eq!(m.ffi().nmesh, 0);
}

/// Agility's reference MJCF with its meshes removed (visual only: `contype=0`, no mass since the
/// bodies carry explicit inertials). Returns `None` outside the project's checkout layout.
fn reference_without_meshes() -> Option<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/reference/cassie/cassie-mujoco-sim.xml");
    let xml = std::fs::read_to_string(&path).ok()?;
    let mut out = String::new();
    for line in xml.lines() {
        let t = line.trim_start();
        if t.starts_with("<mesh ") || t.starts_with("<geom type='mesh'") {
            continue;
        }
        out.push_str(&line.replace("meshdir='cassie-stl-meshes'", ""));
        out.push('\n');
    }
    Some(out)
}

#[test]
fn dynamics_match_the_reference_model_under_the_same_pd() {
    let Some(reference_xml) = reference_without_meshes() else {
        assert!(
            std::env::var("CI").is_err(),
            "CI must have ../shared/reference"
        );
        eprintln!("skipped: ../shared/reference/cassie is not beside this checkout");
        return;
    };
    let reference = MjModel::from_xml_string(&reference_xml).expect("reference compiles");
    let cassie = CassieModel::embedded().expect("model compiles");
    let ours = cassie.mujoco();
    assert_eq!(
        reference.ffi().nq,
        ours.ffi().nq,
        "same generalised coordinates"
    );
    assert!((reference.body_mass().iter().sum::<f64>() - cassie.total_mass()).abs() < 1e-9);

    // Our simulator from the standing keyframe, neutral setpoints, for 0.6 s (30 ticks).
    let mut sim = CassieSim::new(&cassie, SimConfig::nominal()).expect("sim");
    let neutral = cassie.neutral_motor_positions();
    let stand_qpos: Vec<f64> = ours.key_qpos()[..ours.ffi().nq as usize].to_vec();
    for _ in 0..30 {
        sim.step(&neutral).expect("step");
    }

    // The reference model, stepped with the same PD law at 2 kHz.
    let mut data = MjData::new(&reference);
    data.qpos_mut().copy_from_slice(&stand_qpos);
    let config = SimConfig::nominal();
    let qadr: Vec<usize> = MOTOR_JOINTS
        .iter()
        .map(|n| reference.jnt_qposadr()[joint_id(&reference, n)] as usize)
        .collect();
    let vadr: Vec<usize> = MOTOR_JOINTS
        .iter()
        .map(|n| reference.jnt_dofadr()[joint_id(&reference, n)] as usize)
        .collect();
    for _ in 0..30 * 40 {
        let mut ctrl = [0.0; 10];
        for i in 0..10 {
            let tau = config.pd.kp[i] * (neutral[i] - data.qpos()[qadr[i]])
                - config.pd.kd[i] * data.qvel()[vadr[i]];
            let gear = reference.actuator_gear()[i][0];
            let [lo, hi] = reference.actuator_ctrlrange()[i];
            ctrl[i] = (tau / gear).clamp(lo, hi);
        }
        data.ctrl_mut().copy_from_slice(&ctrl);
        data.step();
    }
    let state = sim.state();
    let height_error = (state.pelvis_height - data.qpos()[2]).abs();
    assert!(
        height_error < 5e-3,
        "pelvis height {} vs reference {}",
        state.pelvis_height,
        data.qpos()[2]
    );
    for i in 0..10 {
        let error = (state.motor_positions[i] - data.qpos()[qadr[i]]).abs();
        assert!(
            error < 1e-2,
            "{}: {} vs reference {}",
            MOTOR_JOINTS[i],
            state.motor_positions[i],
            data.qpos()[qadr[i]]
        );
    }
}
