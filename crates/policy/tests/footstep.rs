//! The footstep teacher on the nominal model: it must follow the primitives it is built for
//! (mean velocities after the reference has ramped up) without falling, and refuse NaN inputs.

use ilc_policy::evaluation::run_schedule;
use ilc_policy::footstep::{FootstepConfig, FootstepController};
use ilc_policy::{LocomotionPolicy, PolicyError, VelocityCommand};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

/// Mean measured (vx, vy, turn rate) over the last 2 s of a `seconds` run on a robot of
/// `config` started with `seed`, or the fall time.
fn track(
    command: VelocityCommand,
    seconds: f64,
    config: SimConfig,
    seed: u64,
) -> Result<[f64; 3], f64> {
    let model = CassieModel::embedded().unwrap();
    let mut sim = CassieSim::new(&model, config).unwrap();
    let mut teacher =
        FootstepController::new(FootstepConfig::default(), model.neutral_motor_positions());
    let (fall, _, trajectory) = run_schedule(
        &mut sim,
        &mut teacher,
        seed,
        &[(0.0, command)],
        seconds,
        true,
        None,
    )
    .unwrap();
    if let Some(t) = fall {
        return Err(t);
    }
    let tail: Vec<_> = trajectory.iter().filter(|r| r.t > seconds - 2.0).collect();
    let mean = |f: &dyn Fn(&ilc_policy::evaluation::TrajectoryRow) -> f64| {
        tail.iter().map(|r| f(r)).sum::<f64>() / tail.len() as f64
    };
    Ok([mean(&|r| r.vx), mean(&|r| r.vy), mean(&|r| r.yaw_rate)])
}

#[test]
fn teacher_follows_walk_side_step_and_turn_commands() {
    for (command, tolerance) in [
        (VelocityCommand::new(0.8, 0.0, 0.0), [0.1, 0.1, 0.1]),
        (VelocityCommand::new(-0.8, 0.0, 0.0), [0.1, 0.1, 0.1]),
        (VelocityCommand::new(0.0, 0.25, 0.0), [0.1, 0.1, 0.1]),
        (VelocityCommand::new(0.0, 0.0, 0.2), [0.1, 0.15, 0.05]),
    ] {
        let measured = track(command, 6.0, SimConfig::nominal(), 0)
            .unwrap_or_else(|t| panic!("{command:?}: the teacher fell at {t} s"));
        let wanted = [command.x_velocity, command.y_velocity, command.turn_rate];
        for k in 0..3 {
            assert!(
                (measured[k] - wanted[k]).abs() < tolerance[k],
                "{command:?}: measured {measured:?}"
            );
        }
    }
}

/// Under the full dynamics randomisation (masses, centres of mass, damping, friction, motor
/// strength, sensor noise) the teacher must still walk forward and backward on most robots:
/// at most one fall in eight, and a median forward-velocity error under 0.2 m/s (measured:
/// no fall, medians 0.11 and 0.05 m/s).
#[test]
fn teacher_walks_under_dynamics_randomisation() {
    for command in [
        VelocityCommand::new(0.8, 0.0, 0.0),
        VelocityCommand::new(-0.8, 0.0, 0.0),
    ] {
        let outcomes: Vec<_> = (0..8)
            .map(|seed| track(command, 6.0, SimConfig::default(), seed))
            .collect();
        let falls = outcomes.iter().filter(|o| o.is_err()).count();
        let mut errors: Vec<f64> = outcomes
            .iter()
            .filter_map(|o| o.as_ref().ok())
            .map(|m| (m[0] - command.x_velocity).abs())
            .collect();
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        println!("{command:?}: {falls} falls in 8, forward errors {errors:?}");
        assert!(falls <= 1, "{command:?}: {outcomes:?}");
        assert!(median < 0.2, "{command:?}: errors {errors:?}");
    }
}

#[test]
fn teacher_refuses_non_finite_commands() {
    let model = CassieModel::embedded().unwrap();
    let mut sim = CassieSim::new(&model, SimConfig::nominal()).unwrap();
    let state = sim.reset(0).unwrap().clone();
    let mut teacher =
        FootstepController::new(FootstepConfig::default(), model.neutral_motor_positions());
    let result = teacher.act(&state, 0.0, &VelocityCommand::new(f64::NAN, 0.0, 0.0));
    assert!(matches!(result, Err(PolicyError::NonFiniteInput { .. })));
    assert!(teacher.reads_true_state());
}
