//! A wide paraphrase generator of grammar instructions, for teaching the transformer's
//! instruction encoder without physics ([`crate::distillation`]).
//!
//! [`crate::augment`] varies an instruction for training on demonstrations, where every
//! wording costs an epoch's worth of ticks; here a wording costs one sentence embedding, so the
//! banks are wide: many more phrasings per primitive and per turn gerund, durations and step
//! counts said several ways ("for three full seconds", "taking 2 strides"), a constrained
//! primitive with its duration first ("for 3 seconds, walk forward"), more connectives for
//! "then" and for "while", politeness and filler. An instruction is read into its parts
//! ([`Shape`]) and each part is said anew, so a wording means what its instruction means by
//! construction.
//!
//! The word lists avoid the words of the paraphrase sets in `assets/language/` (development and
//! held-out) except the commonest English ones, as [`crate::augment`]'s do; a test checks them
//! against both files.

use rand::Rng;

use crate::ParseError;
use crate::augment::{
    EXTRA_SEQUENCE_CONNECTIVES, NUMBER_WORDS, PARALLEL_CONJUNCTIONS, PARALLEL_CONNECTIVES,
    PREFIXES, SEQUENCE_CONNECTIVES, SUFFIXES, distinct_draws, extra_gerunds, extra_phrasings,
};
use crate::grammar::Primitive;

/// Phrasings of `primitive` beyond the grammar's and [`extra_phrasings`].
pub fn wide_phrasings(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::Stop => &[
            "remain motionless",
            "stay motionless",
            "pause",
            "pause in place",
            "rest",
            "rest in place",
            "remain idle",
            "stand by",
            "wait",
            "wait in place",
            "stay here",
            "come to rest",
            "cease motion",
            "stand motionless",
            "settle in place",
        ],
        Primitive::WalkForward => &[
            "stride ahead",
            "travel ahead",
            "progress forward",
            "amble ahead",
            "go onward",
            "move onward",
            "step forward",
            "walk frontward",
            "press forward",
            "continue forward",
            "continue ahead",
            "forge ahead",
            "trek forward",
            "tread forward",
            "go straight",
            "walk straight",
        ],
        Primitive::WalkBackward => &[
            "backpedal",
            "recede",
            "backtrack",
            "move rearward",
            "go rearward",
            "travel rearward",
            "stride rearward",
            "amble rearward",
            "back off",
            "back away",
            "backstep",
            "step backward",
            "walk back",
            "move back",
            "go back",
        ],
        Primitive::StepLeft => &[
            "drift left",
            "edge left",
            "edge to the left",
            "shimmy left",
            "crab left",
            "sidle leftward",
            "move leftward",
            "go leftward",
            "travel leftward",
            "translate to the left",
            "glide to the left",
            "step to the left",
            "step laterally left",
            "make a lateral step left",
            "drift to the left",
            "shimmy to the left",
        ],
        Primitive::StepRight => &[
            "drift right",
            "edge right",
            "edge to the right",
            "shimmy right",
            "crab right",
            "sidle rightward",
            "move rightward",
            "go rightward",
            "travel rightward",
            "translate to the right",
            "glide to the right",
            "step to the right",
            "step laterally right",
            "make a lateral step right",
            "drift to the right",
            "shimmy to the right",
        ],
        Primitive::TurnLeft => &[
            "swivel to the left",
            "yaw to the left",
            "wheel to the left",
            "revolve left",
            "rotate leftward",
            "turn leftward",
            "twist left",
            "spin to the left",
            "rotate to the left",
            "spin counterclockwise",
            "revolve counterclockwise",
            "turn your heading left",
            "reorient to the left",
            "turn in place to the left",
            "rotate in place to the left",
        ],
        Primitive::TurnRight => &[
            "swivel to the right",
            "yaw to the right",
            "wheel to the right",
            "revolve right",
            "rotate rightward",
            "turn rightward",
            "twist right",
            "spin to the right",
            "rotate to the right",
            "spin clockwise",
            "revolve clockwise",
            "turn your heading right",
            "reorient to the right",
            "turn in place to the right",
            "rotate in place to the right",
        ],
        Primitive::RunForward => &[
            "race ahead",
            "hurry ahead",
            "rush ahead",
            "charge ahead",
            "bolt ahead",
            "gallop forward",
            "speed forward",
            "zoom forward",
            "hustle forward",
            "run full speed",
            "go full speed",
            "sprint flat out",
            "sprint onward",
            "run rapidly",
            "hasten forward",
        ],
    }
}

/// Gerunds of a turn beyond the grammar's and [`extra_gerunds`]; empty for translations.
pub fn wide_gerunds(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::TurnLeft => &[
            "swiveling to the left",
            "yawing to the left",
            "wheeling to the left",
            "revolving left",
            "twisting left",
            "rotating leftward",
            "turning leftward",
            "spinning counterclockwise",
            "rotating counterclockwise",
            "rotating to the left",
        ],
        Primitive::TurnRight => &[
            "swiveling to the right",
            "yawing to the right",
            "wheeling to the right",
            "revolving right",
            "twisting right",
            "rotating rightward",
            "turning rightward",
            "spinning clockwise",
            "rotating clockwise",
            "rotating to the right",
        ],
        _ => &[],
    }
}

/// A turn said as a curved path ("veer left", "bearing to the right"): (imperatives, gerunds),
/// empty for translations. They are said only as the turn of a parallel composition, which is
/// what they mean ("walk forward while veering left"): session 42 took them out of the turn
/// primitives' phrasings, since a walk that veers left is a walk while turning, not a turn on
/// the spot. Taught since session 46.
pub fn curved_path_turns(
    primitive: Primitive,
) -> (&'static [&'static str], &'static [&'static str]) {
    match primitive {
        Primitive::TurnLeft => (
            &[
                "veer left",
                "veer to the left",
                "bear left",
                "bear to the left",
                "arc left",
                "arc to the left",
            ],
            &[
                "veering left",
                "veering to the left",
                "bearing left",
                "bearing to the left",
                "arcing left",
                "arcing to the left",
            ],
        ),
        Primitive::TurnRight => (
            &[
                "veer right",
                "veer to the right",
                "bear right",
                "bear to the right",
                "arc right",
                "arc to the right",
            ],
            &[
                "veering right",
                "veering to the right",
                "bearing right",
                "bearing to the right",
                "arcing right",
                "arcing to the right",
            ],
        ),
        _ => (&[], &[]),
    }
}

/// Phrasings of `primitive` in verbs the wide banks lack ("pivot right", "scoot to the left",
/// "freeze"), taught since session 40. Some are words of the development sets, which therefore
/// no longer measure these verbs; they avoid the words of the held-out set and of the fresh sets
/// written before them (`paraphrases_fresh40.jsonl`, `paraphrases_fresh42.jsonl`), which stay
/// measures of unseen wordings (a test checks). The turns are rotations on the spot: verbs of a
/// curved path ("veer", "bear", "arc"), which session 40 taught as turns, are gone since session
/// 42, because a walk that veers left is a walk while turning. A wording of [`broad_wordings`]
/// says each of its parts in one of these. Teaching them makes leftward side-steps in unfamiliar
/// words read as "step left while turning left" (sessions 40 to 42, with or without the
/// curved-path verbs), so the default transformer since session 42 was distilled without them.
pub fn broad_phrasings(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::Stop => &[
            "freeze",
            "freeze right here",
            "stay frozen",
            "stand firm",
            "stand your ground",
            "sit tight",
            "brake",
            "brake to a standstill",
            "quit walking",
            "become stationary",
            "stop dead",
            "go motionless",
        ],
        Primitive::WalkForward => &[
            "march forward",
            "march",
            "stroll forward",
            "stroll",
            "wander forward",
            "plod forward",
            "trudge forward",
            "go forth",
            "step forth",
            "walk forth",
            "tramp forward",
            "stride forth",
        ],
        Primitive::WalkBackward => &[
            "retreat",
            "retreat backward",
            "fall back",
            "pull back",
            "step rearward",
            "walk rearwards",
            "march backward",
            "stroll backward",
            "recoil",
            "plod backward",
            "trudge backward",
        ],
        Primitive::StepLeft => &[
            "scoot left",
            "scoot to the left",
            "strafe left",
            "strafe to the left",
            "sashay left",
            "sashay to the left",
            "step leftwards",
            "move leftwards",
            "scuttle left",
            "scuttle to the left",
        ],
        Primitive::StepRight => &[
            "scoot right",
            "scoot to the right",
            "strafe right",
            "strafe to the right",
            "sashay right",
            "sashay to the right",
            "step rightwards",
            "move rightwards",
            "scuttle right",
            "scuttle to the right",
        ],
        Primitive::TurnLeft => &[
            "pivot left",
            "pivot to the left",
            "face left",
            "face to the left",
            "twirl left",
            "twirl to the left",
            "whirl left",
            "whirl to the left",
            "pirouette left",
            "pirouette to the left",
        ],
        Primitive::TurnRight => &[
            "pivot right",
            "pivot to the right",
            "face right",
            "face to the right",
            "twirl right",
            "twirl to the right",
            "whirl right",
            "whirl to the right",
            "pirouette right",
            "pirouette to the right",
        ],
        Primitive::RunForward => &[
            "dart forward",
            "scurry forward",
            "hurtle forward",
            "barrel forward",
            "fly forward",
            "run briskly",
            "run at top speed",
            "go at top speed",
            "scamper forward",
            "lope forward",
            "accelerate forward",
        ],
    }
}

/// Gerunds of a turn in [`broad_phrasings`]' verbs; empty for translations.
pub fn broad_gerunds(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::TurnLeft => &[
            "pivoting left",
            "pivoting to the left",
            "twirling left",
            "twirling to the left",
            "whirling left",
            "whirling to the left",
            "pirouetting left",
            "pirouetting to the left",
        ],
        Primitive::TurnRight => &[
            "pivoting right",
            "pivoting to the right",
            "twirling right",
            "twirling to the right",
            "whirling right",
            "whirling to the right",
            "pirouetting right",
            "pirouetting to the right",
        ],
        _ => &[],
    }
}

/// The banks a wording's parts are said from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vocabulary {
    /// The grammar's phrasings, [`extra_phrasings`] and [`wide_phrasings`] (and their gerunds).
    Wide,
    /// [`broad_phrasings`] and [`broad_gerunds`] only, so that every part is said in a new verb.
    Broad,
}

/// Ways of saying "for N seconds": `{n}` is the count, `{u}` "second" or "seconds".
const SECONDS_FORMS: [&str; 8] = [
    "for {n} {u}",
    "for {n} full {u}",
    "for {n} whole {u}",
    "lasting {n} {u}",
    "during {n} {u}",
    "for the next {n} {u}",
    "for {n} {s}",
    "{n} {u}",
];
/// Ways of saying "for N steps": `{n}` is the count, `{u}` "step" or "steps", `{s}` the
/// other noun's form.
const STEPS_FORMS: [&str; 7] = [
    "for {n} {u}",
    "for {n} full {u}",
    "taking {n} {u}",
    "lasting {n} {u}",
    "for the next {n} {u}",
    "for {n} {s}",
    "{n} {u}",
];
/// Ways of saying a count of one ("for a second", "a step").
const SINGLE_COUNT_FORMS: [&str; 3] = ["for a single {u}", "for a {u}", "a {u}"];
/// Step counts said before the direction of a translation ("three steps to the left", "walk two
/// steps back"): `{n}` the count, `{u}` "step" or "steps", `{d}` one of the part's
/// [`step_directions`].
const COUNT_FIRST_FORMS: [&str; 2] = ["{n} {u} {d}", "walk {n} {u} {d}"];
/// Probability that the second part of a sequence is said as its direction alone, when
/// [`elided_directions`] has one.
const ELISION_PROBABILITY: f64 = 0.3;
/// Probability that a translation's step count is said before its direction
/// ([`COUNT_FIRST_FORMS`]).
const COUNT_FIRST_PROBABILITY: f64 = 0.2;
/// Manners that keep a translation's heading ("step left *without turning*"), said after a part
/// of a single or sequential wording, never of a parallel one, which turns.
pub(crate) const STEADY_HEADING_MANNERS: [&str; 4] = [
    "without turning",
    "without rotating",
    "keeping your heading",
    "without changing your heading",
];
/// Manners of the fastest gait ("go forward *at top speed*"): after a run's phrasing, or after a
/// walk forward's, which they make a run. "fast" and "quickly" are words of the development set.
const FAST_MANNERS: [&str; 4] = [
    "at full speed",
    "at top speed",
    "at maximum speed",
    "at your top speed",
];
/// Probability that a part of a single or sequential wording is followed by one of its manners
/// ([`manners`]).
const MANNER_PROBABILITY: f64 = 0.15;
/// Connectives for "then" beyond [`SEQUENCE_CONNECTIVES`] and [`EXTRA_SEQUENCE_CONNECTIVES`].
pub(crate) const WIDE_SEQUENCE_CONNECTIVES: [&str; 9] = [
    " followed by ",
    ", and then ",
    "; then ",
    " and afterward ",
    " and later ",
    " thereafter ",
    " and thereafter ",
    " and when done ",
    " and when finished ",
];
/// Connectives before a turn's gerund beyond [`PARALLEL_CONNECTIVES`].
pub(crate) const WIDE_PARALLEL_CONNECTIVES: [&str; 4] = [
    ", ",
    " while simultaneously ",
    " while concurrently ",
    ", simultaneously ",
];
/// Conjunctions of a translation and a turn's imperative beyond [`PARALLEL_CONJUNCTIONS`].
pub(crate) const WIDE_PARALLEL_CONJUNCTIONS: [(&str, &str); 5] = [
    (" and ", " together"),
    (" and meanwhile ", ""),
    (" and ", " in parallel"),
    (" plus ", ""),
    (" and also ", " simultaneously"),
];
pub(crate) const WIDE_PREFIXES: [&str; 11] = [
    "kindly ",
    "would you ",
    "robot, ",
    "hey robot, ",
    "i would like you to ",
    "i'd like you to ",
    "let's ",
    "you should ",
    "try to ",
    "alright, ",
    "ok ",
];
/// Suffixes beyond [`SUFFIXES`]; "right" in " right now" and " right here" is an intensifier, not
/// a direction.
pub(crate) const WIDE_SUFFIXES: [&str; 9] = [
    ", thank you",
    " if possible",
    " when ready",
    " immediately",
    " promptly",
    " for now",
    " straight away",
    " right now",
    " right here",
];

/// The -ing form of each verb a phrasing starts with, for parts said as gerunds ("after walking
/// forward for 3 seconds, turn left"); "side step" phrasings have none.
const GERUNDS: [(&str, &str); 96] = [
    ("accelerate", "accelerating"),
    ("amble", "ambling"),
    ("back", "backing"),
    ("backpedal", "backpedaling"),
    ("backstep", "backstepping"),
    ("backtrack", "backtracking"),
    ("barrel", "barreling"),
    ("be", "being"),
    ("become", "becoming"),
    ("bolt", "bolting"),
    ("brake", "braking"),
    ("cease", "ceasing"),
    ("charge", "charging"),
    ("come", "coming"),
    ("continue", "continuing"),
    ("crab", "crabbing"),
    ("dart", "darting"),
    ("drift", "drifting"),
    ("edge", "edging"),
    ("face", "facing"),
    ("fall", "falling"),
    ("fly", "flying"),
    ("forge", "forging"),
    ("freeze", "freezing"),
    ("gallop", "galloping"),
    ("glide", "gliding"),
    ("go", "going"),
    ("halt", "halting"),
    ("hasten", "hastening"),
    ("hurry", "hurrying"),
    ("hurtle", "hurtling"),
    ("hustle", "hustling"),
    ("jog", "jogging"),
    ("lope", "loping"),
    ("make", "making"),
    ("march", "marching"),
    ("move", "moving"),
    ("pause", "pausing"),
    ("pirouette", "pirouetting"),
    ("pivot", "pivoting"),
    ("plod", "plodding"),
    ("press", "pressing"),
    ("progress", "progressing"),
    ("pull", "pulling"),
    ("quit", "quitting"),
    ("race", "racing"),
    ("recede", "receding"),
    ("recoil", "recoiling"),
    ("remain", "remaining"),
    ("reorient", "reorienting"),
    ("rest", "resting"),
    ("retreat", "retreating"),
    ("revolve", "revolving"),
    ("rotate", "rotating"),
    ("run", "running"),
    ("rush", "rushing"),
    ("sashay", "sashaying"),
    ("saunter", "sauntering"),
    ("scamper", "scampering"),
    ("scoot", "scooting"),
    ("scurry", "scurrying"),
    ("scuttle", "scuttling"),
    ("settle", "settling"),
    ("shimmy", "shimmying"),
    ("shuffle", "shuffling"),
    ("sidestep", "sidestepping"),
    ("sidle", "sidling"),
    ("sit", "sitting"),
    ("speed", "speeding"),
    ("spin", "spinning"),
    ("sprint", "sprinting"),
    ("stand", "standing"),
    ("stay", "staying"),
    ("step", "stepping"),
    ("stop", "stopping"),
    ("strafe", "strafing"),
    ("stride", "striding"),
    ("stroll", "strolling"),
    ("swivel", "swiveling"),
    ("tramp", "tramping"),
    ("translate", "translating"),
    ("travel", "traveling"),
    ("tread", "treading"),
    ("trek", "trekking"),
    ("trudge", "trudging"),
    ("turn", "turning"),
    ("twirl", "twirling"),
    ("twist", "twisting"),
    ("wait", "waiting"),
    ("walk", "walking"),
    ("wander", "wandering"),
    ("wheel", "wheeling"),
    ("whirl", "whirling"),
    ("withdraw", "withdrawing"),
    ("yaw", "yawing"),
    ("zoom", "zooming"),
];
/// Sequences said in other orders and frames: `{a}` and `{b}` are the parts as imperatives,
/// `{ga}` and `{gb}` as gerunds ("stop after walking forward for 3 seconds").
const SEQUENCE_FORMS: [&str; 11] = [
    "after {ga}, {b}",
    "{b} after {ga}",
    "first {a}, then {b}",
    "first {a} and then {b}",
    "before {gb}, {a}",
    "{a} before {gb}",
    "start by {ga}, then {b}",
    "begin by {ga} and then {b}",
    "{a}, and after that {b}",
    "{a}, and once that is done, {b}",
    "once you finish {ga}, {b}",
];
/// Parallel compositions said in other orders and frames: `{t}` and `{gt}` are the translation
/// part as an imperative and a gerund, `{r}` and `{gr}` the turn.
const PARALLEL_FORMS: [&str; 9] = [
    "{r} while {gt}",
    "while {gt}, {r}",
    "while {gr}, {t}",
    "{gr}, {t}",
    "{r} as you {t}",
    "{t} as you {r}",
    "{t} and {r} at the same time",
    "{r} and {t} at the same time",
    "{r} and {t} together",
];

/// A single part said as a gerund in a frame (`{g}`: "continue rotating right for 3 seconds"),
/// so that a turn's gerund does not only ever come with a translation, as it does in
/// [`PARALLEL_FORMS`] and the parallel connectives.
const SINGLE_GERUND_FORMS: [&str; 4] = ["{g}", "continue {g}", "resume {g}", "commence {g}"];

/// How a constrained part ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// After this many seconds (1 to 6).
    Seconds(u32),
    /// After this many footsteps (1 to 6).
    Steps(u32),
}

/// One primitive of an instruction, constrained or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Part {
    /// What it does.
    pub primitive: Primitive,
    /// When it ends (`None`: until the next part or command).
    pub constraint: Option<Constraint>,
}

/// A grammar instruction read into its parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A primitive or a constrained primitive.
    Single(Part),
    /// "A then B".
    Sequence(Part, Part),
    /// "T while G": a translation with a turn.
    Parallel(Part, Primitive),
}

impl Shape {
    /// Reads an instruction of the grammar into its parts, in any spelling the parser accepts
    /// (case, punctuation, "side-step", counts in words: "Side-step right for two steps.").
    ///
    /// # Errors
    /// The parser's error when `instruction` is not in the grammar.
    pub fn of(instruction: &str) -> Result<Self, ParseError> {
        crate::parse(instruction)?;
        let normalized = crate::parser::normalize(instruction);
        let instruction = normalized.as_str();
        if let Some((first, second)) = instruction.split_once(" then ") {
            return Ok(Self::Sequence(part(first)?, part(second)?));
        }
        if let Some((translation, gerund)) = instruction.split_once(" while ") {
            let turn = Primitive::ALL
                .into_iter()
                .find(|p| p.gerunds().contains(&gerund))
                .ok_or_else(|| unknown(gerund))?;
            return Ok(Self::Parallel(part(translation)?, turn));
        }
        Ok(Self::Single(part(instruction)?))
    }

    /// The shape said in the grammar's first phrasings, digits and connectives.
    pub fn canonical(&self) -> String {
        let say = |part: &Part| {
            let phrase = part.primitive.phrasings()[0];
            match part.constraint {
                None => phrase.to_string(),
                Some(c) => {
                    let (n, one, many) = match c {
                        Constraint::Seconds(n) => (n, "second", "seconds"),
                        Constraint::Steps(n) => (n, "step", "steps"),
                    };
                    format!("{phrase} for {n} {}", if n == 1 { one } else { many })
                }
            }
        };
        match self {
            Self::Single(p) => say(p),
            Self::Sequence(a, b) => format!("{} then {}", say(a), say(b)),
            Self::Parallel(t, turn) => format!("{} while {}", say(t), turn.gerunds()[0]),
        }
    }

    /// A parallel composition of a side-step and a turn the other way ("step right while
    /// turning left"): the order-aware embedding puts its "... and ... at the same time"
    /// wordings within a cosine of 0.995 of its swap's.
    pub fn turns_against_its_side_step(&self) -> bool {
        use Primitive::{StepLeft, StepRight, TurnLeft, TurnRight};
        matches!(
            self,
            Self::Parallel(part, turn)
                if matches!((part.primitive, turn), (StepLeft, TurnRight) | (StepRight, TurnLeft))
        )
    }
}

fn unknown(phrase: &str) -> ParseError {
    ParseError::UnknownBehavior {
        phrase: phrase.to_string(),
    }
}

/// One part of a normalized grammar instruction: a phrasing of a primitive, then maybe "for N
/// unit" (N in digits or words).
fn part(text: &str) -> Result<Part, ParseError> {
    let constrained = text.rsplit_once(" for ").and_then(|(phrase, tail)| {
        let (count, unit) = tail.split_once(' ')?;
        let n = crate::parser::parse_count(text, count).ok()?;
        let constraint = match unit {
            "second" | "seconds" => Constraint::Seconds(n),
            "step" | "steps" => Constraint::Steps(n),
            _ => return None,
        };
        Some((phrase, constraint))
    });
    let (phrase, constraint) = match constrained {
        Some((phrase, c)) => (phrase, Some(c)),
        None => (text, None),
    };
    let primitive = Primitive::ALL
        .into_iter()
        .find(|p| p.phrasings().contains(&phrase))
        .ok_or_else(|| unknown(phrase))?;
    Ok(Part {
        primitive,
        constraint,
    })
}

fn pick<'a>(options: &[&'a str], rng: &mut impl Rng) -> &'a str {
    options[rng.random_range(0..options.len())]
}

/// Every phrasing of `primitive` in `vocabulary`: for [`Vocabulary::Wide`] the grammar's,
/// [`extra_phrasings`] and [`wide_phrasings`].
pub fn all_phrasings(primitive: Primitive, vocabulary: Vocabulary) -> Vec<&'static str> {
    match vocabulary {
        Vocabulary::Wide => [
            primitive.phrasings(),
            extra_phrasings(primitive),
            wide_phrasings(primitive),
        ]
        .concat(),
        Vocabulary::Broad => broad_phrasings(primitive).to_vec(),
    }
}

/// Every gerund of a turn in `vocabulary`: for [`Vocabulary::Wide`] the grammar's,
/// [`extra_gerunds`] and [`wide_gerunds`].
pub fn all_gerunds(turn: Primitive, vocabulary: Vocabulary) -> Vec<&'static str> {
    match vocabulary {
        Vocabulary::Wide => [turn.gerunds(), extra_gerunds(turn), wide_gerunds(turn)].concat(),
        Vocabulary::Broad => broad_gerunds(turn).to_vec(),
    }
}

/// A count as a digit or a number word, even odds.
fn count(n: u32, rng: &mut impl Rng) -> String {
    match NUMBER_WORDS.get((n as usize).wrapping_sub(1)) {
        Some(word) if rng.random_bool(0.5) => word.to_string(),
        _ => n.to_string(),
    }
}

/// A duration or step count said one of several ways.
fn constraint_text(constraint: Constraint, rng: &mut impl Rng) -> String {
    let (n, forms, unit, other) = match constraint {
        Constraint::Seconds(n) => (
            n,
            &SECONDS_FORMS[..],
            ["second", "seconds"],
            ["sec", "secs"],
        ),
        Constraint::Steps(n) => (
            n,
            &STEPS_FORMS[..],
            ["step", "steps"],
            ["stride", "strides"],
        ),
    };
    if n == 1 && rng.random_bool(0.2) {
        return pick(&SINGLE_COUNT_FORMS, rng).replace("{u}", unit[0]);
    }
    let plural = usize::from(n != 1);
    pick(forms, rng)
        .replace("{n}", &count(n, rng))
        .replace("{u}", unit[plural])
        .replace("{s}", other[plural])
}

/// The phrasing `phrase` with its first verb as a gerund ("back up": "backing up"); `None` when
/// [`GERUNDS`] has no -ing form of that verb.
pub fn gerund(phrase: &str) -> Option<String> {
    let (verb, rest) = phrase.split_once(' ').unwrap_or((phrase, ""));
    let (_, ing) = GERUNDS.iter().find(|(v, _)| *v == verb)?;
    Some(format!("{ing} {rest}").trim_end().to_string())
}

/// `phrase` followed by `part`'s constraint said one of several ways, if it has one.
fn constrained(phrase: &str, part: Part, rng: &mut impl Rng) -> String {
    match part.constraint {
        None => phrase.to_string(),
        Some(c) => format!("{phrase} {}", constraint_text(c, rng)),
    }
}

/// A part said anew: one of its primitive's phrasings in `vocabulary` and its constraint, if
/// any.
fn part_text(part: Part, vocabulary: Vocabulary, rng: &mut impl Rng) -> String {
    if vocabulary == Vocabulary::Wide
        && let Some(text) = count_first(part, rng)
    {
        return text;
    }
    let phrase = pick(&all_phrasings(part.primitive, vocabulary), rng);
    constrained(phrase, part, rng)
}

/// The manners a part of `primitive` may be said with: [`STEADY_HEADING_MANNERS`] for a walk or
/// side-step, [`FAST_MANNERS`] for a run, none for the others.
fn manners(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::WalkForward
        | Primitive::WalkBackward
        | Primitive::StepLeft
        | Primitive::StepRight => &STEADY_HEADING_MANNERS,
        Primitive::RunForward => &FAST_MANNERS,
        _ => &[],
    }
}

/// A part of a single or sequential wording said anew ([`part_text`]); in
/// [`Vocabulary::Wide`], with probability [`MANNER_PROBABILITY`], followed by one of its
/// [`manners`], a run then said half the time in a walk forward's phrasing ("head forward for
/// two seconds at top speed"). No draw is spent on the manner for the other vocabulary or for
/// parts without manners.
fn part_text_with_manner(part: Part, vocabulary: Vocabulary, rng: &mut impl Rng) -> String {
    let manners = manners(part.primitive);
    if vocabulary != Vocabulary::Wide || manners.is_empty() || !rng.random_bool(MANNER_PROBABILITY)
    {
        return part_text(part, vocabulary, rng);
    }
    let said_as = if part.primitive == Primitive::RunForward && rng.random_bool(0.5) {
        Part {
            primitive: Primitive::WalkForward,
            ..part
        }
    } else {
        part
    };
    let text = part_text(said_as, vocabulary, rng);
    format!("{text} {}", pick(manners, rng))
}

/// Where a translation may go when its step count is said first ("three steps *to the left*");
/// "" for walking forward ("walk four steps"); empty for the others.
fn step_directions(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::WalkForward => &["forward", "ahead", ""],
        Primitive::WalkBackward => &["back", "backward", "backwards"],
        Primitive::StepLeft => &["left", "to the left", "to your left"],
        Primitive::StepRight => &["right", "to the right", "to your right"],
        _ => &[],
    }
}

/// The second part of a sequence said as its direction alone when its verb would repeat the
/// first's ("turn left for 3 seconds, then *right for 3 seconds*", "side step right, then *to
/// the left*"): the directions of `second` when both parts walk, both side-step or both turn;
/// empty otherwise.
fn elided_directions(first: Primitive, second: Primitive) -> &'static [&'static str] {
    use Primitive::*;
    let same_verb = matches!(
        (first, second),
        (WalkForward | WalkBackward, WalkForward | WalkBackward)
            | (StepLeft | StepRight, StepLeft | StepRight)
            | (TurnLeft | TurnRight, TurnLeft | TurnRight)
    );
    match second {
        _ if !same_verb => &[],
        WalkForward => &["forward", "ahead"],
        TurnLeft => &["left", "to the left"],
        TurnRight => &["right", "to the right"],
        translation => step_directions(translation),
    }
}

/// A translation with a step count said count first ([`COUNT_FIRST_FORMS`]), with probability
/// [`COUNT_FIRST_PROBABILITY`]; `None` otherwise, and for every other part without a draw.
fn count_first(part: Part, rng: &mut impl Rng) -> Option<String> {
    let Some(Constraint::Steps(n)) = part.constraint else {
        return None;
    };
    let directions = step_directions(part.primitive);
    if directions.is_empty() || !rng.random_bool(COUNT_FIRST_PROBABILITY) {
        return None;
    }
    let text = pick(&COUNT_FIRST_FORMS, rng)
        .replace("{n}", &count(n, rng))
        .replace("{u}", if n == 1 { "step" } else { "steps" })
        .replace("{d}", pick(directions, rng));
    Some(text.trim_end().to_string())
}

/// A part said anew as a gerund in `vocabulary` ("walking ahead for two seconds").
fn part_gerund(part: Part, vocabulary: Vocabulary, rng: &mut impl Rng) -> String {
    let gerunds: Vec<String> = all_phrasings(part.primitive, vocabulary)
        .into_iter()
        .filter_map(gerund)
        .collect();
    let phrase = &gerunds[rng.random_range(0..gerunds.len())];
    constrained(phrase, part, rng)
}

/// `form` with each `{key}` replaced by its text.
fn fill(form: &str, parts: &[(&str, String)]) -> String {
    parts.iter().fold(form.to_string(), |text, (key, value)| {
        text.replace(key, value)
    })
}

/// A random wide paraphrase of `shape`, its parts said from `vocabulary`; a single part is said
/// as a gerund in a frame ([`SINGLE_GERUND_FORMS`]) with probability `single_gerunds` (0 or
/// below: never, and no random draw is spent on it, so the wordings are as before the option
/// existed; above 1: always).
pub fn paraphrase(
    shape: &Shape,
    single_gerunds: f64,
    vocabulary: Vocabulary,
    rng: &mut impl Rng,
) -> String {
    let core = match *shape {
        Shape::Single(
            part @ Part {
                constraint: Some(c),
                ..
            },
        ) if rng.random_bool(0.2) => {
            format!(
                "{}, {}",
                constraint_text(c, rng),
                pick(&all_phrasings(part.primitive, vocabulary), rng)
            )
        }
        Shape::Single(part) if single_gerunds > 0.0 && rng.random_bool(single_gerunds.min(1.0)) => {
            fill(
                pick(&SINGLE_GERUND_FORMS, rng),
                &[("{g}", part_gerund(part, vocabulary, rng))],
            )
        }
        Shape::Single(part) => part_text_with_manner(part, vocabulary, rng),
        Shape::Sequence(first, second) if rng.random_bool(0.5) => {
            let form = pick(&SEQUENCE_FORMS, rng);
            let parts = [
                ("{ga}", part_gerund(first, vocabulary, rng)),
                ("{gb}", part_gerund(second, vocabulary, rng)),
                ("{a}", part_text_with_manner(first, vocabulary, rng)),
                ("{b}", part_text_with_manner(second, vocabulary, rng)),
            ];
            fill(form, &parts)
        }
        Shape::Parallel(translation, turn) if rng.random_bool(1.0 / 3.0) => {
            let turn_part = Part {
                primitive: turn,
                constraint: None,
            };
            let form = pick(&PARALLEL_FORMS, rng);
            let parts = [
                ("{gt}", part_gerund(translation, vocabulary, rng)),
                (
                    "{gr}",
                    pick(&all_gerunds(turn, vocabulary), rng).to_string(),
                ),
                ("{t}", part_text(translation, vocabulary, rng)),
                ("{r}", part_text(turn_part, vocabulary, rng)),
            ];
            fill(form, &parts)
        }
        Shape::Sequence(first, second) => {
            let connectives = [
                &SEQUENCE_CONNECTIVES[..],
                &EXTRA_SEQUENCE_CONNECTIVES,
                &WIDE_SEQUENCE_CONNECTIVES,
            ]
            .concat();
            let directions = elided_directions(first.primitive, second.primitive);
            let first = part_text_with_manner(first, vocabulary, rng);
            let connective = pick(&connectives, rng);
            let elide = vocabulary == Vocabulary::Wide && !directions.is_empty();
            let second = if elide && rng.random_bool(ELISION_PROBABILITY) {
                constrained(pick(directions, rng), second, rng)
            } else {
                part_text_with_manner(second, vocabulary, rng)
            };
            format!("{first}{connective}{second}")
        }
        Shape::Parallel(translation, turn) => {
            let translation = part_text(translation, vocabulary, rng);
            let (curved_imperatives, curved_gerunds) = match vocabulary {
                Vocabulary::Wide => curved_path_turns(turn),
                Vocabulary::Broad => (&[][..], &[][..]),
            };
            if rng.random_bool(0.5) {
                let connectives = [&PARALLEL_CONNECTIVES[..], &WIDE_PARALLEL_CONNECTIVES].concat();
                let connective = pick(&connectives, rng);
                let gerunds = [&all_gerunds(turn, vocabulary)[..], curved_gerunds].concat();
                format!("{translation}{connective}{}", pick(&gerunds, rng))
            } else {
                let conjunctions =
                    [&PARALLEL_CONJUNCTIONS[..], &WIDE_PARALLEL_CONJUNCTIONS].concat();
                let (between, after) = conjunctions[rng.random_range(0..conjunctions.len())];
                let imperatives =
                    [&all_phrasings(turn, vocabulary)[..], curved_imperatives].concat();
                let imperative = pick(&imperatives, rng);
                format!("{translation}{between}{imperative}{after}")
            }
        }
    };
    let prefixes = [&PREFIXES[..], &WIDE_PREFIXES].concat();
    let suffixes = [&SUFFIXES[..], &WIDE_SUFFIXES].concat();
    let prefix = if rng.random_bool(0.5) {
        pick(&prefixes, rng)
    } else {
        ""
    };
    let suffix = if rng.random_bool(0.3) {
        pick(&suffixes, rng)
    } else {
        ""
    };
    format!("{prefix}{core}{suffix}")
}

/// `count` distinct wide paraphrases of the grammar instruction `instruction`, the instruction
/// itself first (fewer when the draws run out); `single_gerunds` as in [`paraphrase`].
///
/// # Errors
/// As [`Shape::of`].
pub fn wide_wordings(
    instruction: &str,
    count: usize,
    single_gerunds: f64,
    rng: &mut impl Rng,
) -> Result<Vec<String>, ParseError> {
    let shape = Shape::of(instruction)?;
    Ok(distinct_draws(instruction, count, || {
        paraphrase(&shape, single_gerunds, Vocabulary::Wide, rng)
    }))
}

/// `count` distinct paraphrases of the grammar instruction `instruction` with every part said
/// in [`broad_phrasings`]' verbs (fewer when the draws run out; the instruction itself is not
/// among them).
///
/// # Errors
/// As [`Shape::of`].
pub fn broad_wordings(
    instruction: &str,
    count: usize,
    rng: &mut impl Rng,
) -> Result<Vec<String>, ParseError> {
    let shape = Shape::of(instruction)?;
    let mut said = distinct_draws(instruction, count + 1, || {
        paraphrase(&shape, 0.0, Vocabulary::Broad, rng)
    });
    said.remove(0);
    Ok(said)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_side_step_with_a_turn_the_other_way_is_told_apart() -> Result<(), ParseError> {
        for (instruction, against) in [
            ("step right while turning left", true),
            ("step left for 2 seconds while turning right", true),
            ("step left while turning left", false),
            ("walk forward while turning left", false),
            ("step right then turn left", false),
            ("step right", false),
        ] {
            assert_eq!(
                Shape::of(instruction)?.turns_against_its_side_step(),
                against,
                "{instruction}"
            );
        }
        Ok(())
    }
    use crate::augment::word_check;
    use crate::generator;
    use crate::grammar::Category;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Words of the order and framing forms that are common English function words, allowed
    /// although the paraphrase sets use some of them: a paraphrase of a sequence can hardly
    /// avoid "after" or "first".
    const FUNCTION_WORDS: [&str; 17] = [
        "after", "before", "first", "start", "begin", "by", "once", "that", "is", "done", "finish",
        "as", "same", "time", "at", "together", "go",
    ];

    /// `text` without its `{placeholders}`.
    fn without_placeholders(text: &str) -> String {
        text.split('{')
            .map(|piece| piece.split_once('}').map_or(piece, |(_, rest)| rest))
            .collect()
    }

    /// Whether a word may appear in a training phrasing that must avoid the paraphrase sets
    /// `sets`: the grammar's words and gerunds, and the function words, are always allowed.
    fn training_word_allowed(sets: &[&str]) -> impl Fn(&str) -> bool + use<> {
        let grammar_gerunds: Vec<String> = Primitive::ALL
            .iter()
            .flat_map(|p| p.phrasings().iter().copied().filter_map(gerund))
            .collect();
        let grammar_words: Vec<&str> = grammar_gerunds.iter().flat_map(|g| g.split(' ')).collect();
        let common = [
            &["you", "for", "s", "d", "i"][..],
            &FUNCTION_WORDS,
            &grammar_words,
        ]
        .concat();
        word_check::allowed_words(&common, sets)
    }

    #[test]
    fn every_primitive_has_gerunds_and_every_verb_its_ing_form() {
        for vocabulary in [Vocabulary::Wide, Vocabulary::Broad] {
            for p in Primitive::ALL {
                let phrasings = all_phrasings(p, vocabulary);
                let gerunds: Vec<String> = phrasings.iter().copied().filter_map(gerund).collect();
                assert!(gerunds.len() >= 4, "{p:?}: {gerunds:?}");
                for phrase in phrasings {
                    assert!(
                        gerund(phrase).is_some() || phrase.starts_with("side step"),
                        "no gerund of '{phrase}'"
                    );
                }
            }
        }
        assert_eq!(gerund("back up").as_deref(), Some("backing up"));
        assert_eq!(gerund("run").as_deref(), Some("running"));
    }

    #[test]
    fn wide_words_avoid_the_words_of_the_paraphrase_sets() {
        let allowed = training_word_allowed(&word_check::WIDE_CHECKED_SETS);
        let wide_ing: Vec<String> = Primitive::ALL
            .iter()
            .flat_map(|&p| {
                all_phrasings(p, Vocabulary::Wide)
                    .into_iter()
                    .filter_map(gerund)
            })
            .collect();
        let forms: Vec<String> = SEQUENCE_FORMS
            .iter()
            .chain(&PARALLEL_FORMS)
            .chain(&SINGLE_GERUND_FORMS)
            .map(|f| without_placeholders(f))
            .chain(wide_ing)
            .collect();
        let phrasings = Primitive::ALL
            .iter()
            .flat_map(|&p| {
                let (curved, curving) = curved_path_turns(p);
                wide_phrasings(p)
                    .iter()
                    .chain(wide_gerunds(p))
                    .chain(curved)
                    .chain(curving)
            })
            .map(|s| s.to_string())
            .chain(forms);
        let conjunctions = WIDE_PARALLEL_CONJUNCTIONS.iter().flat_map(|(b, a)| [b, a]);
        let directions = Primitive::ALL.iter().flat_map(|&p| step_directions(p));
        let fixed = SECONDS_FORMS
            .iter()
            .chain(&STEPS_FORMS)
            .chain(&SINGLE_COUNT_FORMS)
            .chain(&COUNT_FIRST_FORMS)
            .chain(directions)
            .chain(&WIDE_SEQUENCE_CONNECTIVES)
            .chain(&WIDE_PARALLEL_CONNECTIVES)
            .chain(conjunctions)
            .chain(&WIDE_PREFIXES)
            .chain(&WIDE_SUFFIXES)
            .chain(&STEADY_HEADING_MANNERS)
            .chain(&FAST_MANNERS)
            .map(|s| s.to_string());
        for text in phrasings.chain(fixed) {
            let text = without_placeholders(&text);
            for word in word_check::words(&text) {
                assert!(
                    allowed(word),
                    "'{word}' of '{text}' is a word of the paraphrase sets"
                );
            }
        }
        for p in Primitive::ALL {
            for phrase in wide_phrasings(p) {
                assert!(
                    crate::parse(phrase).is_err(),
                    "'{phrase}' is in the grammar"
                );
                assert!(!extra_phrasings(p).contains(phrase), "'{phrase}' twice");
            }
        }
    }

    #[test]
    fn broad_words_avoid_the_words_of_the_held_out_and_fresh_sets() {
        let allowed = training_word_allowed(&[
            "paraphrases_heldout.jsonl",
            "paraphrases_fresh40.jsonl",
            "paraphrases_fresh42.jsonl",
        ]);
        let gerunds = Primitive::ALL.iter().flat_map(|&p| {
            all_phrasings(p, Vocabulary::Broad)
                .into_iter()
                .filter_map(gerund)
        });
        let texts = Primitive::ALL
            .iter()
            .flat_map(|&p| broad_phrasings(p).iter().chain(broad_gerunds(p)))
            .map(|s| s.to_string())
            .chain(gerunds);
        for text in texts {
            for word in word_check::words(&text) {
                assert!(
                    allowed(word),
                    "'{word}' of '{text}' is a word of the held-out or fresh set"
                );
            }
        }
        for p in Primitive::ALL {
            let wide = all_phrasings(p, Vocabulary::Wide);
            for phrase in broad_phrasings(p) {
                assert!(
                    crate::parse(phrase).is_err(),
                    "'{phrase}' is in the grammar"
                );
                assert!(!wide.contains(phrase), "'{phrase}' is a wide phrasing");
            }
            for g in broad_gerunds(p) {
                assert!(!all_gerunds(p, Vocabulary::Wide).contains(g), "'{g}' twice");
            }
        }
    }

    #[test]
    fn broad_wordings_say_every_part_in_a_broad_verb() {
        let broad_verb = |text: &str, primitive: Primitive| {
            let phrasings = broad_phrasings(primitive);
            let gerunds = phrasings.iter().copied().filter_map(gerund);
            phrasings
                .iter()
                .chain(broad_gerunds(primitive))
                .map(|p| p.to_string())
                .chain(gerunds)
                .any(|p| text.contains(&p))
        };
        let seeded = || ChaCha8Rng::seed_from_u64(5);
        for (instruction, parts) in [
            ("pivot right", &[][..]),
            ("turn right", &[Primitive::TurnRight][..]),
            ("step left for 3 steps", &[Primitive::StepLeft][..]),
            (
                "walk forward while turning left",
                &[Primitive::WalkForward, Primitive::TurnLeft][..],
            ),
            (
                "stop for 2 seconds then walk backward",
                &[Primitive::Stop, Primitive::WalkBackward][..],
            ),
        ] {
            let Ok(said) = broad_wordings(instruction, 12, &mut seeded()) else {
                assert!(parts.is_empty(), "{instruction} is in the grammar");
                continue;
            };
            assert_eq!(said.len(), 12, "{said:?}");
            assert_eq!(
                said,
                broad_wordings(instruction, 12, &mut seeded()).unwrap()
            );
            let distinct: std::collections::HashSet<&String> = said.iter().collect();
            assert_eq!(distinct.len(), said.len());
            for text in &said {
                assert_ne!(text, instruction);
                for &p in parts {
                    assert!(broad_verb(text, p), "'{text}' says {p:?} in no broad verb");
                }
            }
        }
    }

    #[test]
    fn every_grammar_instruction_reads_into_parts_that_mean_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut instructions: Vec<String> = [Category::Primitive, Category::Constrained]
            .iter()
            .flat_map(|&c| generator::instructions(c).iter().cloned())
            .collect();
        instructions
            .extend((0..3000).map(|_| generator::sample(Category::Composition, &mut rng).into()));
        for instruction in &instructions {
            let shape = Shape::of(instruction).expect(instruction);
            assert_eq!(
                crate::parse(&shape.canonical()),
                crate::parse(instruction),
                "{instruction}"
            );
        }
        assert!(matches!(
            Shape::of("walk forward for 3 steps then turn left"),
            Ok(Shape::Sequence(
                Part {
                    primitive: Primitive::WalkForward,
                    constraint: Some(Constraint::Steps(3))
                },
                Part {
                    primitive: Primitive::TurnLeft,
                    constraint: None
                }
            ))
        ));
        assert_eq!(
            Shape::of("Side-step right for two steps, then turn left.")
                .ok()
                .map(|shape| shape.canonical()),
            Some("step right for 2 steps then turn left".to_string())
        );
        assert!(Shape::of("do a backflip").is_err());
    }

    #[test]
    fn wide_wordings_are_distinct_reproducible_and_keep_the_counts() {
        let instruction = "step left for 3 steps then turn right for 2 seconds";
        let all = wide_wordings(instruction, 40, 0.0, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(all[0], instruction);
        assert_eq!(all.len(), 40);
        let distinct: std::collections::HashSet<&String> = all.iter().collect();
        assert_eq!(distinct.len(), all.len());
        let again = wide_wordings(instruction, 40, 0.0, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(all, again, "same seed, same wordings");
        let said = |text: &str, n: &str, word: &str| text.contains(n) || text.contains(word);
        for text in &all {
            assert!(said(text, "3", "three") && said(text, "2", "two"), "{text}");
            assert!(
                !text.contains("forward") && !text.contains("backward"),
                "{text}"
            );
        }
        let wide = all.iter().filter(|t| {
            wide_phrasings(Primitive::StepLeft)
                .iter()
                .chain(wide_phrasings(Primitive::TurnRight))
                .any(|p| t.contains(p))
        });
        assert!(wide.count() >= 10, "{all:?}");
        assert!(wide_wordings("fly away", 4, 0.0, &mut ChaCha8Rng::seed_from_u64(1)).is_err());
    }

    /// Whether every text holds the count, as a digit or a word.
    fn all_say_count(texts: &[&String], digit: char, word: &str) -> bool {
        texts.iter().all(|t| t.contains(digit) || t.contains(word))
    }

    #[test]
    fn translations_counted_in_steps_are_sometimes_said_count_first() {
        let seeded = || ChaCha8Rng::seed_from_u64(5);
        let count_first = |text: &String| {
            ["steps left", "steps to the left", "steps to your left"]
                .iter()
                .any(|form| text.contains(form))
        };
        let sidestep = wide_wordings("step left for 3 steps", 60, 0.0, &mut seeded()).unwrap();
        let first: Vec<&String> = sidestep.iter().filter(|t| count_first(t)).collect();
        assert!(first.len() >= 4, "{sidestep:?}");
        assert!(all_say_count(&first, '3', "three"), "{first:?}");
        for instruction in ["turn left for 3 steps", "step left for 3 seconds"] {
            let said = wide_wordings(instruction, 60, 0.0, &mut seeded()).unwrap();
            assert!(!said.iter().any(count_first), "{said:?}");
        }
        let broad = broad_wordings("step left for 3 steps", 12, &mut seeded()).unwrap();
        assert!(!broad.iter().any(count_first), "{broad:?}");
    }

    #[test]
    fn a_repeated_verb_is_sometimes_left_out_of_the_second_part() {
        let seeded = || ChaCha8Rng::seed_from_u64(6);
        let turns = "turn left for 3 seconds then turn right for 2 seconds";
        let said = wide_wordings(turns, 60, 0.0, &mut seeded()).unwrap();
        let elided: Vec<&String> = said
            .iter()
            .filter(|t| {
                SEQUENCE_CONNECTIVES
                    .iter()
                    .chain(&EXTRA_SEQUENCE_CONNECTIVES)
                    .chain(&WIDE_SEQUENCE_CONNECTIVES)
                    .any(|c| {
                        t.contains(&format!("{c}right")) || t.contains(&format!("{c}to the right"))
                    })
            })
            .collect();
        assert!(elided.len() >= 3, "{said:?}");
        assert!(all_say_count(&elided, '2', "two"), "{elided:?}");
        for other in ["walk forward then turn right", "step left then turn right"] {
            let said = wide_wordings(other, 60, 0.0, &mut seeded()).unwrap();
            assert!(
                !said
                    .iter()
                    .any(|t| t.contains("then right") || t.contains("then to the right")),
                "{said:?}"
            );
        }
    }

    #[test]
    fn translations_are_sometimes_said_without_turning_and_runs_at_top_speed() {
        let seeded = || ChaCha8Rng::seed_from_u64(7);
        let says_any = |text: &String, manners: &[&str]| manners.iter().any(|m| text.contains(m));
        let sidestep =
            wide_wordings("step left then walk forward", 60, 0.0, &mut seeded()).unwrap();
        let steady = sidestep
            .iter()
            .filter(|t| says_any(t, &STEADY_HEADING_MANNERS))
            .count();
        assert!(steady >= 4, "{sidestep:?}");
        let run = wide_wordings("run forward for 2 seconds", 60, 0.0, &mut seeded()).unwrap();
        let walk_phrasings = all_phrasings(Primitive::WalkForward, Vocabulary::Wide);
        let fast: Vec<&String> = run.iter().filter(|t| says_any(t, &FAST_MANNERS)).collect();
        assert!(
            fast.iter()
                .any(|t| walk_phrasings.iter().any(|w| t.contains(w))),
            "{fast:?}"
        );
        assert!(all_say_count(&fast, '2', "two"), "{fast:?}");
        for (instruction, manners) in [
            ("step left while turning right", &STEADY_HEADING_MANNERS),
            ("turn left for 2 seconds", &STEADY_HEADING_MANNERS),
            ("walk forward for 2 seconds", &FAST_MANNERS),
        ] {
            let said = wide_wordings(instruction, 60, 0.0, &mut seeded()).unwrap();
            assert!(!said.iter().any(|t| says_any(t, manners)), "{said:?}");
        }
        let broad = broad_wordings("run forward", 12, &mut seeded()).unwrap();
        assert!(
            !broad.iter().any(|t| says_any(t, &FAST_MANNERS)),
            "{broad:?}"
        );
    }

    #[test]
    fn curved_paths_say_only_the_turn_of_a_parallel_composition() {
        let seeded = || ChaCha8Rng::seed_from_u64(8);
        let curved = |text: &String, turn: Primitive| {
            let (imperatives, gerunds) = curved_path_turns(turn);
            imperatives.iter().chain(gerunds).any(|c| text.contains(c))
        };
        let parallel = "walk forward while turning left";
        let said = wide_wordings(parallel, 60, 0.0, &mut seeded()).unwrap();
        assert!(
            said.iter()
                .filter(|t| curved(t, Primitive::TurnLeft))
                .count()
                >= 3,
            "{said:?}"
        );
        assert!(
            !said.iter().any(|t| curved(t, Primitive::TurnRight)),
            "{said:?}"
        );
        for other in [
            "turn left",
            "turn left for 3 seconds",
            "walk forward then turn left",
        ] {
            let said = wide_wordings(other, 60, 0.5, &mut seeded()).unwrap();
            assert!(
                !said.iter().any(|t| curved(t, Primitive::TurnLeft)),
                "{said:?}"
            );
        }
        let broad = broad_wordings(parallel, 24, &mut seeded()).unwrap();
        assert!(
            !broad.iter().any(|t| curved(t, Primitive::TurnLeft)),
            "{broad:?}"
        );
    }

    #[test]
    fn single_gerunds_say_single_parts_as_gerunds_and_leave_compositions_alone() {
        let seeded = || ChaCha8Rng::seed_from_u64(3);
        let turn_gerunds: Vec<String> = all_phrasings(Primitive::TurnRight, Vocabulary::Wide)
            .into_iter()
            .filter_map(gerund)
            .collect();
        let is_gerund = |text: &str| turn_gerunds.iter().any(|g| text.contains(g.as_str()));
        let said = wide_wordings("turn right", 24, 1.0, &mut seeded()).unwrap();
        assert_eq!(said.len(), 24);
        assert!(said[1..].iter().all(|t| is_gerund(t)), "{said:?}");
        let single = "turn right for 3 seconds";
        let said = wide_wordings(single, 24, 1.0, &mut seeded()).unwrap();
        assert!(said.iter().all(|t| t.contains('3') || t.contains("three")));
        let duration_first = said.iter().filter(|t| !is_gerund(t)).count();
        assert!(duration_first <= 10, "{said:?}");
        let imperative = wide_wordings(single, 24, 0.0, &mut seeded()).unwrap();
        assert_ne!(said, imperative);
        for composition in [
            "walk forward while turning left",
            "step left for 2 steps then stop",
        ] {
            assert_eq!(
                wide_wordings(composition, 16, 1.0, &mut seeded()).unwrap(),
                wide_wordings(composition, 16, 0.0, &mut seeded()).unwrap(),
                "{composition}"
            );
        }
    }
}
