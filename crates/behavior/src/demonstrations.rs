//! Annotated demonstrations, as in the paper: a randomised start (with dynamics
//! randomisation), 2 s of random primitive velocity commands to randomise the initial
//! condition, then the instruction's program executed by the [`Oracle`] through the trained
//! locomotion policy; recorded per tick from the instruction on: the robot state, the target
//! command classes and the stop flag. Equal numbers per category; parallel over threads;
//! reproducible (demonstration `k` depends only on `(seed, k)`).
//!
//! Or executed by a trained transformer ([`TransformerExecutor`]), the oracle only labelling:
//! the states the transformer itself visits, each with the command it should have given
//! there (DAgger's data, against the copycat shortcut of reading the current command off the
//! robot's own velocity).
//!
//! On disk (a folder): `states.bin` (little-endian f32, [`STATE_DIM`] per tick), `targets.bin`
//! (4 bytes per tick: x, y, turn class, stop), and `index.json` ([`DatasetIndex`]).

use std::collections::HashMap;
use std::path::Path;

use ilc_policy::command::PRIMITIVES;
use ilc_policy::observation::push_state;
use ilc_policy::{GruPolicy, LocomotionPolicy};
use ilc_sim::{CassieModel, CassieSim, CassieState, RobotSim, SimConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::controller::{ControlError, InstructionSession, command_of};
use crate::grammar::{CONTEXT_TICKS, Category, TICKS_PER_SECOND};
use crate::training::{BehaviorError, TrainedBehavior};
use crate::{Oracle, generator, parse};

/// Values per tick of the robot state: the policy's 38 proprioceptive values, the two
/// foot-contact flags and the gait clock (sin, cos). The interruption detector reads this.
pub const ROBOT_STATE_DIM: usize = 42;
/// Values per tick of the transformer's state: the robot state, the footsteps since the
/// instruction (capped at [`FOOTSTEP_COUNT_CAP`]) and the seconds since it (capped at the
/// context's 6 s): the odometer and the clock that "for N steps" and "for N seconds" need, as
/// plain numbers (the sinusoidal position code makes "later than N seconds" a hard function).
pub const STATE_DIM: usize = ROBOT_STATE_DIM + 2;
/// Largest footstep count the transformer's state reports: twice the grammar's 6 steps, more
/// than any finite program takes; an unconstrained command's count saturates here.
pub const FOOTSTEP_COUNT_CAP: u32 = 16;
/// Whole seconds since the instruction that the progress code marks (`seconds >= k` for
/// `k = 1..=6`, the context's 6 s).
pub const PROGRESS_SECONDS: usize = 6;
/// Footstep counts since the instruction that the progress code marks (`footsteps >= k` for
/// `k = 1..=12`: two segments of the grammar's at most 6 steps).
pub const PROGRESS_FOOTSTEPS: usize = 12;
/// Values of the progress code ([`push_progress_code`]).
pub const PROGRESS_DIM: usize = PROGRESS_SECONDS + PROGRESS_FOOTSTEPS;
/// Ticks of random primitive commands before the instruction (2 s).
pub const WARMUP_TICKS: u32 = 100;
/// Ticks recorded after a finite program has finished (the stop flag on), 0.5 s.
pub const TAIL_TICKS: u32 = 25;

/// Appends the robot state of one tick ([`ROBOT_STATE_DIM`] values).
pub fn push_robot_state(out: &mut Vec<f32>, state: &CassieState, phase: f64) {
    push_state(out, state);
    out.extend(
        state
            .foot_contact
            .iter()
            .map(|&c| if c { 1.0 } else { 0.0 }),
    );
    let angle = std::f64::consts::TAU * phase;
    out.extend([angle.sin() as f32, angle.cos() as f32]);
}

/// Appends the transformer's state of one tick ([`STATE_DIM`] values): the robot state,
/// `footsteps_since_instruction` (the sim's touchdown events since the instruction arrived)
/// and `ticks_since_instruction` as seconds.
pub fn push_behavior_state(
    out: &mut Vec<f32>,
    state: &CassieState,
    phase: f64,
    footsteps_since_instruction: u32,
    ticks_since_instruction: u32,
) {
    push_robot_state(out, state, phase);
    out.push(footsteps_since_instruction.min(FOOTSTEP_COUNT_CAP) as f32);
    let ticks = ticks_since_instruction.min(CONTEXT_TICKS - 1);
    out.push(ticks as f32 / TICKS_PER_SECOND as f32);
}

/// Appends the progress code of one tick, given the footsteps and the seconds since the
/// instruction (the last two values [`push_behavior_state`] writes): 1 or 0 for whether the
/// seconds have reached each of 1..=[`PROGRESS_SECONDS`], then whether the footsteps have
/// reached each of 1..=[`PROGRESS_FOOTSTEPS`]. "Stop once N seconds have passed" is then one input
/// the network reads beside the instruction, rather than a boundary between ticks it must place
/// on a continuous clock.
pub fn push_progress_code(out: &mut Vec<f32>, footsteps: f32, seconds: f32) {
    out.extend((1..=PROGRESS_SECONDS).map(|k| f32::from(u8::from(seconds >= k as f32))));
    out.extend((1..=PROGRESS_FOOTSTEPS).map(|k| f32::from(u8::from(footsteps >= k as f32))));
}

/// Whole seconds since the command last changed that the segment code marks (`>= k` for
/// `k = 1..=6`: one segment of the grammar's at most 6 s).
pub const SEGMENT_SECONDS: usize = 6;
/// Footsteps since the command last changed that the segment code marks (`>= k` for
/// `k = 1..=6`: one segment of the grammar's at most 6 steps).
pub const SEGMENT_FOOTSTEPS: usize = 6;
/// Values of the segment code ([`SegmentClock::push_code`]).
pub const SEGMENT_DIM: usize = SEGMENT_SECONDS + SEGMENT_FOOTSTEPS;

/// The clock and odometer of the current segment of a sequence, read from the transformer's
/// own commands: the seconds and footsteps since its velocity classes (x, y, turn) last
/// changed within this instruction, or since the instruction when they have not (ticks with
/// the stop flag on are skipped, see [`Self::observe`]).
///
/// Measured (README, "Session 19"): trained with teacher forcing, it raises the replayed test
/// split but lowers closed-loop accuracy, because a one-tick slip of the model's own output
/// restarts the clock; it is off unless weights ask for it.
///
/// "A for 3 steps then B for 2 seconds" ends 2 s after the third footstep, a moment that the
/// state of one tick does not hold (it counts from the instruction); the tick at which the
/// command switched to B is that moment. Training feeds the oracle's targets (teacher
/// forcing), the robot the transformer's predictions; both go through the same three calls per
/// tick: [`Self::at`] with the tick's state, [`Self::push_code`], [`Self::observe`] with the
/// command given at it. A sequence of two equal commands ("walk forward for 2 seconds then
/// walk forward for 3 steps") changes nothing, and its second part is timed from the
/// instruction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SegmentClock {
    /// The command observed last (`None` before the first tick).
    last_command: Option<[u8; 4]>,
    /// Footsteps and seconds since the instruction at the last change.
    changed_at: (f32, f32),
    /// Footsteps and seconds since the instruction at the current tick.
    now: (f32, f32),
}

impl SegmentClock {
    /// Sets the current tick's footsteps and seconds since the instruction (the last two
    /// values [`push_behavior_state`] writes).
    pub fn at(&mut self, footsteps: f32, seconds: f32) {
        self.now = (footsteps, seconds);
    }

    /// Appends the segment code of the current tick: 1 or 0 for whether the seconds since the
    /// last change have reached each of 1..=[`SEGMENT_SECONDS`], then whether the footsteps
    /// since it have reached each of 1..=[`SEGMENT_FOOTSTEPS`].
    pub fn push_code(&self, out: &mut Vec<f32>) {
        let footsteps = self.now.0 - self.changed_at.0;
        let seconds = self.now.1 - self.changed_at.1;
        // Seconds are tick counts / 50: compare with half a tick of slack against rounding.
        let slack = 0.5 / TICKS_PER_SECOND as f32;
        out.extend((1..=SEGMENT_SECONDS).map(|k| f32::from(u8::from(seconds + slack >= k as f32))));
        out.extend(
            (1..=SEGMENT_FOOTSTEPS).map(|k| f32::from(u8::from(footsteps + 0.5 >= k as f32))),
        );
    }

    /// Records the command given at the current tick (x, y, turn class, stop flag): a new
    /// segment starts here when it differs from the previous tick's. A tick with the stop flag
    /// on is not a segment: the finished program keeps the clock of its last part, so that
    /// "finished" stays what that clock says rather than restarting like a new part.
    pub fn observe(&mut self, command: [u8; 4]) {
        if command[3] != 0 {
            return;
        }
        if self.last_command.is_some_and(|last| last != command) {
            self.changed_at = self.now;
        }
        self.last_command = Some(command);
    }
}

/// One recorded demonstration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemoEntry {
    /// The instruction.
    pub instruction: String,
    /// Its category.
    pub category: Category,
    /// First tick in the dataset's arrays.
    pub offset: usize,
    /// Recorded ticks.
    pub length: usize,
    /// The robot fell (the recording stops there).
    pub fell: bool,
    /// The seed it was generated from.
    pub seed: u64,
}

/// `index.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DatasetIndex {
    /// Values per tick in `states.bin`.
    pub state_dim: usize,
    /// Every demonstration.
    pub demos: Vec<DemoEntry>,
    /// The policy that executed them (its provenance).
    pub policy: String,
    /// The transformer whose commands executed the instructions ([`TransformerExecutor`]),
    /// or `None` for the oracle's.
    #[serde(default)]
    pub executed_by: Option<String>,
    /// Generation wall time (s).
    pub wall_seconds: f64,
}

/// A dataset in memory.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The index.
    pub index: DatasetIndex,
    /// `[ticks * STATE_DIM]`.
    pub states: Vec<f32>,
    /// `[ticks * 4]`: x, y, turn class, stop.
    pub targets: Vec<u8>,
    /// Demonstrations per joined set, in order ([`Dataset::concat`]); empty for a single set.
    /// Training splits each set 80:20 on its own, so that adding a set keeps the first set's
    /// test demonstrations.
    pub parts: Vec<usize>,
}

struct Recording {
    entry: DemoEntry,
    states: Vec<f32>,
    targets: Vec<u8>,
}

/// A trained transformer that executes the demonstrations' instructions instead of the
/// oracle, which only labels the ticks (DAgger).
pub struct TransformerExecutor<'a> {
    /// The transformer.
    pub behavior: &'a TrainedBehavior,
    /// The embedding of every instruction it is given ([`instruction_of`] says which).
    pub embeddings: &'a HashMap<String, Vec<f32>>,
    /// What it is (e.g. its folder), recorded in [`DatasetIndex::executed_by`].
    pub name: String,
}

/// Which instructions a set of demonstrations gives.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum InstructionDraw {
    /// Demonstration `k` an instruction of `Category::ALL[k % 3]`, uniformly within it: a
    /// third per category.
    #[default]
    Grammar,
    /// Every demonstration a parallel composition ([`generator::sample_parallel`]), which a
    /// uniform draw of compositions gives 1.3 % of the time: unconstrained ones, which run
    /// for the whole context, are 1 in 13 of them.
    Parallel,
    /// Every demonstration an unconstrained parallel composition
    /// ([`generator::sample_unconstrained_parallel`]).
    UnconstrainedParallel,
}

impl InstructionDraw {
    /// The category of demonstration `k`'s instruction.
    pub fn category(self, k: usize) -> Category {
        match self {
            Self::Grammar => Category::ALL[k % 3],
            Self::Parallel | Self::UnconstrainedParallel => Category::Composition,
        }
    }
}

/// The seed of demonstration `k` of `seed`, its random stream after the instruction was
/// drawn, and the instruction (as `draw` says).
fn demonstration_start(k: usize, seed: u64, draw: InstructionDraw) -> (u64, ChaCha8Rng, String) {
    let demo_seed = seed
        .wrapping_mul(0x2545_f491_4f6c_dd1d)
        .wrapping_add(k as u64);
    let mut rng = ChaCha8Rng::seed_from_u64(demo_seed);
    let instruction = match draw {
        InstructionDraw::Grammar => generator::sample(draw.category(k), &mut rng),
        InstructionDraw::Parallel => generator::sample_parallel(&mut rng),
        InstructionDraw::UnconstrainedParallel => {
            generator::sample_unconstrained_parallel(&mut rng)
        }
    };
    (demo_seed, rng, instruction.to_string())
}

/// The instruction of demonstration `k` of `seed` drawn as `draw` says (what [`generate`] will
/// give it).
pub fn instruction_of(k: usize, seed: u64, draw: InstructionDraw) -> String {
    demonstration_start(k, seed, draw).2
}

fn record_one(
    sim: &mut CassieSim,
    policy: &mut GruPolicy,
    executor: Option<&TransformerExecutor<'_>>,
    k: usize,
    seed: u64,
    draw: InstructionDraw,
) -> Result<Recording, ControlError> {
    let (demo_seed, mut rng, instruction) = demonstration_start(k, seed, draw);
    let category = draw.category(k);
    let program = parse(&instruction).map_err(|e| {
        ControlError::Policy(ilc_policy::PolicyError::InvalidTrainConfig(e.to_string()))
    })?;
    sim.reset(demo_seed)?;
    policy.reset();
    let mut fell = false;
    let mut warmup_command = PRIMITIVES[rng.random_range(0..PRIMITIVES.len())].1;
    for tick in 0..WARMUP_TICKS {
        if tick == WARMUP_TICKS / 2 {
            warmup_command = PRIMITIVES[rng.random_range(0..PRIMITIVES.len())].1;
        }
        let phase = policy.config().phase_at(sim.state().time);
        let targets = policy.act(sim.measured_state(), phase, &warmup_command)?;
        if step_fell(sim, &targets)? {
            fell = true;
            break;
        }
    }
    let mut oracle = Oracle::new(program);
    let mut transformer = match executor {
        Some(executor) if !fell => {
            let embedding = executor
                .embeddings
                .get(&instruction)
                .ok_or_else(|| BehaviorError::MissingEmbedding(instruction.clone()))?;
            Some(InstructionSession::new(executor.behavior, embedding)?)
        }
        _ => None,
    };
    let mut states = Vec::new();
    let mut targets_out = Vec::new();
    let mut finished_for = 0;
    let mut ticks = 0;
    let mut footsteps_since_instruction = 0;
    while !fell && ticks < CONTEXT_TICKS && finished_for < TAIL_TICKS {
        let target = oracle.target();
        let phase = policy.config().phase_at(sim.state().time);
        let state_start = states.len();
        push_behavior_state(
            &mut states,
            sim.measured_state(),
            phase,
            footsteps_since_instruction,
            ticks,
        );
        targets_out.extend([
            target.classes[0],
            target.classes[1],
            target.classes[2],
            u8::from(target.stop),
        ]);
        let command = match transformer.as_mut() {
            Some(session) => {
                let prediction = session.step(&states[state_start..])?;
                command_of(prediction.classes, prediction.stop)
            }
            None => command_of(target.classes, target.stop),
        };
        let setpoints = policy.act(sim.measured_state(), phase, &command)?;
        fell = step_fell(sim, &setpoints)?;
        let footsteps = sim.state().touchdown.iter().filter(|&&t| t).count() as u32;
        oracle.advance(footsteps);
        footsteps_since_instruction += footsteps;
        if target.stop {
            finished_for += 1;
        }
        ticks += 1;
    }
    let length = targets_out.len() / 4;
    Ok(Recording {
        entry: DemoEntry {
            instruction,
            category,
            offset: 0,
            length,
            fell,
            seed: demo_seed,
        },
        states,
        targets: targets_out,
    })
}

fn step_fell(sim: &mut CassieSim, setpoints: &[f64; 10]) -> Result<bool, ControlError> {
    match sim.step(setpoints) {
        Ok(state) => Ok(state.fallen()),
        Err(ilc_sim::SimError::Unstable { .. }) => Ok(true),
        Err(e) => Err(e.into()),
    }
}

/// Generates the demonstrations numbered `numbers` with the policy in `policy_dir`, in that
/// order. Demonstration `k` depends only on `(seed, k, draw)`; with
/// [`InstructionDraw::Grammar`] its category is `Category::ALL[k % 3]`: numbers `0..n` give a
/// third per category, and a later range of one category's numbers adds demonstrations that a
/// larger run with the same seed would hold.
/// The oracle executes the instructions, or `executor`'s transformer does (the start, warm-up
/// and labels are the same; the states are those its commands lead to).
///
/// # Errors
/// Loading, simulator, policy or transformer errors;
/// [`BehaviorError::MissingEmbedding`] for an instruction `executor` has no embedding of.
#[allow(clippy::too_many_arguments)]
pub fn generate(
    model: &CassieModel,
    sim_config: &SimConfig,
    policy_dir: &Path,
    executor: Option<&TransformerExecutor<'_>>,
    numbers: &[usize],
    seed: u64,
    draw: InstructionDraw,
    threads: usize,
    on_done: &(dyn Fn() + Sync),
) -> Result<Dataset, ControlError> {
    let started = std::time::Instant::now();
    let recordings = ilc_sim::parallel::map_indices(
        numbers.len(),
        threads,
        || {
            Ok((
                CassieSim::new(model, sim_config.clone())?,
                GruPolicy::load(policy_dir)?,
            ))
        },
        |(sim, policy), i| {
            let recording = record_one(sim, policy, executor, numbers[i], seed, draw)?;
            on_done();
            Ok(recording)
        },
        || {
            ControlError::Policy(ilc_policy::PolicyError::InvalidTrainConfig(
                "a generation thread panicked".into(),
            ))
        },
    )?;
    let policy = ilc_policy::PolicyConfig::load(&policy_dir.join("policy.json"))?.provenance;
    let mut dataset = Dataset {
        index: DatasetIndex {
            state_dim: STATE_DIM,
            demos: Vec::with_capacity(numbers.len()),
            policy,
            executed_by: executor.map(|e| e.name.clone()),
            wall_seconds: 0.0,
        },
        states: Vec::new(),
        targets: Vec::new(),
        parts: Vec::new(),
    };
    for mut r in recordings {
        r.entry.offset = dataset.targets.len() / 4;
        dataset.states.extend(r.states);
        dataset.targets.extend(r.targets);
        dataset.index.demos.push(r.entry);
    }
    dataset.index.wall_seconds = started.elapsed().as_secs_f64();
    Ok(dataset)
}

impl Dataset {
    /// One dataset of the demonstrations of `parts`, in order (e.g. a generated set and a later
    /// range of one category's numbers).
    ///
    /// # Errors
    /// `InvalidInput` when `parts` is empty or the parts were made by different policies (train
    /// on one policy's demonstrations) or with different state sizes.
    pub fn concat(parts: Vec<Self>) -> std::io::Result<Self> {
        let invalid =
            |message: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, message);
        let mut parts = parts.into_iter();
        let mut whole = parts
            .next()
            .ok_or_else(|| invalid("no demonstrations to join".into()))?;
        whole.parts = whole.part_sizes();
        for part in parts {
            if part.index.policy != whole.index.policy
                || part.index.state_dim != whole.index.state_dim
            {
                return Err(invalid(format!(
                    "demonstrations of different policies or state sizes ({:?}, {} values, against {:?}, {}): join only one policy's",
                    part.index.policy,
                    part.index.state_dim,
                    whole.index.policy,
                    whole.index.state_dim
                )));
            }
            let offset = whole.targets.len() / 4;
            whole.parts.extend(part.part_sizes());
            whole
                .index
                .demos
                .extend(part.index.demos.into_iter().map(|demo| DemoEntry {
                    offset: demo.offset + offset,
                    ..demo
                }));
            whole.index.wall_seconds += part.index.wall_seconds;
            whole.states.extend(part.states);
            whole.targets.extend(part.targets);
        }
        Ok(whole)
    }

    /// Demonstrations per joined set ([`Dataset::parts`], with any demonstrations it does not
    /// count as one more set).
    pub fn part_sizes(&self) -> Vec<usize> {
        let mut sizes = self.parts.clone();
        let counted: usize = sizes.iter().sum();
        if counted < self.index.demos.len() {
            sizes.push(self.index.demos.len() - counted);
        }
        sizes
    }

    /// The demonstration indices of each joined set.
    pub fn part_ranges(&self) -> Vec<std::ops::Range<usize>> {
        let mut start = 0;
        self.part_sizes()
            .into_iter()
            .map(|size| {
                let end = (start + size).min(self.index.demos.len());
                let range = start.min(end)..end;
                start = end;
                range
            })
            .collect()
    }

    /// The demonstrations `keep` accepts, in their order, with their ticks: e.g. one category,
    /// or the instructions that count seconds, for an experiment on one kind of command.
    pub fn subset(&self, keep: impl Fn(&DemoEntry) -> bool) -> Self {
        let mut subset = Self {
            index: DatasetIndex {
                demos: Vec::new(),
                ..self.index.clone()
            },
            states: Vec::new(),
            targets: Vec::new(),
            parts: Vec::new(),
        };
        let ranges = self.part_ranges();
        if ranges.len() > 1 {
            subset.parts = ranges
                .iter()
                .map(|r| {
                    self.index.demos[r.clone()]
                        .iter()
                        .filter(|d| keep(d))
                        .count()
                })
                .collect();
        }
        let dim = self.index.state_dim;
        for demo in self.index.demos.iter().filter(|d| keep(d)) {
            let ticks = demo.offset..demo.offset + demo.length;
            subset.index.demos.push(DemoEntry {
                offset: subset.targets.len() / 4,
                ..demo.clone()
            });
            subset
                .states
                .extend_from_slice(&self.states[ticks.start * dim..ticks.end * dim]);
            subset
                .targets
                .extend_from_slice(&self.targets[ticks.start * 4..ticks.end * 4]);
        }
        subset
    }

    /// Writes the dataset into `dir` (each file atomically).
    ///
    /// # Errors
    /// I/O errors.
    pub fn save(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let write = |name: &str, bytes: &[u8]| {
            let path = dir.join(name);
            let tmp = path.with_extension("tmp");
            std::fs::write(&tmp, bytes)?;
            std::fs::rename(&tmp, &path)
        };
        let states: Vec<u8> = self.states.iter().flat_map(|v| v.to_le_bytes()).collect();
        write("states.bin", &states)?;
        write("targets.bin", &self.targets)?;
        write(
            "index.json",
            serde_json::to_string_pretty(&self.index)
                .map_err(std::io::Error::other)?
                .as_bytes(),
        )
    }

    /// Reads a dataset written by [`Dataset::save`], checking that the files agree.
    ///
    /// # Errors
    /// I/O errors, or `InvalidData` when the files are inconsistent.
    pub fn load(dir: &Path) -> std::io::Result<Self> {
        let index: DatasetIndex =
            serde_json::from_str(&std::fs::read_to_string(dir.join("index.json"))?)
                .map_err(std::io::Error::other)?;
        let raw = std::fs::read(dir.join("states.bin"))?;
        let targets = std::fs::read(dir.join("targets.bin"))?;
        let ticks: usize = index.demos.iter().map(|d| d.length).sum();
        if raw.len() != ticks * index.state_dim * 4
            || targets.len() != ticks * 4
            || index.state_dim != STATE_DIM
        {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{}: files do not match index.json ({ticks} ticks); regenerate the dataset",
                    dir.display()
                ),
            ));
        }
        let states = raw
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        Ok(Self {
            index,
            states,
            targets,
            parts: Vec::new(),
        })
    }
}
