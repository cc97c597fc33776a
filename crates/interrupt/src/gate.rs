//! The mitigation strategy of the paper as a protocol [`Gate`]: on a new instruction, classify
//! (current state, its embedding); stable -> switch now; unstable -> keep executing the previous
//! command and re-classify at every tick with the current state. (An instruction that arrives
//! while one is pending replaces it; the protocol counts the replaced one as ignored.)
//!
//! Three options beyond the paper:
//! - a deferred instruction switches only once the detector has judged it stable on several
//!   consecutive ticks: re-classifying a risky switch at every tick otherwise lets it through at
//!   the first tick whose score happens to dip below the threshold;
//! - a detour: while a risky instruction waits, the robot runs a detour instruction (e.g.
//!   "stop", stepping in place) when the detector judges switching to that one stable. Keeping
//!   the previous command keeps the robot in the state that made the switch risky (running
//!   when told to walk backward); stepping in place leaves it, so the pending instruction
//!   becomes safe sooner instead of waiting to be replaced;
//! - a gentle switch: a risky instruction switches at once, but the command sent to the policy
//!   approaches its commands at bounded acceleration ([`GateDecision::SwitchGently`]). Nothing
//!   waits, so nothing is ignored; a risky switch is made slowly instead of later;
//! - a monitor: after the switch the detector keeps judging the running instruction at every
//!   tick with the current state, as its training data labels every tick from an instruction to
//!   the fall ([`crate::dataset`]); once it judges the instruction risky, every later change of
//!   its commands is made gently ([`Gate::monitor`]). A switch judged stable can still lead to
//!   a fall seconds later, when the instruction's own program changes command (from running
//!   to stopping, say). Optionally it watches a protocol episode's first instruction too,
//!   which starts without the gate.

use ilc_behavior::controller::GentleBounds;
use ilc_behavior::demonstrations::{ROBOT_STATE_DIM, push_robot_state};
use ilc_eval::{Gate, GateDecision};
use ilc_language::Pooling;
use ilc_sim::CassieState;

use crate::classifier::{Detector, DetectorError, InstructionCode};

/// The detector and how it decides.
struct Judge {
    detector: Detector,
    threshold: f32,
    /// The detector was trained on mean-pooled embeddings and is given order-aware ones: it
    /// reads their mean block ([`Pooling::mean_block`]).
    reads_mean_blocks: bool,
    /// The state features.
    scratch: Vec<f32>,
    /// The last instruction judged, by its embedding as given, and its code: the monitor asks
    /// about the same instruction at every tick.
    last_code: Option<(Vec<f32>, InstructionCode)>,
}

/// The detector-gated switch.
pub struct DetectorGate {
    judge: Judge,
    release_ticks: u32,
    /// The embedding of the detour instruction, if any.
    detour: Option<Vec<f32>>,
    /// The detour was proposed while the pending instruction waits (the robot runs it: no
    /// need to judge it again until the next instruction).
    detour_proposed: bool,
    /// Consecutive ticks the pending, deferred instruction has been judged stable.
    stable_streak: u32,
    /// The bounds of a gentle switch, if risky instructions switch gently instead of waiting.
    gentle: Option<GentleBounds>,
    /// The monitor's threshold on P(unstable) and the bounds it makes an instruction take up
    /// its commands within, if it watches running instructions.
    monitor: Option<(f32, GentleBounds)>,
    /// The monitor also watches a protocol episode's first instruction.
    monitor_first: bool,
}

impl DetectorGate {
    /// A gate deferring while `P(unstable) >= threshold`, as in the paper.
    pub fn new(detector: Detector, threshold: f32) -> Self {
        Self {
            judge: Judge {
                detector,
                threshold,
                reads_mean_blocks: false,
                scratch: Vec::with_capacity(ROBOT_STATE_DIM),
                last_code: None,
            },
            release_ticks: 1,
            detour: None,
            detour_proposed: false,
            stable_streak: 0,
            gentle: None,
            monitor: None,
            monitor_first: false,
        }
    }

    /// The same gate for instruction embeddings of order-aware pooling
    /// ([`Pooling::MeanAndHalfDifference`]) when the detector was trained on the same model's
    /// mean pooling: it judges each instruction by the embedding's mean block.
    pub fn reading_mean_blocks(mut self) -> Self {
        self.judge.reads_mean_blocks = true;
        self
    }

    /// The same gate releasing a deferred instruction only after `release_ticks` consecutive
    /// ticks judged stable (1, or 0: the paper's rule, at the first such tick). An instruction
    /// judged stable on arrival still switches at once.
    pub fn with_release_ticks(self, release_ticks: u32) -> Self {
        Self {
            release_ticks: release_ticks.max(1),
            ..self
        }
    }

    /// The same gate running the instruction with embedding `detour` (e.g. "stop") while a
    /// risky instruction waits, whenever the detector judges switching to the detour stable.
    pub fn with_detour(self, detour: Vec<f32>) -> Self {
        Self {
            detour: Some(detour),
            ..self
        }
    }

    /// The same gate switching a risky instruction at once but gently, its commands approached
    /// within `bounds`, instead of deferring it. Release ticks and detour then never apply: no
    /// instruction waits. Bounds a controller cannot take up make it refuse the switch
    /// (`ControlError::InvalidTransition`; [`GentleBounds::check`] says so beforehand).
    pub fn with_gentle_switch(self, bounds: GentleBounds) -> Self {
        Self {
            gentle: Some(bounds),
            ..self
        }
    }

    /// The same gate watching every instruction it let switch: at each tick after the switch,
    /// once `P(unstable) >= threshold` for the running instruction in the current state, every
    /// later change of its commands is approached within `bounds` up to the next instruction.
    /// Bounds a controller cannot take up make it refuse them (`ControlError::InvalidTransition`).
    pub fn with_monitor(self, threshold: f32, bounds: GentleBounds) -> Self {
        Self {
            monitor: Some((threshold, bounds)),
            ..self
        }
    }

    /// The same gate's monitor (if it has one, [`DetectorGate::with_monitor`]) also watching
    /// an instruction that starts without the gate, a protocol episode's first, from its first
    /// tick: the robot can fall on its first instruction alone, before any interruption.
    pub fn monitoring_first_instructions(self) -> Self {
        Self {
            monitor_first: true,
            ..self
        }
    }

    /// What a risky instruction does: switch gently, or wait, on the detour when switching to
    /// it is judged stable.
    fn defer(&mut self, state: &CassieState, phase: f64) -> GateDecision {
        self.stable_streak = 0;
        if let Some(bounds) = self.gentle {
            return GateDecision::SwitchGently(bounds);
        }
        match &self.detour {
            Some(detour) if !self.detour_proposed && self.judge.stable(state, phase, detour) => {
                self.detour_proposed = true;
                GateDecision::Detour(detour.clone())
            }
            _ => GateDecision::Wait,
        }
    }
}

impl Judge {
    /// Whether the detector judges switching to the instruction with `embedding` stable
    /// (`P(unstable) < threshold`) in `state` at gait `phase`.
    fn stable(&mut self, state: &CassieState, phase: f64, embedding: &[f32]) -> bool {
        self.stable_below(self.threshold, state, phase, embedding)
    }

    /// Whether `P(unstable) < threshold` for the instruction with `embedding` in `state` at
    /// gait `phase`.
    fn stable_below(
        &mut self,
        threshold: f32,
        state: &CassieState,
        phase: f64,
        embedding: &[f32],
    ) -> bool {
        self.scratch.clear();
        push_robot_state(&mut self.scratch, state, phase);
        match self
            .code(embedding)
            .and_then(|code| self.detector.probability_of_code(&code, &self.scratch))
        {
            Ok(p) => p < threshold,
            // A detector that cannot judge must not block commands forever.
            Err(_) => true,
        }
    }
}

impl Judge {
    /// The detector's code of the instruction with `embedding` (of its mean block when it
    /// reads mean blocks), computed again only for another instruction than the last one.
    fn code(&mut self, embedding: &[f32]) -> Result<InstructionCode, DetectorError> {
        if let Some((last, code)) = &self.last_code
            && last.as_slice() == embedding
        {
            return Ok(code.clone());
        }
        let code = if self.reads_mean_blocks {
            self.detector
                .instruction_code(&Pooling::mean_block(embedding))?
        } else {
            self.detector.instruction_code(embedding)?
        };
        self.last_code = Some((embedding.to_vec(), code.clone()));
        Ok(code)
    }
}

impl Gate for DetectorGate {
    fn decide(
        &mut self,
        state: &CassieState,
        phase: f64,
        embedding: &[f32],
        waited_ticks: u32,
    ) -> GateDecision {
        if waited_ticks == 0 {
            self.stable_streak = 0;
            self.detour_proposed = false;
        }
        let stable = self.judge.stable(state, phase, embedding);
        if !stable {
            return self.defer(state, phase);
        }
        if waited_ticks == 0 {
            return GateDecision::Switch;
        }
        self.stable_streak += 1;
        if self.stable_streak >= self.release_ticks {
            GateDecision::Switch
        } else {
            GateDecision::Wait
        }
    }

    fn monitor(
        &mut self,
        state: &CassieState,
        phase: f64,
        embedding: &[f32],
        _ticks: u32,
    ) -> Option<GentleBounds> {
        let (threshold, bounds) = self.monitor?;
        (!self.judge.stable_below(threshold, state, phase, embedding)).then_some(bounds)
    }

    fn watches_first_instruction(&self) -> bool {
        self.monitor.is_some() && self.monitor_first
    }
}
