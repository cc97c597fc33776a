//! Generalisation trials: a randomised start and 2 s of random primitive commands, then an
//! instruction's embedding drives the transformer, which drives the policy, for the duration of
//! a canonical program of the grammar with the same meaning; accuracy is the share of ticks at
//! which all four heads equal the oracle's target for the canonical program on that rollout.

use ilc_policy::command::PRIMITIVES;
use ilc_sim::{CassieSim, RobotSim};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::Oracle;
use crate::controller::{ControlError, LanguageController};
use crate::demonstrations::{TAIL_TICKS, WARMUP_TICKS};
use crate::grammar::{CONTEXT_TICKS, Program};

/// Ticks judged and ticks right in one trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialScore {
    /// Ticks at which all four heads matched the oracle.
    pub correct: u32,
    /// Ticks judged.
    pub ticks: u32,
    /// The robot fell (the trial stops there).
    pub fell: bool,
}

impl TrialScore {
    /// `correct / ticks` (0 when nothing was judged).
    pub fn accuracy(&self) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            self.correct as f64 / self.ticks as f64
        }
    }
}

/// One judged tick of a trial: what the oracle wanted and what the transformer said, for
/// finding where a trial goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JudgedTick {
    /// Ticks since the instruction.
    pub tick: u32,
    /// Footsteps since the instruction before this tick.
    pub footsteps: u32,
    /// The oracle's x, y, turn class and stop flag.
    pub target: [u8; 4],
    /// The transformer's x, y, turn class and stop flag.
    pub predicted: [u8; 4],
}

/// Runs one trial of the instruction with `embedding` against `canonical`, from `seed`.
/// Duration: 300 ticks for a program that never ends by itself; otherwise until the oracle
/// finishes plus [`TAIL_TICKS`] of stop flag, at most 300. Each judged tick is appended to
/// `trace` when one is given.
///
/// # Errors
/// Stack errors.
pub fn run_trial(
    controller: &mut LanguageController<'_>,
    sim: &mut CassieSim,
    embedding: &[f32],
    canonical: &Program,
    seed: u64,
    mut trace: Option<&mut Vec<JudgedTick>>,
) -> Result<TrialScore, ControlError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    sim.reset(seed)?;
    controller.reset();
    let mut command = PRIMITIVES[rng.random_range(0..PRIMITIVES.len())].1;
    for tick in 0..WARMUP_TICKS {
        if tick == WARMUP_TICKS / 2 {
            command = PRIMITIVES[rng.random_range(0..PRIMITIVES.len())].1;
        }
        if controller.tick_with_command(sim, command)?.fell {
            return Ok(TrialScore {
                correct: 0,
                ticks: 0,
                fell: true,
            });
        }
    }
    controller.set_instruction(embedding)?;
    let mut oracle = Oracle::new(canonical.clone());
    let mut score = TrialScore {
        correct: 0,
        ticks: 0,
        fell: false,
    };
    let mut finished_for = 0;
    let mut footsteps = 0;
    while score.ticks < CONTEXT_TICKS && finished_for < TAIL_TICKS {
        let target = oracle.target();
        let report = controller.tick(sim)?;
        if let Some(p) = report.prediction {
            score.correct += u32::from(p.classes == target.classes && p.stop == target.stop);
            if let Some(trace) = trace.as_deref_mut() {
                let [x, y, turn] = target.classes;
                trace.push(JudgedTick {
                    tick: score.ticks,
                    footsteps,
                    target: [x, y, turn, u8::from(target.stop)],
                    predicted: p.head_classes(),
                });
            }
        }
        score.ticks += 1;
        if report.fell {
            score.fell = true;
            break;
        }
        let touchdowns = sim.state().touchdown.iter().filter(|&&t| t).count() as u32;
        footsteps += touchdowns;
        oracle.advance(touchdowns);
        if target.stop {
            finished_for += 1;
        }
    }
    Ok(score)
}
