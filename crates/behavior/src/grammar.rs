//! The command space: 8 primitives with exact targets and phrasings, constraints, compositions,
//! and the [`Program`] an instruction means.
//!
//! How a program is bounded by the transformer's 6 s (300-tick) context:
//! - an unconstrained primitive alone runs until the next command (it never finishes itself);
//! - "A for N seconds" lasts N s; "A for N steps" lasts until N footsteps (touchdowns of either
//!   foot from the segment's start), at most [`MAX_TICKS_PER_STEP`] ticks per step;
//! - "A then B": an unconstrained A lasts [`SEQUENCE_PART_TICKS`] (3 s); B follows, and an
//!   unconstrained B runs until the next command;
//! - "A while B" (a translation while turning): one segment with both targets, lasting as A's
//!   constraint says;
//! - the parser rejects a program whose finite part is estimated longer than 6 s (steps counted
//!   at [`NOMINAL_SECONDS_PER_STEP`]);
//! - and whatever the rollout does (a robot that steps slowly), the oracle ends a finite program
//!   after [`FINITE_PROGRAM_MAX_TICKS`], so its finish and 0.5 s of the stop flag fit the context.

use serde::{Deserialize, Serialize};

/// Control ticks per second.
pub const TICKS_PER_SECOND: u32 = 50;
/// The transformer's context in ticks (6 s).
pub const CONTEXT_TICKS: u32 = 300;
/// Hard limit on a finite program's duration (ticks): the context less 0.5 s of stop flag.
pub const FINITE_PROGRAM_MAX_TICKS: u32 = 275;
/// Duration of an unconstrained part that is followed by another (ticks, 3 s).
pub const SEQUENCE_PART_TICKS: u32 = 150;
/// Upper bound on the ticks one footstep may take before a steps constraint gives up.
pub const MAX_TICKS_PER_STEP: u32 = 60;
/// Duration of a footstep for the context bound (s): half the 0.8 s gait cycle, rounded up.
pub const NOMINAL_SECONDS_PER_STEP: f64 = 0.5;

/// x-velocity classes of the transformer's head (m/s).
pub const X_VELOCITIES: [f64; 4] = [-0.8, 0.0, 0.8, 2.0];
/// y-velocity classes (m/s).
pub const Y_VELOCITIES: [f64; 3] = [-0.25, 0.0, 0.25];
/// Turn-rate classes (rad/s).
pub const TURN_RATES: [f64; 3] = [-0.2, 0.0, 0.2];

/// The 8 primitive behaviors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Primitive {
    /// Step in place: (0, 0, 0).
    Stop,
    /// +0.8 m/s forward.
    WalkForward,
    /// -0.8 m/s.
    WalkBackward,
    /// +0.25 m/s leftward.
    StepLeft,
    /// -0.25 m/s.
    StepRight,
    /// +0.2 rad/s.
    TurnLeft,
    /// -0.2 rad/s.
    TurnRight,
    /// +2.0 m/s forward.
    RunForward,
}

impl Primitive {
    /// Every primitive, in id order.
    pub const ALL: [Primitive; 8] = [
        Self::Stop,
        Self::WalkForward,
        Self::WalkBackward,
        Self::StepLeft,
        Self::StepRight,
        Self::TurnLeft,
        Self::TurnRight,
        Self::RunForward,
    ];

    /// The primitive's id.
    pub fn id(self) -> &'static str {
        match self {
            Self::Stop => "stop",
            Self::WalkForward => "walk_forward",
            Self::WalkBackward => "walk_backward",
            Self::StepLeft => "step_left",
            Self::StepRight => "step_right",
            Self::TurnLeft => "turn_left",
            Self::TurnRight => "turn_right",
            Self::RunForward => "run_forward",
        }
    }

    /// Class indices `(x, y, turn)` into [`X_VELOCITIES`], [`Y_VELOCITIES`], [`TURN_RATES`].
    pub fn classes(self) -> [u8; 3] {
        match self {
            Self::Stop => [1, 1, 1],
            Self::WalkForward => [2, 1, 1],
            Self::WalkBackward => [0, 1, 1],
            Self::StepLeft => [1, 2, 1],
            Self::StepRight => [1, 0, 1],
            Self::TurnLeft => [1, 1, 2],
            Self::TurnRight => [1, 1, 0],
            Self::RunForward => [3, 1, 1],
        }
    }

    /// A translation (walk, run, side-step): can run while turning.
    pub fn is_translation(self) -> bool {
        matches!(
            self,
            Self::WalkForward
                | Self::WalkBackward
                | Self::StepLeft
                | Self::StepRight
                | Self::RunForward
        )
    }

    /// A turn.
    pub fn is_turn(self) -> bool {
        matches!(self, Self::TurnLeft | Self::TurnRight)
    }

    /// Imperative phrasings; the first is the canonical one.
    pub fn phrasings(self) -> &'static [&'static str] {
        match self {
            Self::Stop => &[
                "stop",
                "halt",
                "stand still",
                "stay in place",
                "step in place",
            ],
            Self::WalkForward => &[
                "walk forward",
                "move forward",
                "go forward",
                "walk ahead",
                "walk straight ahead",
            ],
            Self::WalkBackward => &[
                "walk backward",
                "move backward",
                "go backward",
                "back up",
                "walk backwards",
            ],
            Self::StepLeft => &[
                "step left",
                "side step left",
                "move left",
                "shuffle left",
                "sidestep to the left",
            ],
            Self::StepRight => &[
                "step right",
                "side step right",
                "move right",
                "shuffle right",
                "sidestep to the right",
            ],
            Self::TurnLeft => &[
                "turn left",
                "rotate left",
                "spin left",
                "turn to the left",
                "turn counterclockwise",
            ],
            Self::TurnRight => &[
                "turn right",
                "rotate right",
                "spin right",
                "turn to the right",
                "turn clockwise",
            ],
            Self::RunForward => &[
                "run forward",
                "run",
                "jog forward",
                "sprint forward",
                "run ahead",
            ],
        }
    }

    /// Gerund phrasings, for the turn of a parallel composition ("... while turning left").
    pub fn gerunds(self) -> &'static [&'static str] {
        match self {
            Self::TurnLeft => &[
                "turning left",
                "rotating left",
                "spinning left",
                "turning to the left",
            ],
            Self::TurnRight => &[
                "turning right",
                "rotating right",
                "spinning right",
                "turning to the right",
            ],
            _ => &[],
        }
    }
}

/// When a segment ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Until {
    /// Never by itself: runs until the next command.
    Forever,
    /// After this many ticks.
    Ticks(u32),
    /// After this many footsteps, or at most `max_ticks`.
    Footsteps { count: u32, max_ticks: u32 },
}

/// One part of a program: constant targets and a stop condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Segment {
    /// Class indices `(x, y, turn)`.
    pub classes: [u8; 3],
    /// When it ends.
    pub until: Until,
}

impl Segment {
    /// Velocities `(x m/s, y m/s, turn rad/s)` of the segment's classes.
    pub fn velocities(&self) -> [f64; 3] {
        [
            X_VELOCITIES[self.classes[0] as usize],
            Y_VELOCITIES[self.classes[1] as usize],
            TURN_RATES[self.classes[2] as usize],
        ]
    }
}

/// The three instruction categories of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Category {
    /// "walk forward".
    Primitive,
    /// "walk forward for 3 seconds", "turn left for 2 steps".
    Constrained,
    /// "A then B", "A while B".
    Composition,
}

impl Category {
    /// All categories.
    pub const ALL: [Category; 3] = [Self::Primitive, Self::Constrained, Self::Composition];
}

impl std::str::FromStr for Category {
    type Err = String;

    /// The category named `name` ("primitive", "constrained" or "composition", any case), e.g.
    /// from a command line; the error names the choices.
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|c| format!("{c:?}").eq_ignore_ascii_case(name))
            .ok_or_else(|| format!("{name:?}: use primitive, constrained or composition"))
    }
}

/// What an instruction means: segments executed in order; after the last finite one the
/// program has finished (command zero, stop flag set).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Program {
    /// The instruction's category.
    pub category: Category,
    /// The segments, in order.
    pub segments: Vec<Segment>,
}

impl Program {
    /// Estimated duration of the finite part (s): ticks, and steps at
    /// [`NOMINAL_SECONDS_PER_STEP`]; `Forever` segments count zero.
    pub fn finite_seconds(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| match s.until {
                Until::Forever => 0.0,
                Until::Ticks(t) => t as f64 / TICKS_PER_SECOND as f64,
                Until::Footsteps { count, .. } => count as f64 * NOMINAL_SECONDS_PER_STEP,
            })
            .sum()
    }

    /// Whether the program ends by itself.
    pub fn is_finite(&self) -> bool {
        self.segments
            .last()
            .is_some_and(|s| s.until != Until::Forever)
    }
}
