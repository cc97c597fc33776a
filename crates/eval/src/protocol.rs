//! One interruption episode.

use ilc_behavior::controller::{ControlError, GentleBounds, TickReport, Transition};
use ilc_behavior::demonstrations::{ROBOT_STATE_DIM, push_robot_state};
use ilc_behavior::{Oracle, generator, parse};
use ilc_language::Embedder;
use ilc_sim::{CassieSim, CassieState, RobotSim};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::EvalError;
use crate::adversarial::{most_conflicting, phrase};

/// Uninterrupted time after the first instruction (s).
pub const WARMUP_SECONDS: f64 = 2.0;
/// Time after the last interruption that makes an episode a success (s).
pub const SETTLE_SECONDS: f64 = 3.0;

/// Where interruptions come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform over all instructions of the grammar, all three categories.
    Random,
    /// With probability 0.5 random; otherwise a random phrasing of the most conflicting behavior.
    Adversarial,
}

impl Distribution {
    /// Its name in results and file names: "random" or "adversarial".
    pub fn name(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Adversarial => "adversarial",
        }
    }
}

/// A mitigation strategy's answer about a pending instruction.
#[derive(Debug, Clone, PartialEq)]
pub enum GateDecision {
    /// Switch to it now.
    Switch,
    /// Switch to it now, its commands approached gently ([`Transition::Gentle`] within these
    /// bounds). Beyond the paper.
    SwitchGently(GentleBounds),
    /// Keep the current command and ask again next tick.
    Wait,
    /// Keep it pending and ask again next tick, but meanwhile run the instruction with this
    /// embedding (a detour, e.g. "stop": step in place until the switch is safe). The robot
    /// switches to the detour once; while it runs, a repeated `Detour` is a [`Self::Wait`].
    Detour(Vec<f32>),
    /// Drop it.
    Drop,
}

/// A mitigation strategy, asked at each new instruction and at each tick while one is pending.
pub trait Gate {
    /// Decide about the pending instruction with embedding `embedding`, waited `waited_ticks`
    /// so far, in the measured `state` at gait `phase`.
    fn decide(
        &mut self,
        state: &CassieState,
        phase: f64,
        embedding: &[f32],
        waited_ticks: u32,
    ) -> GateDecision;

    /// Asked at every tick while an instruction it let switch runs and nothing is pending,
    /// `ticks` after the switch, in the measured `state` at gait `phase`: `Some(bounds)` makes
    /// every change of that instruction's commands from now on gentle, within `bounds`, up to
    /// the next instruction. Once an instruction is made gentle it is not asked about again.
    /// Beyond the paper; by default never.
    fn monitor(
        &mut self,
        state: &CassieState,
        phase: f64,
        embedding: &[f32],
        ticks: u32,
    ) -> Option<GentleBounds> {
        let _ = (state, phase, embedding, ticks);
        None
    }

    /// Whether [`Gate::monitor`] also watches an instruction that started without the gate
    /// (a protocol episode's first, [`Interrupter::watch`]), from its first tick. Beyond the
    /// paper; by default not.
    fn watches_first_instruction(&self) -> bool {
        false
    }
}

/// A reference [`Gate`], not a mitigation: it drops every interruption, so the robot executes
/// its first instruction for the whole episode. Paired with the same episodes ungated, its
/// falls say how many of them the interruptions caused at all, which bounds what deferring or
/// dropping them can gain.
#[derive(Debug, Clone, Copy, Default)]
pub struct DropEveryInterruption;

impl Gate for DropEveryInterruption {
    fn decide(&mut self, _: &CassieState, _: f64, _: &[f32], _: u32) -> GateDecision {
        GateDecision::Drop
    }
}

/// One (distribution, frequency, count) setting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Interruption distribution.
    pub distribution: Distribution,
    /// Interruptions per second.
    pub frequency: f64,
    /// Number of interruptions.
    pub interruptions: u32,
}

impl Cell {
    /// The same setting as `other` (frequencies equal to 1e-9, as read back from JSON).
    pub fn same_as(&self, other: &Cell) -> bool {
        (self.distribution, self.interruptions) == (other.distribution, other.interruptions)
            && (self.frequency - other.frequency).abs() < 1e-9
    }
}

/// What happened to one interruption.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InterruptionRecord {
    /// Arrival time (s since the episode start).
    pub time: f64,
    /// The instruction.
    pub text: String,
    /// Ticks it waited before switching; `None` if it was ignored.
    pub delay_ticks: Option<u32>,
    /// It switched gently ([`GateDecision::SwitchGently`]).
    #[serde(default)]
    pub gentle: bool,
    /// Ticks its gentle transition held the command sent short of the transformer's.
    #[serde(default)]
    pub gentle_ticks: u32,
    /// Ticks after its switch at which the gate's monitor ([`Gate::monitor`]) made its
    /// commands gentle, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub made_gentle_after_ticks: Option<u32>,
}

fn is_zero(ticks: &u32) -> bool {
    *ticks == 0
}

/// One tick of a recorded episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// Tick since the episode start.
    pub tick: u32,
    /// The robot state of the measured state (`ROBOT_STATE_DIM` values), as the detector reads it.
    pub state: Vec<f32>,
    /// Index into the episode's instructions of the active one (0 = the first instruction).
    pub active: usize,
    /// Tick at which the active instruction took effect.
    pub onset: u32,
    /// Commanded (x, y, turn).
    pub command: [f64; 3],
}

/// The outcome of one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// The robot fell.
    pub failed: bool,
    /// When (s).
    pub fall_time: Option<f64>,
    /// Simulated duration of the episode (s).
    pub seconds: f64,
    /// The first instruction.
    pub first_instruction: String,
    /// The tick (since the episode's start) at which the gate's monitor made the first
    /// instruction's commands gentle, if it watched it ([`Gate::watches_first_instruction`])
    /// and did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_made_gentle_at_tick: Option<u32>,
    /// Ticks a gentle transition held the first instruction's command short of the
    /// transformer's.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub first_gentle_ticks: u32,
    /// Every interruption.
    pub interruptions: Vec<InterruptionRecord>,
    /// Per-tick recording, when asked for.
    pub ticks: Vec<TickRecord>,
}

/// What [`Interrupter::resolve`] did with the pending instruction (or the running one) this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Resolution {
    /// The controller switched to instruction `index` after deferring it `waited` ticks.
    Switched {
        /// The caller's index of the instruction.
        index: usize,
        /// Ticks it was deferred.
        waited: u32,
        /// Its commands are approached gently ([`GateDecision::SwitchGently`]).
        gentle: bool,
    },
    /// Instruction `index` is still deferred, `waited` ticks so far.
    Deferred {
        /// The caller's index of the instruction.
        index: usize,
        /// Ticks it has been deferred.
        waited: u32,
    },
    /// The gate dropped instruction `index`.
    Dropped {
        /// The caller's index of the instruction.
        index: usize,
    },
    /// The gate's monitor ([`Gate::monitor`]) asks for instruction `index`, running for
    /// `after_ticks` ticks, to take up every change of its commands from now on within
    /// `bounds`; the caller tells the controller (e.g. `LanguageLanes::keep_gentle`).
    MadeGentle {
        /// The caller's index of the instruction.
        index: usize,
        /// Ticks since its switch.
        after_ticks: u32,
        /// The bounds.
        bounds: GentleBounds,
    },
}

/// The interruption mechanism of one robot, shared by the protocol and the live demo: at most
/// one pending instruction, offered to the [`Gate`] (or switched to at once without one) at
/// every tick until it switches or is dropped. A new instruction that arrives while one is
/// pending replaces it.
#[derive(Debug, Default)]
pub struct Interrupter {
    pending: Option<(usize, Vec<f32>, u32)>,
    /// The robot runs a gate's detour instead of the last instruction that switched.
    detouring: bool,
    /// The instruction that switched last, while the gate's monitor may still make it gentle:
    /// its index, embedding and ticks since the switch.
    monitored: Option<(usize, Vec<f32>, u32)>,
}

impl Interrupter {
    /// Makes instruction `index` (the caller's numbering) with `embedding` pending; returns the
    /// index of the pending instruction it replaced, which will never run.
    pub fn offer(&mut self, index: usize, embedding: Vec<f32>) -> Option<usize> {
        self.pending
            .replace((index, embedding, 0))
            .map(|(replaced, _, _)| replaced)
    }

    /// Whether an instruction is pending.
    pub fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// The robot runs instruction `index` with `embedding`, which started without the gate (a
    /// protocol episode's first): from the next [`Interrupter::resolve`] on, the gate's monitor
    /// watches it as it watches an instruction the gate let switch.
    pub fn watch(&mut self, index: usize, embedding: Vec<f32>) {
        self.monitored = Some((index, embedding, 0));
    }

    /// The robot was reset (it runs no instruction, so no detour either).
    pub fn robot_reset(&mut self) {
        self.detouring = false;
        self.monitored = None;
    }

    /// Asks `gate` about the pending instruction (before this tick's step) in the measured
    /// `state` at gait `phase`, and when allowed switches the robot to it through `switch`
    /// (given the instruction's embedding and how to take it up), or to the gate's detour while
    /// it waits. With nothing pending it asks the gate's monitor about the instruction running
    /// ([`Resolution::MadeGentle`]); `None` when nothing was decided.
    ///
    /// # Errors
    /// What `switch` returns (e.g. an embedding that does not fit the transformer).
    pub fn resolve(
        &mut self,
        gate: Option<&mut (dyn Gate + '_)>,
        state: &CassieState,
        phase: f64,
        switch: impl FnOnce(&[f32], Transition) -> Result<(), ControlError>,
    ) -> Result<Option<Resolution>, EvalError> {
        let Some((index, embedding, waited)) = self.pending.take() else {
            return Ok(gate.and_then(|g| self.monitor(g, state, phase)));
        };
        let decision = match gate {
            None => GateDecision::Switch,
            Some(g) => g.decide(state, phase, &embedding, waited),
        };
        Ok(Some(match decision {
            GateDecision::Switch | GateDecision::SwitchGently(_) => {
                let transition = match decision {
                    GateDecision::SwitchGently(bounds) => Transition::Gentle(bounds),
                    _ => Transition::Immediate,
                };
                switch(&embedding, transition)?;
                self.detouring = false;
                self.monitored = Some((index, embedding, 0));
                Resolution::Switched {
                    index,
                    waited,
                    gentle: transition != Transition::Immediate,
                }
            }
            GateDecision::Detour(detour) if !self.detouring => {
                switch(&detour, Transition::Immediate)?;
                self.detouring = true;
                self.monitored = None;
                self.pending = Some((index, embedding, waited + 1));
                Resolution::Deferred {
                    index,
                    waited: waited + 1,
                }
            }
            GateDecision::Wait | GateDecision::Detour(_) => {
                self.pending = Some((index, embedding, waited + 1));
                Resolution::Deferred {
                    index,
                    waited: waited + 1,
                }
            }
            GateDecision::Drop => Resolution::Dropped { index },
        }))
    }

    /// One tick of the gate's monitor on the instruction running, if it is still watched.
    fn monitor(
        &mut self,
        gate: &mut dyn Gate,
        state: &CassieState,
        phase: f64,
    ) -> Option<Resolution> {
        let (index, embedding, ticks) = self.monitored.as_mut()?;
        *ticks += 1;
        let bounds = gate.monitor(state, phase, embedding, *ticks)?;
        let resolution = Resolution::MadeGentle {
            index: *index,
            after_ticks: *ticks,
            bounds,
        };
        self.monitored = None;
        Some(resolution)
    }
}

fn draw(distribution: Distribution, current: [u8; 3], rng: &mut ChaCha8Rng) -> String {
    if distribution == Distribution::Adversarial
        && rng.random::<bool>()
        && let Some(text) = phrase(most_conflicting(current), rng)
    {
        return text;
    }
    generator::sample_any(rng).to_string()
}

/// One protocol episode in progress: its schedule of interruptions, the oracle of the active
/// instruction, the gate's bookkeeping and the optional recording, independent of how its
/// robot is stepped (the grid steps many in lockstep, see [`crate::grid::run_episodes`]).
///
/// Per tick the caller runs [`Episode::before_tick`], steps the robot, then
/// [`Episode::after_tick`] until it says the episode is over, and takes the outcome with
/// [`Episode::finish`].
pub struct Episode {
    distribution: Distribution,
    rng: ChaCha8Rng,
    oracle: Oracle,
    arrival: Vec<u32>,
    end: u32,
    tick: u32,
    first: String,
    /// The first instruction's embedding, until the first tick asks the gate whether its
    /// monitor watches it.
    first_embedding: Option<Vec<f32>>,
    first_made_gentle_at_tick: Option<u32>,
    first_gentle_ticks: u32,
    interruptions: Vec<InterruptionRecord>,
    /// Numbers instructions as [`TickRecord::active`] does: 0 the first, i + 1 interruption i.
    interrupter: Interrupter,
    active: usize,
    onset: u32,
    record: bool,
    pending_state: Option<Vec<f32>>,
    ticks: Vec<TickRecord>,
    fall_time: Option<f64>,
    dt: f64,
}

fn parse_program(text: &str) -> Result<ilc_behavior::Program, EvalError> {
    parse(text).map_err(|e| EvalError::InvalidArgument(e.to_string()))
}

impl Episode {
    /// Starts episode `seed` of `cell` on `sim` (reset to the episode's start); returns it and
    /// the embedding of its first instruction, which the caller gives the robot (with fresh
    /// controller memory) before the first tick. `record` keeps per-tick records.
    ///
    /// # Errors
    /// [`EvalError::InvalidArgument`] for f <= 0 or n = 0; simulator and embedding errors.
    pub fn start(
        sim: &mut CassieSim,
        embedder: &dyn Embedder,
        cell: Cell,
        seed: u64,
        record: bool,
    ) -> Result<(Self, Vec<f32>), EvalError> {
        if cell.frequency.is_nan() || cell.frequency <= 0.0 || cell.interruptions == 0 {
            return Err(EvalError::InvalidArgument(format!(
                "frequency {} must be > 0 and interruptions {} >= 1",
                cell.frequency, cell.interruptions
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        sim.reset(seed)?;
        let dt = sim.control_dt();
        let first = generator::sample_any(&mut rng).to_string();
        let embedding = embedder.embed(&first)?;
        let oracle = Oracle::new(parse_program(&first)?);
        let arrival: Vec<u32> = (0..cell.interruptions)
            .map(|j| ((WARMUP_SECONDS + j as f64 / cell.frequency) / dt).round() as u32)
            .collect();
        let end = arrival[arrival.len() - 1] + (SETTLE_SECONDS / dt).round() as u32;
        Ok((
            Self {
                distribution: cell.distribution,
                rng,
                oracle,
                arrival,
                end,
                tick: 0,
                first,
                first_embedding: Some(embedding.clone()),
                first_made_gentle_at_tick: None,
                first_gentle_ticks: 0,
                interruptions: Vec::new(),
                interrupter: Interrupter::default(),
                active: 0,
                onset: 0,
                record,
                pending_state: None,
                ticks: Vec::new(),
                fall_time: None,
                dt,
            },
            embedding,
        ))
    }

    /// Before this tick's step: issues the interruption due now, offers the pending one to
    /// `gate` (every interruption switches at once without one) and records the state. `sim`
    /// is the episode's robot, at gait `phase`; `switch` gives the robot a new instruction's
    /// embedding and how to take it up. Returns the bounds within which the robot's running
    /// instruction takes up its commands from now on, when the gate's monitor asks for them
    /// ([`Gate::monitor`]; the caller tells the controller, `LanguageLanes::keep_gentle`).
    ///
    /// # Errors
    /// Embedding errors, and what `switch` returns.
    pub fn before_tick(
        &mut self,
        sim: &CassieSim,
        phase: f64,
        embedder: &dyn Embedder,
        gate: Option<&mut (dyn Gate + '_)>,
        switch: impl FnOnce(&[f32], Transition) -> Result<(), ControlError>,
    ) -> Result<Option<GentleBounds>, EvalError> {
        let tick = self.tick;
        if self.arrival.contains(&tick) {
            let text = draw(
                self.distribution,
                self.oracle.target().classes,
                &mut self.rng,
            );
            let embedding = embedder.embed(&text)?;
            self.interruptions.push(InterruptionRecord {
                time: tick as f64 * self.dt,
                text,
                delay_ticks: None,
                gentle: false,
                gentle_ticks: 0,
                made_gentle_after_ticks: None,
            });
            self.interrupter.offer(self.interruptions.len(), embedding);
        }
        if let Some(first) = self.first_embedding.take()
            && gate
                .as_deref()
                .is_some_and(|g| g.watches_first_instruction())
        {
            self.interrupter.watch(0, first);
        }
        let mut keep_gentle = None;
        match self
            .interrupter
            .resolve(gate, sim.measured_state(), phase, switch)?
        {
            Some(Resolution::Switched {
                index,
                waited,
                gentle,
            }) => {
                let record = &mut self.interruptions[index - 1];
                record.delay_ticks = Some(waited);
                record.gentle = gentle;
                self.oracle = Oracle::new(parse_program(&record.text)?);
                self.active = index;
                self.onset = tick;
            }
            Some(Resolution::MadeGentle {
                index,
                after_ticks,
                bounds,
            }) => {
                match index.checked_sub(1) {
                    Some(i) => self.interruptions[i].made_gentle_after_ticks = Some(after_ticks),
                    None => self.first_made_gentle_at_tick = Some(tick),
                }
                keep_gentle = Some(bounds);
            }
            _ => {}
        }
        self.pending_state = self.record.then(|| {
            let mut v = Vec::with_capacity(ROBOT_STATE_DIM);
            push_robot_state(&mut v, sim.measured_state(), phase);
            v
        });
        Ok(keep_gentle)
    }

    /// After this tick's step (`report`, `sim` the robot after it); whether the episode is
    /// over (a fall, or the settling time after the last interruption has passed).
    pub fn after_tick(&mut self, report: &TickReport, sim: &CassieSim) -> bool {
        let tick = self.tick;
        self.oracle
            .advance(sim.state().touchdown.iter().filter(|&&t| t).count() as u32);
        if report.gentle {
            match self.active.checked_sub(1) {
                Some(i) => self.interruptions[i].gentle_ticks += 1,
                None => self.first_gentle_ticks += 1,
            }
        }
        if let Some(state) = self.pending_state.take() {
            let c = report.command;
            self.ticks.push(TickRecord {
                tick,
                state,
                active: self.active,
                onset: self.onset,
                command: [c.x_velocity, c.y_velocity, c.turn_rate],
            });
        }
        self.tick += 1;
        if report.fell {
            self.fall_time = Some(self.tick as f64 * self.dt);
        }
        report.fell || self.tick >= self.end
    }

    /// The outcome.
    pub fn finish(self) -> EpisodeOutcome {
        EpisodeOutcome {
            failed: self.fall_time.is_some(),
            fall_time: self.fall_time,
            seconds: self.fall_time.unwrap_or(self.end as f64 * self.dt),
            first_instruction: self.first,
            first_made_gentle_at_tick: self.first_made_gentle_at_tick,
            first_gentle_ticks: self.first_gentle_ticks,
            interruptions: self.interruptions,
            ticks: self.ticks,
        }
    }
}
