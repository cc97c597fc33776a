//! The control loop: determinism, falls, errors, footsteps, parallel simulations.

use ilc_sim::{CassieModel, CassieSim, FallReason, RobotSim, SimConfig, SimError};

fn model() -> CassieModel {
    CassieModel::embedded().expect("model compiles")
}

/// A fixed, seed-dependent sequence of setpoints around the neutral pose.
fn setpoints(model: &CassieModel, tick: usize) -> [f64; 10] {
    let neutral = model.neutral_motor_positions();
    std::array::from_fn(|i| neutral[i] + 0.05 * ((tick as f64) * 0.3 + i as f64).sin())
}

fn rollout(model: &CassieModel, seed: u64, ticks: usize) -> Vec<String> {
    let mut sim = CassieSim::new(model, SimConfig::default()).expect("sim");
    sim.reset(seed).expect("reset");
    let mut out = Vec::new();
    for t in 0..ticks {
        match sim.step(&setpoints(model, t)) {
            Ok(_) => out.push(format!("{:?} {:?}", sim.state(), sim.measured_state())),
            Err(e) => {
                out.push(e.to_string());
                break;
            }
        }
    }
    out
}

#[test]
fn same_seed_same_actions_give_bit_identical_states() {
    let model = model();
    let a = rollout(&model, 7, 20);
    let b = rollout(&model, 7, 20);
    assert_eq!(a, b);
    let c = rollout(&model, 8, 20);
    assert_ne!(a, c, "another seed randomises start and dynamics");
}

#[test]
fn parallel_simulations_share_one_model_and_match_sequential_runs() {
    let model = model();
    let sequential: Vec<_> = (0..2).map(|s| rollout(&model, s, 10)).collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|s| {
                let model = &model;
                scope.spawn(move || rollout(model, s, 10))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("thread"))
            .collect()
    });
    assert_eq!(sequential, parallel);
}

#[test]
fn neutral_setpoints_fall_and_the_fall_is_reported() {
    let model = model();
    let mut sim = CassieSim::new(&model, SimConfig::nominal()).expect("sim");
    let neutral = model.neutral_motor_positions();
    let mut fell_at = None;
    for tick in 0..250 {
        let state = sim.step(&neutral).expect("stable physics");
        if let Some(reason) = state.fall {
            fell_at = Some((tick, reason));
            break;
        }
    }
    let (tick, reason) = fell_at.expect("fixed setpoints cannot balance Cassie");
    assert!(tick > 5, "not at once: {reason}");
    assert!(matches!(
        reason,
        FallReason::PelvisTooLow { .. }
            | FallReason::Tilted { .. }
            | FallReason::NonFootContact { .. }
    ));
    let again = sim.step(&neutral);
    assert!(matches!(again, Err(SimError::Fallen { .. })), "{again:?}");
    sim.reset(1).expect("reset clears the fall");
    assert!(!sim.state().fallen());
}

#[test]
fn non_finite_setpoints_are_a_typed_error() {
    let model = model();
    let mut sim = CassieSim::new(&model, SimConfig::nominal()).expect("sim");
    let mut targets = model.neutral_motor_positions();
    targets[3] = f64::NAN;
    match sim.step(&targets) {
        Err(SimError::NonFiniteTarget {
            index: 3, joint, ..
        }) => assert_eq!(joint, "left-knee"),
        other => panic!("expected NonFiniteTarget, got {other:?}"),
    }
}

#[test]
fn diverging_physics_is_a_typed_error_not_a_panic() {
    let model = model();
    let mut config = SimConfig::nominal();
    // A 20 ms physics step with the stiff springs is numerically unstable.
    config.physics_rate_hz = 50.0;
    config.pd.kp = [1e7; 10];
    config.pd.kd = [0.0; 10];
    let mut sim = CassieSim::new(&model, config).expect("sim");
    let mut targets = model.neutral_motor_positions();
    targets[2] += 0.5;
    let mut saw_unstable = false;
    for _ in 0..200 {
        match sim.step(&targets) {
            Ok(state) if state.fallen() => break,
            Ok(_) => {}
            Err(SimError::Unstable { reason, .. }) => {
                assert!(!reason.is_empty());
                saw_unstable = true;
                break;
            }
            Err(e) => panic!("unexpected error {e}"),
        }
    }
    assert!(saw_unstable || sim.state().fallen());
}

#[test]
fn invalid_rates_are_rejected() {
    let model = model();
    let config = SimConfig {
        physics_rate_hz: 2010.0,
        ..SimConfig::nominal()
    };
    assert!(matches!(
        CassieSim::new(&model, config),
        Err(SimError::InvalidConfig(_))
    ));
}

#[test]
fn a_corrupt_model_reports_mujocos_message() {
    match CassieModel::from_xml_string("<mujoco><worldbody><body></mujoco>") {
        Err(SimError::ModelLoad { message }) => assert!(!message.is_empty()),
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("corrupt XML compiled"),
    }
    match CassieModel::from_xml_string("<mujoco/>") {
        Err(SimError::MissingName { kind: "joint", .. }) => {}
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("empty model accepted"),
    }
}

#[test]
fn lifting_and_lowering_a_foot_counts_a_footstep() {
    let model = model();
    let mut sim = CassieSim::new(&model, SimConfig::nominal()).expect("sim");
    let neutral = model.neutral_motor_positions();
    // Settle on both feet, then lift the left foot by flexing hip pitch and knee, then lower it.
    for _ in 0..5 {
        sim.step(&neutral).expect("step");
    }
    assert!(
        sim.state().foot_contact.iter().all(|&c| c),
        "both feet down: {:?}",
        sim.state().foot_force
    );
    sim.mark_footsteps();
    let mut lifted = neutral;
    lifted[2] += 0.5;
    lifted[3] -= 0.6;
    let mut was_in_air = false;
    let mut touched = false;
    for tick in 0..20 {
        let state = sim
            .step(if tick < 4 { &lifted } else { &neutral })
            .expect("step");
        was_in_air |= !state.foot_contact[0];
        touched |= was_in_air && state.touchdown[0];
        assert!(!state.touchdown[1], "the right foot never left the ground");
    }
    assert!(was_in_air, "left foot left the ground");
    assert!(touched, "the left foot's touchdown is an event");
    assert!(sim.state().footsteps_since_mark >= 1);
}
