//! Acceptance evaluation of a trained policy: per primitive, survival and drift-free tracking
//! error over randomised starts and dynamics; and survival under abrupt command switching.
//! Episodes run in parallel (one simulation and one policy per thread) and are reproducible:
//! episode `k` of a kind draws everything from `(seed, kind, k)`.

use std::path::Path;

use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::command::PRIMITIVES;
use crate::env::sample_command;
use crate::{GruPolicy, LocomotionPolicy, PolicyError, VelocityCommand};

/// What an evaluation episode does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EpisodeKind {
    /// Hold primitive `PRIMITIVES[i]` for the whole episode.
    Primitive(usize),
    /// A new random primitive (or translation + turn) every 1 to 3 s.
    Switching,
}

/// One evaluation episode.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeSpec {
    /// What it does.
    pub kind: EpisodeKind,
    /// Its seed (start, dynamics, noise, command schedule).
    pub seed: u64,
    /// Duration (s).
    pub seconds: f64,
}

/// One row of a trajectory CSV (one 50 Hz tick).
#[derive(Debug, Clone, Serialize)]
pub struct TrajectoryRow {
    /// Time since the start (s).
    pub t: f64,
    /// Commanded x-velocity (m/s).
    pub cmd_vx: f64,
    /// Commanded y-velocity (m/s).
    pub cmd_vy: f64,
    /// Commanded turn-rate (rad/s).
    pub cmd_yaw: f64,
    /// Pelvis world x (m).
    pub x: f64,
    /// Pelvis world y (m).
    pub y: f64,
    /// Pelvis world z (m).
    pub z: f64,
    /// Heading (rad).
    pub heading: f64,
    /// Heading-frame x-velocity (m/s).
    pub vx: f64,
    /// Heading-frame y-velocity (m/s).
    pub vy: f64,
    /// Turn-rate (rad/s).
    pub yaw_rate: f64,
    /// 1 once fallen.
    pub fell: u8,
}

/// The outcome of one episode.
#[derive(Debug, Clone)]
pub struct EpisodeResult {
    /// The spec it ran.
    pub spec: EpisodeSpec,
    /// Time of the fall (s), if any.
    pub fall_time: Option<f64>,
    /// Mean measured (vx, vy, turn-rate) from 2 s to the end (or the fall).
    pub mean_velocity: [f64; 3],
    /// Per-tick trajectory when recorded.
    pub trajectory: Vec<TrajectoryRow>,
}

/// Start of the window over which tracking is averaged (s): the first 2 s are the transient.
pub const TRACKING_WINDOW_START: f64 = 2.0;

/// The command schedule of `spec`: `(start time in s, command)`, sorted by time.
pub fn schedule_for(spec: &EpisodeSpec) -> Vec<(f64, VelocityCommand)> {
    match spec.kind {
        EpisodeKind::Primitive(i) => vec![(0.0, PRIMITIVES[i].1)],
        EpisodeKind::Switching => {
            let mut rng = ChaCha8Rng::seed_from_u64(spec.seed ^ 0xc0ffee);
            let mut schedule = vec![(0.0, sample_command(&mut rng, 0.6))];
            let mut time = rng.random_range(1.0..3.0);
            while time < spec.seconds {
                schedule.push((time, sample_command(&mut rng, 0.6)));
                time += rng.random_range(1.0..3.0);
            }
            schedule
        }
    }
}

/// Runs one episode with `policy` in `sim`.
///
/// # Errors
/// Simulator or policy errors (an unstable simulation ends the episode as a fall instead).
pub fn run_episode(
    sim: &mut CassieSim,
    policy: &mut dyn LocomotionPolicy,
    spec: EpisodeSpec,
    record: bool,
) -> Result<EpisodeResult, PolicyError> {
    let (fall_time, mean_velocity, trajectory) = run_schedule(
        sim,
        policy,
        spec.seed,
        &schedule_for(&spec),
        spec.seconds,
        record,
        None,
    )?;
    Ok(EpisodeResult {
        spec,
        fall_time,
        mean_velocity,
        trajectory,
    })
}

/// What [`run_schedule`] measured: the fall time (s) if any, the mean measured (vx, vy,
/// turn-rate) from [`TRACKING_WINDOW_START`] on, and the trajectory (empty unless recorded).
pub type ScheduleOutcome = (Option<f64>, [f64; 3], Vec<TrajectoryRow>);

/// Resets `sim` with `seed`, then drives it with `policy` through `schedule` (`(start s,
/// command)`) for `seconds`, calling `observer` after every tick. Returns the fall time, the mean measured (vx, vy, turn-rate) from
/// [`TRACKING_WINDOW_START`] on, and the trajectory when `record`.
///
/// # Errors
/// Simulator or policy errors (an unstable simulation ends the run as a fall instead).
pub fn run_schedule(
    sim: &mut CassieSim,
    policy: &mut dyn LocomotionPolicy,
    seed: u64,
    schedule: &[(f64, VelocityCommand)],
    seconds: f64,
    record: bool,
    mut observer: Option<&mut dyn FnMut(&CassieSim)>,
) -> Result<ScheduleOutcome, PolicyError> {
    sim.reset(seed)?;
    policy.reset();
    let dt = sim.control_dt();
    let ticks = (seconds / dt).round() as u64;
    let mut sum = [0.0; 3];
    let mut count = 0.0;
    let mut fall_time = None;
    let mut trajectory = Vec::new();
    for tick in 0..ticks {
        let time = tick as f64 * dt;
        let command = schedule
            .iter()
            .rev()
            .find(|(start, _)| *start <= time + 1e-9)
            .map_or(VelocityCommand::STOP, |(_, c)| *c);
        let phase = (sim.state().time / policy.clock_period()).rem_euclid(1.0);
        let observed = if policy.reads_true_state() {
            sim.state()
        } else {
            sim.measured_state()
        };
        let targets = policy.act(observed, phase, &command)?;
        let fell = match sim.step(&targets) {
            Ok(state) => state.fallen(),
            Err(ilc_sim::SimError::Unstable { .. }) => true,
            Err(e) => return Err(e.into()),
        };
        let s = sim.state();
        let v = [
            s.pelvis_linear_velocity_heading_frame[0],
            s.pelvis_linear_velocity_heading_frame[1],
            s.yaw_rate(),
        ];
        if record {
            trajectory.push(row(time + dt, &command, s, v, fell));
        }
        if let Some(observe) = observer.as_deref_mut() {
            observe(sim);
        }
        if fell {
            fall_time = Some(time + dt);
            break;
        }
        if time + dt >= TRACKING_WINDOW_START {
            for k in 0..3 {
                sum[k] += v[k];
            }
            count += 1.0;
        }
    }
    let mean_velocity = if count > 0.0 {
        sum.map(|s| s / count)
    } else {
        [f64::NAN; 3]
    };
    Ok((fall_time, mean_velocity, trajectory))
}

fn row(
    t: f64,
    c: &VelocityCommand,
    s: &ilc_sim::CassieState,
    v: [f64; 3],
    fell: bool,
) -> TrajectoryRow {
    TrajectoryRow {
        t,
        cmd_vx: c.x_velocity,
        cmd_vy: c.y_velocity,
        cmd_yaw: c.turn_rate,
        x: s.pelvis_position_world[0],
        y: s.pelvis_position_world[1],
        z: s.pelvis_position_world[2],
        heading: s.heading,
        vx: v[0],
        vy: v[1],
        yaw_rate: v[2],
        fell: u8::from(fell),
    }
}

/// A maker of one policy per evaluation thread.
pub type PolicyFactory<'a> = dyn Fn() -> Result<Box<dyn LocomotionPolicy>, PolicyError> + Sync + 'a;

/// Loads the GRU policy of `dir` (a [`PolicyFactory`] body).
///
/// # Errors
/// Loading errors.
pub fn load_gru(dir: &Path) -> Result<Box<dyn LocomotionPolicy>, PolicyError> {
    Ok(Box::new(GruPolicy::load(dir)?))
}

/// Runs `specs` on `threads` threads, each with its own simulation (under `sim_config`) and a
/// policy from `make_policy`. Results come back in `specs` order.
///
/// # Errors
/// Loading, simulator or policy errors.
pub fn run_episodes(
    model: &CassieModel,
    sim_config: &SimConfig,
    make_policy: &PolicyFactory<'_>,
    specs: &[EpisodeSpec],
    threads: usize,
    record: bool,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeResult>, PolicyError> {
    ilc_sim::parallel::map_indices(
        specs.len(),
        threads,
        || Ok((CassieSim::new(model, sim_config.clone())?, make_policy()?)),
        |(sim, policy), k| {
            let result = run_episode(sim, policy.as_mut(), specs[k], record)?;
            on_done();
            Ok(result)
        },
        || PolicyError::InvalidTrainConfig("an evaluation thread panicked".into()),
    )
}

/// The figures of one primitive.
#[derive(Debug, Clone, Serialize)]
pub struct PrimitiveSummary {
    /// Primitive id.
    pub primitive: String,
    /// Episodes run.
    pub episodes: usize,
    /// Share that did not fall (0 to 1).
    pub survival_rate: f64,
    /// Mean over surviving episodes of |mean measured x-velocity - command| (m/s).
    pub x_velocity_error: f64,
    /// Same for y-velocity (m/s).
    pub y_velocity_error: f64,
    /// Same for turn-rate (rad/s).
    pub turn_rate_error: f64,
    /// Mean over surviving episodes of the mean measured x-velocity, y-velocity (m/s) and
    /// turn-rate (rad/s) over seconds 2 to the end, signed: where the errors come from (an
    /// under-run, a drift to one side, a steady turn).
    pub mean_velocity: [f64; 3],
}

/// Summarises the results of one primitive's episodes.
pub fn summarize_primitive(index: usize, results: &[&EpisodeResult]) -> PrimitiveSummary {
    let (id, command) = PRIMITIVES[index];
    let survivors: Vec<_> = results.iter().filter(|r| r.fall_time.is_none()).collect();
    let n = survivors.len().max(1) as f64;
    let target = [command.x_velocity, command.y_velocity, command.turn_rate];
    let mean_of = |f: &dyn Fn(&EpisodeResult) -> f64| {
        if survivors.is_empty() {
            f64::NAN
        } else {
            survivors.iter().map(|r| f(r)).sum::<f64>() / n
        }
    };
    let error = |k: usize| mean_of(&|r| (r.mean_velocity[k] - target[k]).abs());
    PrimitiveSummary {
        primitive: id.to_string(),
        episodes: results.len(),
        survival_rate: survivors.len() as f64 / results.len().max(1) as f64,
        x_velocity_error: error(0),
        y_velocity_error: error(1),
        turn_rate_error: error(2),
        mean_velocity: std::array::from_fn(|k| mean_of(&|r| r.mean_velocity[k])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(fall_time: Option<f64>, mean_velocity: [f64; 3]) -> EpisodeResult {
        EpisodeResult {
            spec: EpisodeSpec {
                kind: EpisodeKind::Primitive(5),
                seed: 0,
                seconds: 10.0,
            },
            fall_time,
            mean_velocity,
            trajectory: Vec::new(),
        }
    }

    /// Turn left (+0.2 rad/s): two survivors at 0.15 and 0.35 rad/s have a mean error of 0.1
    /// and a mean rate of 0.25; the fallen episode counts only against survival.
    #[test]
    fn summary_averages_errors_and_signed_means_over_survivors() {
        let results = [
            result(None, [0.1, -0.02, 0.15]),
            result(None, [-0.1, 0.06, 0.35]),
            result(Some(3.0), [2.0, 2.0, 2.0]),
        ];
        let refs: Vec<&EpisodeResult> = results.iter().collect();
        let summary = summarize_primitive(5, &refs);
        assert_eq!(summary.primitive, "turn_left");
        assert!((summary.survival_rate - 2.0 / 3.0).abs() < 1e-12);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(summary.x_velocity_error, 0.1));
        assert!(close(summary.y_velocity_error, 0.04));
        assert!(close(summary.turn_rate_error, 0.1));
        assert!(close(summary.mean_velocity[0], 0.0));
        assert!(close(summary.mean_velocity[1], 0.02));
        assert!(close(summary.mean_velocity[2], 0.25));
    }
}
