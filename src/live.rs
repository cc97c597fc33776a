//! A live language-control session of one simulated Cassie, the core of the `demo` example:
//! instructions arrive at any tick (typed on stdin, or from a script), are checked and embedded,
//! become interruptions that a [`Gate`] may defer, and everything that happens is recorded into
//! a [`Timeline`] (serialised as the run's `timeline.json`).
//!
//! The session never embeds: the caller hands it each instruction's embedding when ready
//! ([`LiveSession::embedded`]), so a live caller embeds off the control thread
//! ([`EmbeddingWorker`]) while a scripted caller embeds synchronously for reproducibility.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use ilc_behavior::controller::{ControlError, LanguageController};
use ilc_behavior::grammar::Primitive;
use ilc_eval::{EvalError, Gate, Interrupter, Resolution};
use ilc_language::{Embedder, LanguageError};
use ilc_policy::{GruPolicy, PolicyError};
use ilc_sim::{CassieSim, RobotSim, SimError};
use serde::{Deserialize, Serialize};

use crate::stack::LoadedStack;

/// Longest instruction accepted (characters); the behavior transformer was trained on short
/// commands and the embedder truncates at 256 tokens.
pub const MAX_INSTRUCTION_CHARS: usize = 200;

/// Cosine similarity to the nearest primitive phrasing below which an instruction is refused as
/// not a locomotion command. Measured with all-MiniLM-L6-v2: the 40 dev paraphrases score 0.33
/// ("strafe right please") to 0.94, unrelated requests 0.09 ("what is the capital of France")
/// to 0.30 ("fly to the moon"); other body actions ("jump", "sit down") score 0.45 to 0.49 and
/// pass, so the check refuses off-topic text, not every non-locomotion verb. `tests/live.rs`
/// checks both sides.
pub const RELEVANCE_THRESHOLD: f32 = 0.30;

/// Errors of a live session.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LiveError {
    /// A controlled tick failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The interruption mechanism failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The simulator could not be built or reset.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The locomotion policy could not be loaded.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The instruction checker could not embed its references.
    #[error("embedding the reference instructions: {0}")]
    Language(#[from] LanguageError),
}

/// Why an instruction was refused (it changes nothing).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// Nothing but whitespace.
    #[error("empty instruction: type a locomotion command such as \"walk forward\"")]
    Empty,
    /// Longer than [`MAX_INSTRUCTION_CHARS`].
    #[error(
        "instruction too long ({chars} characters, at most {MAX_INSTRUCTION_CHARS}): say it in a short sentence"
    )]
    TooLong {
        /// Its length.
        chars: usize,
    },
    /// Too far from every locomotion command.
    #[error(
        "not a locomotion command (closest known: \"{nearest}\", similarity {similarity:.2} < {RELEVANCE_THRESHOLD}): try e.g. \"walk forward\", \"turn left\", \"stop\""
    )]
    NotLocomotion {
        /// The most similar primitive phrasing.
        nearest: String,
        /// Its cosine similarity.
        similarity: f32,
    },
    /// The embedder failed on it.
    #[error("could not embed the instruction: {0}")]
    Embedding(String),
}

/// Checks instructions before they may interrupt: length, and semantic relevance measured as
/// the cosine similarity of the embedding to the nearest phrasing of the 8 primitives.
pub struct InstructionCheck {
    references: Vec<(&'static str, Vec<f32>)>,
}

impl InstructionCheck {
    /// Embeds the primitive phrasings with `embedder` (the one the session uses).
    ///
    /// # Errors
    /// Embedding errors.
    pub fn new(embedder: &dyn Embedder) -> Result<Self, LanguageError> {
        let references = Primitive::ALL
            .iter()
            .flat_map(|p| p.phrasings().iter())
            .map(|&text| Ok((text, embedder.embed(text)?)))
            .collect::<Result<_, LanguageError>>()?;
        Ok(Self { references })
    }

    /// The trimmed instruction, or why it is refused before embedding.
    ///
    /// # Errors
    /// [`Refusal::Empty`], [`Refusal::TooLong`].
    pub fn check_text(text: &str) -> Result<&str, Refusal> {
        let text = text.trim();
        let chars = text.chars().count();
        if chars == 0 {
            Err(Refusal::Empty)
        } else if chars > MAX_INSTRUCTION_CHARS {
            Err(Refusal::TooLong { chars })
        } else {
            Ok(text)
        }
    }

    /// The nearest primitive phrasing and its cosine similarity to `embedding` (unit norm).
    pub fn nearest(&self, embedding: &[f32]) -> (&'static str, f32) {
        self.references
            .iter()
            .map(|(text, r)| (*text, r.iter().zip(embedding).map(|(a, b)| a * b).sum()))
            .fold(
                ("", f32::MIN),
                |best, c| if c.1 > best.1 { c } else { best },
            )
    }

    /// Refuses an embedding too far from every locomotion command.
    ///
    /// # Errors
    /// [`Refusal::NotLocomotion`].
    pub fn check_embedding(&self, embedding: &[f32]) -> Result<(), Refusal> {
        let (nearest, similarity) = self.nearest(embedding);
        if similarity < RELEVANCE_THRESHOLD {
            return Err(Refusal::NotLocomotion {
                nearest: nearest.to_string(),
                similarity,
            });
        }
        Ok(())
    }
}

/// The final fate of an instruction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Decision {
    /// Waiting for its embedding or deferred by the gate when the run ended.
    Pending,
    /// The controller switched to it (after `deferred_ticks`).
    Switched,
    /// Never executed: dropped by the gate, or replaced by a newer instruction while pending.
    Ignored,
    /// Refused before it could interrupt (see the record's `message`).
    Rejected,
}

/// One instruction and what became of it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InstructionRecord {
    /// Arrival (s since the start).
    pub time: f64,
    /// The text as received.
    pub text: String,
    /// What became of it.
    pub decision: Decision,
    /// Ticks the gate deferred it (so far, while pending).
    pub deferred_ticks: u32,
    /// When the controller switched to it (s).
    pub switch_time: Option<f64>,
    /// It switched gently (the gate judged it risky; see `--gentle-acceleration`).
    #[serde(default)]
    pub gentle: bool,
    /// When the gate's monitor made its later commands gentle (s; see `--monitor-threshold`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub made_gentle_time: Option<f64>,
    /// Embedding latency (ms), as measured by the caller.
    pub embedding_ms: Option<f64>,
    /// The refusal or the reason it was ignored.
    pub message: Option<String>,
    /// What it was read as, when the caller's embedder read it otherwise than typed: a
    /// composition as the grammar's instruction, clause by clause, or a command in its reading
    /// form (`ilc::stack::ClauseReadingEmbedder`, the demo's default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub read_as: Option<String>,
}

/// What happened, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// An instruction arrived.
    Received,
    /// It was refused.
    Rejected,
    /// The gate started deferring it.
    Deferred,
    /// The controller switched to it.
    Switched,
    /// The gate's monitor made its later commands gentle.
    MadeGentle,
    /// It will never run.
    Ignored,
    /// The robot fell (it is then reset, standing, with no instruction).
    Fell,
}

/// One event of the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Event {
    /// When (s).
    pub time: f64,
    /// What.
    pub kind: EventKind,
    /// The instruction concerned, an index into [`Timeline::interruptions`].
    pub instruction: Option<usize>,
}

/// One 50 Hz tick.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TickRecord {
    /// Time at the start of the tick (s).
    pub time: f64,
    /// The instruction being executed, if any.
    pub instruction: Option<usize>,
    /// Commanded (x m/s, y m/s, turn rad/s) sent to the policy.
    pub command: [f64; 3],
    /// The transformer's stop flag.
    pub stop: bool,
    /// Measured pelvis (forward m/s, leftward m/s, yaw rate rad/s) after the tick.
    pub measured: [f64; 3],
    /// Heading after the tick (rad).
    pub heading: f64,
    /// Pelvis height after the tick (m).
    pub height: f64,
}

/// Everything a run did: the `timeline.json` of the demo.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Timeline {
    /// Seed of the robot's randomised start and dynamics.
    pub seed: u64,
    /// The gate in use (`None`: every instruction switches at once).
    pub gate: Option<String>,
    /// The robot fell at least once.
    pub fell: bool,
    /// Every instruction received, in order.
    pub interruptions: Vec<InstructionRecord>,
    /// Events in order.
    pub events: Vec<Event>,
    /// Every tick.
    pub ticks: Vec<TickRecord>,
}

/// What the status line shows.
#[derive(Debug, Clone)]
pub struct Status {
    /// Time (s).
    pub time: f64,
    /// The instruction being executed.
    pub instruction: Option<String>,
    /// The last tick's command (x, y, turn) and stop flag.
    pub command: [f64; 3],
    /// The stop flag.
    pub stop: bool,
    /// The last interruption's state, in words.
    pub last_decision: String,
    /// Measured forward and leftward speed (m/s).
    pub speed: [f64; 2],
    /// Heading (degrees).
    pub heading_degrees: f64,
    /// Falls so far.
    pub falls: usize,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, turn] = self.command;
        write!(
            f,
            "t {:5.1}s | {} | cmd x {x:+.1} y {y:+.2} turn {turn:+.1}{} | {} | speed {:+.2} {:+.2} m/s heading {:+4.0}° | falls {}",
            self.time,
            self.instruction.as_deref().unwrap_or("(no instruction)"),
            if self.stop { " STOP" } else { "" },
            self.last_decision,
            self.speed[0],
            self.speed[1],
            self.heading_degrees,
            self.falls
        )
    }
}

/// One robot under live language control.
pub struct LiveSession<'a> {
    controller: LanguageController<'a>,
    sim: CassieSim,
    gate: Option<Box<dyn Gate + 'a>>,
    check: &'a InstructionCheck,
    interrupter: Interrupter,
    seed: u64,
    active: Option<usize>,
    timeline: Timeline,
}

impl<'a> LiveSession<'a> {
    /// A standing robot (start and dynamics drawn from `seed`) with no instruction, under
    /// `stack`, refusing instructions with `check`, deferring with `gate` (named `gate_name`).
    ///
    /// # Errors
    /// Policy loading or simulator errors.
    pub fn new(
        stack: &'a LoadedStack,
        check: &'a InstructionCheck,
        gate: Option<(String, Box<dyn Gate + 'a>)>,
        seed: u64,
    ) -> Result<Self, LiveError> {
        let policy = GruPolicy::load(&stack.policy_dir)?;
        let mut sim = CassieSim::new(&stack.model, stack.sim.clone())?;
        sim.reset(seed)?;
        let (gate_name, gate) = gate.unzip();
        Ok(Self {
            controller: LanguageController::new(&stack.behavior, policy),
            sim,
            gate,
            check,
            interrupter: Interrupter::default(),
            seed,
            active: None,
            timeline: Timeline {
                seed,
                gate: gate_name,
                fell: false,
                interruptions: Vec::new(),
                events: Vec::new(),
                ticks: Vec::new(),
            },
        })
    }

    /// The simulator (for rendering).
    pub fn sim(&self) -> &CassieSim {
        &self.sim
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.timeline.ticks.len() as f64 * self.sim.control_dt()
    }

    /// The record so far.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    fn event(&mut self, kind: EventKind, instruction: Option<usize>) {
        let time = self.time();
        self.timeline.events.push(Event {
            time,
            kind,
            instruction,
        });
    }

    fn reject(&mut self, index: usize, refusal: &Refusal) {
        let record = &mut self.timeline.interruptions[index];
        record.decision = Decision::Rejected;
        record.message = Some(refusal.to_string());
        self.event(EventKind::Rejected, Some(index));
    }

    /// An instruction arrives now. Returns its index (hand its embedding to
    /// [`LiveSession::embedded`]) or the refusal, which is recorded and changes nothing.
    ///
    /// # Errors
    /// [`Refusal::Empty`], [`Refusal::TooLong`].
    pub fn receive(&mut self, text: &str) -> Result<usize, Refusal> {
        let index = self.timeline.interruptions.len();
        self.timeline.interruptions.push(InstructionRecord {
            time: self.time(),
            text: text.to_string(),
            decision: Decision::Pending,
            deferred_ticks: 0,
            switch_time: None,
            gentle: false,
            made_gentle_time: None,
            embedding_ms: None,
            message: None,
            read_as: None,
        });
        self.event(EventKind::Received, Some(index));
        match InstructionCheck::check_text(text) {
            Ok(_) => Ok(index),
            Err(refusal) => {
                self.reject(index, &refusal);
                Err(refusal)
            }
        }
    }

    /// The embedding of instruction `index` is ready (`latency` since it arrived); it becomes
    /// the pending interruption, replacing any other. An `index` that
    /// [`LiveSession::receive`] never returned changes nothing.
    ///
    /// # Errors
    /// [`Refusal::Embedding`], [`Refusal::NotLocomotion`] (recorded; nothing changes).
    pub fn embedded(
        &mut self,
        index: usize,
        embedding: Result<Vec<f32>, LanguageError>,
        latency: Duration,
    ) -> Result<(), Refusal> {
        let Some(record) = self.timeline.interruptions.get_mut(index) else {
            return Ok(());
        };
        record.embedding_ms = Some(latency.as_secs_f64() * 1e3);
        let checked = embedding
            .map_err(|e| Refusal::Embedding(e.to_string()))
            .and_then(|e| self.check.check_embedding(&e).map(|()| e));
        match checked {
            Ok(embedding) => {
                if let Some(replaced) = self.interrupter.offer(index, embedding) {
                    self.ignore(replaced, "replaced by a newer instruction while pending");
                }
                Ok(())
            }
            Err(refusal) => {
                self.reject(index, &refusal);
                Err(refusal)
            }
        }
    }

    fn ignore(&mut self, index: usize, why: &str) {
        let record = &mut self.timeline.interruptions[index];
        record.decision = Decision::Ignored;
        record.message = Some(why.to_string());
        self.event(EventKind::Ignored, Some(index));
    }

    /// One 50 Hz tick: the gate's decision on the pending instruction, the transformer, the
    /// policy and the physics. A fall is recorded and the robot reset (standing, no
    /// instruction, next seed).
    ///
    /// # Errors
    /// Stack errors other than falls.
    pub fn tick(&mut self) -> Result<(), LiveError> {
        match self.interrupter.resolve(
            self.gate.as_deref_mut(),
            self.sim.measured_state(),
            self.controller
                .policy()
                .config()
                .phase_at(self.sim.state().time),
            |embedding, transition| self.controller.switch_instruction(embedding, transition),
        )? {
            Some(Resolution::Switched {
                index,
                waited,
                gentle,
            }) => {
                let time = self.time();
                let record = &mut self.timeline.interruptions[index];
                record.decision = Decision::Switched;
                record.deferred_ticks = waited;
                record.switch_time = Some(time);
                record.gentle = gentle;
                self.active = Some(index);
                self.event(EventKind::Switched, Some(index));
            }
            Some(Resolution::Deferred { index, waited }) => {
                self.timeline.interruptions[index].deferred_ticks = waited;
                if waited == 1 {
                    self.event(EventKind::Deferred, Some(index));
                }
            }
            Some(Resolution::Dropped { index }) => self.ignore(index, "dropped by the gate"),
            Some(Resolution::MadeGentle { index, bounds, .. }) => {
                self.controller.keep_gentle(bounds)?;
                self.timeline.interruptions[index].made_gentle_time = Some(self.time());
                self.event(EventKind::MadeGentle, Some(index));
            }
            None => {}
        }
        let time = self.time();
        let report = self.controller.tick(&mut self.sim)?;
        let state = self.sim.state();
        let c = report.command;
        self.timeline.ticks.push(TickRecord {
            time,
            instruction: self.active,
            command: [c.x_velocity, c.y_velocity, c.turn_rate],
            stop: report.prediction.is_some_and(|p| p.stop),
            measured: [
                state.pelvis_linear_velocity_heading_frame[0],
                state.pelvis_linear_velocity_heading_frame[1],
                state.yaw_rate(),
            ],
            heading: state.heading,
            height: state.pelvis_height,
        });
        if report.fell {
            self.timeline.fell = true;
            self.event(EventKind::Fell, self.active);
            let falls = self.falls() as u64;
            self.sim.reset(self.seed.wrapping_add(falls))?;
            self.controller.reset();
            self.interrupter.robot_reset();
            self.active = None;
        }
        Ok(())
    }

    /// Falls so far.
    pub fn falls(&self) -> usize {
        let fell = |e: &&Event| e.kind == EventKind::Fell;
        self.timeline.events.iter().filter(fell).count()
    }

    /// The status line's contents.
    pub fn status(&self) -> Status {
        let last = self.timeline.ticks.last();
        let last_decision = self.timeline.interruptions.last().map_or_else(
            || "waiting for a command".to_string(),
            |r| match r.decision {
                Decision::Pending if r.deferred_ticks > 0 => {
                    format!("\"{}\" deferred {} ticks", r.text, r.deferred_ticks)
                }
                Decision::Pending => format!("\"{}\" embedding", r.text),
                Decision::Switched if r.deferred_ticks > 0 => format!(
                    "switched after deferring {} ticks, {:.0} ms after arrival",
                    r.deferred_ticks,
                    1e3 * (r.switch_time.unwrap_or(r.time) - r.time)
                ),
                Decision::Switched => format!(
                    "switched {:.0} ms after arrival",
                    1e3 * (r.switch_time.unwrap_or(r.time) - r.time)
                ),
                Decision::Ignored => format!("\"{}\" ignored", r.text),
                Decision::Rejected => format!("\"{}\" rejected", r.text),
            },
        );
        Status {
            time: self.time(),
            instruction: self
                .active
                .map(|i| self.timeline.interruptions[i].text.clone()),
            command: last.map_or([0.0; 3], |t| t.command),
            stop: last.is_some_and(|t| t.stop),
            last_decision,
            speed: last.map_or([0.0; 2], |t| [t.measured[0], t.measured[1]]),
            heading_degrees: last.map_or(0.0, |t| t.heading.to_degrees()),
            falls: self.falls(),
        }
    }

    /// Ends the run; instructions still pending stay [`Decision::Pending`].
    pub fn finish(self) -> Timeline {
        self.timeline
    }
}

/// An instruction's embedding computed off the control thread.
pub struct Embedded {
    /// The session's index of the instruction.
    pub index: usize,
    /// The embedding or the embedder's error.
    pub embedding: Result<Vec<f32>, LanguageError>,
    /// From the request to the result.
    pub latency: Duration,
}

/// A thread that embeds instructions so that the 50 Hz loop never waits on the language model:
/// [`EmbeddingWorker::request`] returns at once, results are collected with
/// [`EmbeddingWorker::ready`] at each tick. A cached instruction comes back within the tick.
pub struct EmbeddingWorker {
    requests: mpsc::Sender<(usize, String, Instant)>,
    results: mpsc::Receiver<Embedded>,
}

impl EmbeddingWorker {
    /// Starts the thread in `scope`, embedding with `embedder`.
    pub fn spawn<'scope, 'env: 'scope>(
        scope: &'scope std::thread::Scope<'scope, 'env>,
        embedder: &'env dyn Embedder,
    ) -> Self {
        let (requests, inbox) = mpsc::channel::<(usize, String, Instant)>();
        let (outbox, results) = mpsc::channel();
        scope.spawn(move || {
            for (index, text, since) in inbox {
                let embedding = embedder.embed(&text);
                let done = Embedded {
                    index,
                    embedding,
                    latency: since.elapsed(),
                };
                if outbox.send(done).is_err() {
                    break;
                }
            }
        });
        Self { requests, results }
    }

    /// Asks for the embedding of instruction `index`, arrived at `since`.
    pub fn request(&self, index: usize, text: &str, since: Instant) {
        // A closed worker only happens at shutdown; the instruction then stays pending.
        let _ = self.requests.send((index, text.to_string(), since));
    }

    /// The embeddings finished since the last call.
    pub fn ready(&self) -> Vec<Embedded> {
        self.results.try_iter().collect()
    }
}

/// One line of a script: at `time` (s) the instruction `text` arrives.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptLine {
    /// Arrival (s since the start).
    pub time: f64,
    /// The instruction, as typed.
    pub text: String,
}

/// A malformed script.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "script line {line}: {message} (expected `<time in seconds> <instruction>`, times non-decreasing, `#` starts a comment)"
)]
pub struct ScriptError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Parses a script: lines `<time in seconds> <instruction>`; blank lines and lines starting
/// with `#` are skipped. (Instructions are checked when they arrive, like typed ones.)
///
/// # Errors
/// [`ScriptError`] naming the first bad line.
pub fn parse_script(text: &str) -> Result<Vec<ScriptLine>, ScriptError> {
    let mut lines: Vec<ScriptLine> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let error = |message: String| ScriptError {
            line: k + 1,
            message,
        };
        let (time, instruction) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        let time: f64 = time
            .parse()
            .map_err(|_| error(format!("`{time}` is not a time in seconds")))?;
        if !time.is_finite() || time < 0.0 {
            return Err(error(format!("time {time} must be finite and >= 0")));
        }
        if lines.last().is_some_and(|l| l.time > time) {
            return Err(error(format!(
                "time {time} is earlier than the line before"
            )));
        }
        lines.push(ScriptLine {
            time,
            text: instruction.trim().to_string(),
        });
    }
    Ok(lines)
}

/// Runs `session` for `seconds` of simulated time as fast as it can, delivering `script`'s
/// instructions at their times and embedding them synchronously (so the run is reproducible;
/// the embedding latency is still measured). Refusals are passed to `say`; `on_tick` sees the
/// session after every tick.
///
/// # Errors
/// Stack errors.
pub fn run_script(
    session: &mut LiveSession<'_>,
    embedder: &dyn Embedder,
    script: &[ScriptLine],
    seconds: f64,
    mut on_tick: impl FnMut(&LiveSession<'_>),
    mut say: impl FnMut(&str),
) -> Result<(), LiveError> {
    let ticks = (seconds / session.sim.control_dt()).round() as usize;
    let mut next = 0;
    for _ in 0..ticks {
        while next < script.len() && script[next].time <= session.time() + 1e-9 {
            let text = &script[next].text;
            next += 1;
            match session.receive(text) {
                Ok(index) => {
                    let start = Instant::now();
                    let embedding = embedder.embed(text.trim());
                    if let Err(refusal) = session.embedded(index, embedding, start.elapsed()) {
                        say(&format!("\"{text}\": {refusal}"));
                    }
                }
                Err(refusal) => say(&format!("\"{text}\": {refusal}")),
            }
        }
        session.tick()?;
        on_tick(session);
    }
    Ok(())
}

/// Ticks [`run_live`] still runs after the end of its input while an instruction is pending
/// (1 s at 50 Hz).
pub const EOF_GRACE_TICKS: u32 = 50;

/// How [`run_live`] paces and ends.
#[derive(Debug, Clone, Copy)]
pub struct LiveOptions {
    /// Pace ticks at 50 Hz of wall-clock time (otherwise as fast as possible).
    pub realtime: bool,
    /// End after this much simulated time.
    pub max_seconds: Option<f64>,
}

/// Runs `session` on instructions read line by line from `input` (stdin in the demo) while the
/// robot moves: each line is checked, embedded off the control thread by an
/// [`EmbeddingWorker`] (the robot keeps its behavior meanwhile) and becomes an interruption.
/// Ends at `stop` (Ctrl-C), at `max_seconds`, or at the end of `input` (Ctrl-D) once every
/// received line's embedding is back and the last one is switched to (or
/// [`EOF_GRACE_TICKS`] have passed while the gate defers it). `on_tick` sees the session after every tick, `say` gets
/// refusals.
///
/// # Errors
/// Stack errors.
pub fn run_live(
    session: &mut LiveSession<'_>,
    embedder: &dyn Embedder,
    input: impl std::io::BufRead + Send + 'static,
    options: LiveOptions,
    stop: &std::sync::atomic::AtomicBool,
    mut on_tick: impl FnMut(&LiveSession<'_>),
    mut say: impl FnMut(&str),
) -> Result<(), LiveError> {
    let (lines_in, lines) = mpsc::channel::<(String, Instant)>();
    // Not scoped: a blocked read of stdin must not keep the run from ending.
    std::thread::spawn(move || {
        for line in input.lines() {
            let Ok(line) = line else { break };
            if lines_in.send((line, Instant::now())).is_err() {
                break;
            }
        }
    });
    let tick = Duration::from_secs_f64(session.sim.control_dt());
    std::thread::scope(|scope| {
        let worker = EmbeddingWorker::spawn(scope, embedder);
        let mut awaiting = 0usize;
        let mut input_open = true;
        // Ticks since the input ended with every embedding back: a pending instruction gets
        // this long to be switched to (a gate may defer it for good).
        let mut grace = 0u32;
        let mut deadline = Instant::now();
        loop {
            loop {
                match lines.try_recv() {
                    Ok((text, since)) => match session.receive(&text) {
                        Ok(index) => {
                            worker.request(index, text.trim(), since);
                            awaiting += 1;
                        }
                        Err(refusal) => say(&format!("\"{text}\": {refusal}")),
                    },
                    Err(mpsc::TryRecvError::Empty) => break,
                    Err(mpsc::TryRecvError::Disconnected) => {
                        input_open = false;
                        break;
                    }
                }
            }
            for done in worker.ready() {
                awaiting -= 1;
                let text = session.timeline.interruptions[done.index].text.clone();
                if let Err(refusal) = session.embedded(done.index, done.embedding, done.latency) {
                    say(&format!("\"{text}\": {refusal}"));
                }
            }
            let out_of_time = options.max_seconds.is_some_and(|m| session.time() >= m);
            if !input_open && awaiting == 0 {
                grace += 1;
            }
            let input_done = !input_open
                && awaiting == 0
                && (!session.interrupter.is_pending() || grace > EOF_GRACE_TICKS);
            if stop.load(std::sync::atomic::Ordering::Relaxed) || out_of_time || input_done {
                return Ok(());
            }
            session.tick()?;
            on_tick(session);
            if options.realtime {
                deadline += tick;
                if let Some(wait) = deadline.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
        }
    })
}

/// Plots a run to a PNG at `path`: commanded vs measured forward and leftward velocity and
/// turn-rate over time, with a marker per instruction arrival (grey), switch (green), deferral
/// (orange), refusal or drop (red) and fall (black).
///
/// # Errors
/// Drawing or file errors.
pub fn plot_timeline(
    timeline: &Timeline,
    title: &str,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    use crate::plot::{Marker, Panel, Series, stacked_panels_with_markers};
    use plotters::style::RGBColor;
    let series = |label: &'static str, f: &dyn Fn(&TickRecord) -> f64| Series {
        label,
        points: timeline.ticks.iter().map(|t| (t.time, f(t))).collect(),
    };
    let panel = |y_label: &'static str, k: usize| Panel {
        y_label,
        series: vec![
            series("commanded", &|t| t.command[k]),
            series("measured", &|t| t.measured[k]),
        ],
    };
    let markers: Vec<Marker> = timeline
        .events
        .iter()
        .map(|e| {
            let color = match e.kind {
                EventKind::Received => RGBColor(140, 140, 140),
                EventKind::Switched => RGBColor(0, 150, 0),
                EventKind::Deferred | EventKind::MadeGentle => RGBColor(230, 130, 0),
                EventKind::Rejected | EventKind::Ignored => RGBColor(200, 0, 0),
                EventKind::Fell => RGBColor(0, 0, 0),
            };
            let label = match (e.kind, e.instruction) {
                (EventKind::Received, Some(i)) => timeline.interruptions[i].text.clone(),
                (EventKind::Fell, _) => "FALL".to_string(),
                _ => String::new(),
            };
            Marker {
                x: e.time,
                color,
                label,
            }
        })
        .collect();
    stacked_panels_with_markers(
        path,
        &format!("{title} | grey in, green switch, orange defer, red refused, black fall"),
        "time (s)",
        &[
            panel("forward velocity (m/s)", 0),
            panel("leftward velocity (m/s)", 1),
            panel("turn-rate (rad/s)", 2),
        ],
        &markers,
    )
}
