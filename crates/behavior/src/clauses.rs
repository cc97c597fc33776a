//! Reading a composition said in new words clause by clause.
//!
//! A sentence embedding blurs which direction goes with which verb: under MiniLM "step right and
//! turn left at the same time" lies within a cosine of 0.995 of the same sentence with the two
//! directions swapped, and every transformer trained here reads both the same way. Said alone,
//! each part is easy: the transformer reads single commands in new words, and the grammar's own
//! compositions, near-perfectly. So an instruction outside the grammar that joins two commands
//! with a connective ("then", "after that", "followed by", "before", "after ...", "while",
//! "as you", "... at the same time", a trailing gerund, a plain "and") is [`split`] there by
//! rules over its text; each clause is read by the transformer's own instruction encoder as the
//! nearest single instruction of the grammar ([`ClauseReader`]); and the two are put back
//! together as the grammar's canonical composition ([`compose`]), whose embedding then drives
//! the transformer. An instruction that does not split, or whose clauses do not make a valid
//! composition, is left to the whole-sentence path.

use candle_core::{Device, Tensor};

use crate::augment;
use crate::grammar::Primitive;
use crate::lexicon;
use crate::paraphrase::{self, Part, Shape, Vocabulary};
use crate::training::{BehaviorError, TrainedBehavior};
use crate::{Category, generator, parse};

/// How the two clauses of a split instruction are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// One after the other ("A, then B", "B after A-ing").
    Sequence,
    /// At the same time ("A while B", "A, B-ing", "A and B at once").
    Parallel,
    /// A plain "and": at the same time when the clauses, each read as its nearest single
    /// instruction, are a translation and an unconstrained turn; any other pair ("stop walking
    /// and stay there") is left to the whole sentence.
    And,
}

/// An instruction split at its connective into two clauses, in the order they are to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClauseSplit {
    /// The clause that runs first (for a parallel composition, the one said first).
    pub first: String,
    /// The other clause.
    pub second: String,
    /// How they are joined.
    pub relation: Relation,
}

/// How a connective joins the text before it and the text after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Join {
    /// The text before runs first.
    Sequence,
    /// The text after runs first ("stop after walking forward").
    Reversed,
    /// At the same time.
    Parallel,
}

/// Connectives beyond the paraphrase generator's ([`connectives`]), and how they join.
const CONNECTIVES: [(&str, Join); 50] = [
    (", and once that is done, ", Join::Sequence),
    (", once that is done, ", Join::Sequence),
    (", once that's done, ", Join::Sequence),
    (", when you're done, ", Join::Sequence),
    (" when you're done, ", Join::Sequence),
    (", and when you've done that, ", Join::Sequence),
    (" and when you've done that, ", Join::Sequence),
    (", when you've done that, ", Join::Sequence),
    (", and when the time's up, ", Join::Sequence),
    (" and when the time's up, ", Join::Sequence),
    (" and follow that with ", Join::Sequence),
    (" and follow it up with ", Join::Sequence),
    (" and follow with ", Join::Sequence),
    (" and finish with ", Join::Sequence),
    (" and once that is done, ", Join::Sequence),
    (", and once you've done that, ", Join::Sequence),
    (" and once you've done that, ", Join::Sequence),
    (", once you've done that, ", Join::Sequence),
    (" and once that's done, ", Join::Sequence),
    (" and once that is done ", Join::Sequence),
    (" and finish by ", Join::Sequence),
    (" and end by ", Join::Sequence),
    (" and follow that by ", Join::Sequence),
    (" and follow up by ", Join::Sequence),
    (" and after that ", Join::Sequence),
    (", after that, ", Join::Sequence),
    (" after that, ", Join::Sequence),
    (", and when that's done, ", Join::Sequence),
    (" and when that's done, ", Join::Sequence),
    (", when that's done, ", Join::Sequence),
    (", after that ", Join::Sequence),
    (" after that ", Join::Sequence),
    (", afterwards ", Join::Sequence),
    (" afterwards ", Join::Sequence),
    (", after which ", Join::Sequence),
    (" after which ", Join::Sequence),
    (", next, ", Join::Sequence),
    (", next ", Join::Sequence),
    (" and finally ", Join::Sequence),
    (", finally ", Join::Sequence),
    (" and when you're done, ", Join::Sequence),
    (" subsequently ", Join::Sequence),
    (" before ", Join::Sequence),
    (" once you've ", Join::Reversed),
    (" once you have ", Join::Reversed),
    (" after ", Join::Reversed),
    (", as you ", Join::Parallel),
    (" as you ", Join::Parallel),
    (", all while ", Join::Parallel),
    (", meanwhile ", Join::Parallel),
];

/// Every connective: [`CONNECTIVES`] and the paraphrase generator's (those of its sequences,
/// its parallel compositions' connectives, and its conjunctions of a translation and a turn
/// that need no ending; ", " before a gerund is [`split`]'s own rule).
fn connectives() -> Vec<(&'static str, Join)> {
    let sequence = augment::SEQUENCE_CONNECTIVES
        .iter()
        .chain(&augment::EXTRA_SEQUENCE_CONNECTIVES)
        .chain(&paraphrase::WIDE_SEQUENCE_CONNECTIVES);
    let parallel = augment::PARALLEL_CONNECTIVES
        .iter()
        .chain(&paraphrase::WIDE_PARALLEL_CONNECTIVES)
        .copied()
        .chain(
            augment::PARALLEL_CONJUNCTIONS
                .iter()
                .chain(&paraphrase::WIDE_PARALLEL_CONJUNCTIONS)
                .filter(|(_, ending)| ending.is_empty())
                .map(|(conjunction, _)| *conjunction),
        )
        .filter(|connective| *connective != ", ");
    CONNECTIVES
        .into_iter()
        .chain(sequence.map(|c| (*c, Join::Sequence)))
        .chain(parallel.map(|c| (c, Join::Parallel)))
        .collect()
}

/// Endings that make a plain "and" a sequence ("turn left and walk forward after that").
const SEQUENCE_ENDINGS: [&str; 4] = [" after that", " afterwards", " afterward", " next"];

/// Endings that make a plain "and" parallel ("step right and turn left at the same time"),
/// beyond the endings of the paraphrase generator's conjunctions ([`together_endings`]).
const TOGETHER_ENDINGS: [&str; 6] = [
    " at the same time",
    " all at once",
    " at once",
    " as well",
    " too",
    " in parallel",
];

/// [`TOGETHER_ENDINGS`] and the paraphrase generator's.
fn together_endings() -> Vec<&'static str> {
    let generated = augment::PARALLEL_CONJUNCTIONS
        .iter()
        .chain(&paraphrase::WIDE_PARALLEL_CONJUNCTIONS)
        .map(|(_, ending)| *ending)
        .filter(|ending| !ending.is_empty());
    let mut endings: Vec<&str> = TOGETHER_ENDINGS.into_iter().chain(generated).collect();
    endings.dedup();
    endings
}

/// Words that say which way a turn goes: the clause read as the turn of a parallel
/// composition has one ("go forward, keeping your heading" is no turn).
const TURN_DIRECTIONS: [&str; 11] = [
    "left",
    "right",
    "leftward",
    "rightward",
    "leftwards",
    "rightwards",
    "clockwise",
    "counterclockwise",
    "anticlockwise",
    "port",
    "starboard",
];

/// Whether `text` has one of `words` as a word.
pub(crate) fn says_any(text: &str, words: &[&str]) -> bool {
    text.split(|c: char| !c.is_alphanumeric())
        .any(|word| words.contains(&word))
}

/// Whether `clause` says a direction a turn can go.
fn says_turn_direction(clause: &str) -> bool {
    says_any(clause, &TURN_DIRECTIONS)
}

/// Words at the end of an instruction or a clause that say nothing about the behavior (and,
/// for [`clause`] and [`without_fillers`], the paraphrase generator's manners that keep a
/// heading, " without turning", which only single commands and sequences take).
const TRAILING_FILLERS: [&str; 13] = [
    " nice and slow",
    " nice and easy",
    " nice and steady",
    " slow and steady",
    " as you go",
    " as you move",
    " as you do so",
    " as you do that",
    " as you do it",
    " as you do",
    " while you do",
    " along the way",
    " on the way",
];

/// Words that start a clause which leaves out its verb ("sidestep right, then to the left";
/// "turn left for 2 seconds, then right for 2 seconds"): it takes the other clause's.
const ELIDED_VERB_STARTS: [&str; 14] = [
    "to",
    "left",
    "right",
    "backward",
    "backwards",
    "forward",
    "forwards",
    "ahead",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
];

/// Words at a clause's start that say nothing about the behavior.
const LEADING_FILLERS: [&str; 16] = [
    "first of all, ",
    "first, ",
    "first ",
    "to begin, ",
    "start by ",
    "begin by ",
    "then ",
    "and ",
    "also ",
    "you finish ",
    "you've finished ",
    "you have finished ",
    "you're done ",
    "you've ",
    "you have ",
    "you ",
];

/// `text` in the form the stack reads every command in: lower case, `;` and a sentence's end
/// within it (". ", "! ", "? ") as `,`, no space before a comma, single spaces, no end
/// punctuation ("Slide to your right, please!" as "slide to your right, please"; "Back up. Then
/// stop." as "back up, then stop"). Every wording the transformer is taught is in this form; the
/// embedder is uncased already, but a final "." or "!" is a token of its own that moves the
/// embedding.
pub fn tidy(text: &str) -> String {
    let lowered = sentence_ends_as_commas(&text.to_lowercase())
        .replace(';', ",")
        .replace(" ,", ",");
    let spaced = lowered.replace(',', ", ");
    let single = spaced.split_whitespace().collect::<Vec<_>>().join(" ");
    single
        .trim_end_matches(['.', '!', '?', ','])
        .trim()
        .to_string()
}

/// `text` with every run of ".", "!" and "?" that a space follows as ","; a final run, and
/// one inside a word or number ("2.5"), is kept.
fn sentence_ends_as_commas(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if !matches!(c, '.' | '!' | '?') {
            out.push(c);
            continue;
        }
        let mut run = String::from(c);
        while let Some(&next @ ('.' | '!' | '?')) = chars.peek() {
            run.push(next);
            chars.next();
        }
        if chars.peek().is_some_and(|next| next.is_whitespace()) {
            out.push(',');
        } else {
            out.push_str(&run);
        }
    }
    out
}

/// `text` without the politeness and fillers around the whole instruction: the paraphrase
/// generator's prefixes ("please ", "would you ") and suffixes (" for me", " right now"), the
/// longest first, and [`TRAILING_FILLERS`].
fn without_fillers(mut text: String) -> String {
    let longest_first = |mut words: Vec<String>| {
        words.sort_by_key(|w| std::cmp::Reverse(w.len()));
        words
    };
    let prefixes = longest_first(
        augment::PREFIXES
            .iter()
            .chain(&paraphrase::WIDE_PREFIXES)
            .map(|p| p.to_string())
            .collect(),
    );
    let suffixes = longest_first(
        augment::SUFFIXES
            .iter()
            .chain(&paraphrase::WIDE_SUFFIXES)
            .chain(&TRAILING_FILLERS)
            .map(|s| s.to_string())
            .chain(heading_manners())
            .collect(),
    );
    loop {
        let before = text.len();
        if let Some(rest) = prefixes.iter().find_map(|p| text.strip_prefix(p.as_str())) {
            text = rest.trim().to_string();
        }
        if let Some(rest) = suffixes.iter().find_map(|s| text.strip_suffix(s.as_str())) {
            text = rest.trim().trim_end_matches(',').trim().to_string();
        }
        if text.len() == before {
            return text;
        }
    }
}

/// Words ending in "-ing" that start a constraint, not a behavior ("lasting 3 seconds, ...").
const CONSTRAINT_WORDS: [&str; 4] = ["during", "lasting", "taking", "spending"];

/// The paraphrase generator's manners that keep a heading, as endings (" without turning").
fn heading_manners() -> impl Iterator<Item = String> {
    paraphrase::STEADY_HEADING_MANNERS
        .iter()
        .map(|manner| format!(" {manner}"))
}

/// Whether `text` starts with a gerund of a behavior ("turning left", "veering right").
fn starts_with_gerund(text: &str) -> bool {
    text.split(' ').next().is_some_and(|word| {
        word.len() > 4 && word.ends_with("ing") && !CONSTRAINT_WORDS.contains(&word)
    })
}

/// A clause without the fillers around it, or `None` when nothing is left.
fn clause(text: &str) -> Option<String> {
    let mut clause = text.trim().trim_matches(',').trim().to_string();
    let endings: Vec<String> = TRAILING_FILLERS
        .iter()
        .chain(&together_endings())
        .map(|e| e.to_string())
        .chain(heading_manners())
        .collect();
    loop {
        let before = clause.len();
        for filler in LEADING_FILLERS {
            if let Some(rest) = clause.strip_prefix(filler) {
                clause = rest.trim().to_string();
            }
        }
        for filler in &endings {
            if let Some(rest) = clause.strip_suffix(filler.as_str()) {
                clause = rest.trim().trim_end_matches(',').trim().to_string();
            }
        }
        if clause.len() == before {
            break;
        }
    }
    if starts_with_gerund(&clause)
        && let Some((gerund, _)) = clause.split_once(" as you ")
    {
        clause = gerund.to_string();
    }
    (!clause.is_empty()).then_some(clause)
}

/// `later` (said after `earlier`) with the verb of `earlier` when it leaves its own out.
fn with_verb_of(earlier: &str, later: String) -> String {
    let elided = later
        .split(' ')
        .next()
        .is_some_and(|word| ELIDED_VERB_STARTS.contains(&word));
    match earlier.split(' ').next() {
        Some(verb) if elided => format!("{verb} {later}"),
        _ => later,
    }
}

/// The split of `before` and `after` (in the order said) joined by `join`.
fn joined(before: &str, after: &str, join: Join, relation: Relation) -> Option<ClauseSplit> {
    let before = clause(before)?;
    let after = with_verb_of(&before, clause(after)?);
    let (first, second) = match join {
        Join::Reversed => (after, before),
        Join::Sequence | Join::Parallel => (before, after),
    };
    Some(ClauseSplit {
        first,
        second,
        relation,
    })
}

/// A leading subordinate clause: "after X, Y", "once X, Y" (X then Y); "before X, Y" (Y then
/// X); "while X, Y", "as X, Y", "X-ing ..., Y" (together).
fn leading_clause(text: &str) -> Option<ClauseSplit> {
    let (head, tail) = text.split_once(", ")?;
    let sequence = |head: &str, tail: &str| {
        Some(ClauseSplit {
            first: clause(head)?,
            second: clause(tail)?,
            relation: Relation::Sequence,
        })
    };
    if let Some(subordinate) = ["after ", "once "]
        .iter()
        .find_map(|l| head.strip_prefix(l))
    {
        return sequence(subordinate, tail);
    }
    if let Some(subordinate) = head.strip_prefix("before ") {
        return sequence(tail, subordinate);
    }
    let subordinate = ["while ", "as "]
        .iter()
        .find_map(|l| head.strip_prefix(l))
        .or(starts_with_gerund(head).then_some(head))?;
    Some(ClauseSplit {
        first: clause(subordinate)?,
        second: clause(tail)?,
        relation: Relation::Parallel,
    })
}

/// The earliest connective in `text` (the longest of those starting there), with the text
/// before and after it: ", " before a gerund ("walk forward, turning left") counts as a
/// parallel connective, and "as you can" as none.
fn earliest_connective(text: &str) -> Option<(&str, &str, Join)> {
    let mut found: Option<(usize, usize, Join)> = None;
    let mut consider = |start: usize, len: usize, join: Join| {
        let better = found.is_none_or(|(s, l, _)| start < s || (start == s && len > l));
        if better {
            found = Some((start, len, join));
        }
    };
    for (connective, join) in connectives() {
        for (start, _) in text.match_indices(connective) {
            let after = &text[start + connective.len()..];
            if connective.ends_with("as you ") && (after == "can" || after.starts_with("can ")) {
                continue;
            }
            consider(start, connective.len(), join);
            break;
        }
    }
    if let Some(start) = text
        .match_indices(", ")
        .map(|(start, _)| start)
        .find(|&start| starts_with_gerund(&text[start + 2..]))
    {
        consider(start, 2, Join::Parallel);
    }
    found.map(|(start, len, join)| (&text[..start], &text[start + len..], join))
}

/// The two clauses of `text` and how they are joined, or `None` when it names one command (no
/// connective, or an empty side). Connectives are the paraphrase generator's and
/// [`CONNECTIVES`]; a plain "and" is [`Relation::Parallel`] before a [`together_endings`]
/// ending, [`Relation::Sequence`] before a [`SEQUENCE_ENDINGS`] one, else [`Relation::And`];
/// without an "and", a "but" between a turn and a clause that says none, each saying a
/// direction and neither negated, is [`Relation::And`] too ("sidestep left but rotate right";
/// not "pirouette right, but slow").
pub fn split(text: &str) -> Option<ClauseSplit> {
    let text = without_fillers(tidy(text));
    if let Some(split) = leading_clause(&text) {
        return Some(split);
    }
    if let Some(rest) = SEQUENCE_ENDINGS
        .iter()
        .find_map(|end| text.strip_suffix(end))
        && let Some((before, after)) = rest.split_once(" and ")
    {
        return joined(before, after, Join::Sequence, Relation::Sequence);
    }
    if let Some((before, after, join)) = earliest_connective(&text) {
        let relation = match join {
            Join::Parallel => Relation::Parallel,
            Join::Sequence | Join::Reversed => Relation::Sequence,
        };
        return joined(before, after, join, relation);
    }
    if let Some((before, after)) = text.split_once(" and ") {
        let relation = if together_endings().iter().any(|end| after.ends_with(end)) {
            Relation::Parallel
        } else {
            Relation::And
        };
        return joined(before, after, Join::Parallel, relation);
    }
    let (before, after) = text.split_once(" but ")?;
    let one_turn = says_turn(before) != says_turn(after);
    let directed = [before, after]
        .iter()
        .all(|side| says_any(side, &lexicon::DIRECTIONS));
    let negated = says_any(before, &NEGATING_WORDS) || says_any(after, &NEGATING_WORDS);
    if !one_turn || !directed || negated {
        return None;
    }
    joined(before, after, Join::Parallel, Relation::And)
}

/// The verb alone where it names the primitive: the grammar says "run" for running forward,
/// and "walk" is its counterpart ("run for 3 seconds, then walk").
fn bare_verb(primitive: Primitive) -> Option<&'static str> {
    (primitive == Primitive::WalkForward).then_some("walk")
}

/// The wordings of `primitive` alone that a clause is compared with: every phrasing of both of
/// the paraphrase generator's vocabularies ([`paraphrase::all_phrasings`]) and [`bare_verb`],
/// and for a turn every gerund ([`paraphrase::all_gerunds`]) and every curved-path wording
/// ([`paraphrase::curved_path_turns`]), since a clause is one part of a composition, where
/// "veer left" is the turn.
fn unconstrained_wordings(primitive: Primitive) -> Vec<&'static str> {
    let (curved, curved_gerunds) = paraphrase::curved_path_turns(primitive);
    [Vocabulary::Wide, Vocabulary::Broad]
        .into_iter()
        .flat_map(|vocabulary| {
            let mut said = paraphrase::all_phrasings(primitive, vocabulary);
            said.extend(paraphrase::all_gerunds(primitive, vocabulary));
            said
        })
        .chain(curved.iter().chain(curved_gerunds).copied())
        .chain(bare_verb(primitive))
        .collect()
}

/// The canonical instruction of the grammar for `first` and `second` joined by `relation`, or
/// `None` when they make no instruction of the grammar (two translations at once, a program
/// longer than the 6 s context, a plain "and" of anything but a translation and an
/// unconstrained turn). A parallel composition is said as the grammar says it, the translation
/// while the turn, and a constraint said on the turn moves to the translation; two
/// unconstrained parts of the same behavior in sequence are that behavior alone (the same
/// targets at every tick).
pub fn compose(first: Part, second: Part, relation: Relation) -> Option<String> {
    let pair = if first.primitive.is_translation() {
        (first, second)
    } else {
        (second, first)
    };
    let pair = Some(pair).filter(|(translation, turn)| {
        translation.primitive.is_translation() && turn.primitive.is_turn()
    });
    let parallel = match relation {
        Relation::Sequence => None,
        Relation::Parallel => Some(pair?),
        Relation::And => Some(pair.filter(|(_, turn)| turn.constraint.is_none())?),
    };
    let shape = match parallel {
        Some((translation, turn)) => Shape::Parallel(
            Part {
                primitive: translation.primitive,
                constraint: translation.constraint.or(turn.constraint),
            },
            turn.primitive,
        ),
        None if first == second && first.constraint.is_none() => Shape::Single(first),
        None => Shape::Sequence(first, second),
    };
    let text = shape.canonical();
    parse(&text).ok().map(|_| text)
}

/// `clause` with the unit of `other` when it ends in a count with no unit ("walk forward for
/// two" after "three seconds turning left" as "walk forward for two seconds"); else as it is.
fn with_unit_of(clause: &str, other: &str) -> String {
    let Some((_, count)) = clause.rsplit_once(" for ") else {
        return clause.to_string();
    };
    let is_count = crate::parser::parse_count(clause, count).is_ok();
    let unit = [("second", "seconds"), ("step", "steps")]
        .into_iter()
        .find(|(one, many)| says_any(other, &[one, many]));
    match unit {
        Some((one, many)) if is_count => {
            let unit = if matches!(count, "1" | "one") {
                one
            } else {
                many
            };
            format!("{clause} {unit}")
        }
        _ => clause.to_string(),
    }
}

/// Word beginnings of verbs and nouns that say a turn ("turning", "rotate", "spin", "veer"): of
/// the two clauses of a parallel composition, the turn is the one with such a word.
const TURN_WORDS: [&str; 16] = [
    "turn",
    "rotat",
    "spin",
    "pivot",
    "veer",
    "curv",
    "arc",
    "swing",
    "swivel",
    "circl",
    "wheel",
    "bank",
    "bend",
    "bear",
    "drift",
    "clockwise",
];

/// Whether `clause` has a word that says a turn ([`TURN_WORDS`]; "counterclockwise" and
/// "anticlockwise" too).
fn says_turn(clause: &str) -> bool {
    clause.split(|c: char| !c.is_alphanumeric()).any(|word| {
        TURN_WORDS.iter().any(|turn| word.starts_with(turn)) || word.ends_with("clockwise")
    })
}

/// The two clauses of `text`, a composition said in new words, each with the part of
/// `canonical` (the grammar's composition with the same meaning) that it says: written
/// compositions labelled clause by clause, to teach the clause reader their wordings. `None`
/// when `canonical` is not a composition of the grammar or `text` does not [`split`] the way it
/// is joined: no split, a sequence split as parallel or the other way round (a plain "and" may
/// be either), or, for a parallel one, not exactly one clause saying a turn ([`TURN_WORDS`]).
pub fn labelled_clauses(text: &str, canonical: &str) -> Option<[(Part, String); 2]> {
    let split = split(text)?;
    match (Shape::of(canonical).ok()?, split.relation) {
        (Shape::Sequence(first, second), Relation::Sequence | Relation::And) => {
            Some([(first, split.first), (second, split.second)])
        }
        (Shape::Parallel(translation, turn), Relation::Parallel | Relation::And) => {
            let turn = Part {
                primitive: turn,
                constraint: None,
            };
            match (says_turn(&split.first), says_turn(&split.second)) {
                (false, true) => Some([(translation, split.first), (turn, split.second)]),
                (true, false) => Some([(turn, split.first), (translation, split.second)]),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Words before a clause's verb that say nothing of which behavior it is ("please turn ...",
/// "slowly back up").
const BEFORE_VERB: [&str; 14] = [
    "please",
    "now",
    "just",
    "simply",
    "kindly",
    "then",
    "and",
    "next",
    "finally",
    "slowly",
    "gently",
    "carefully",
    "quickly",
    "immediately",
];

/// Clause starts (after [`BEFORE_VERB`] words) that say to stand still: "freeze for the
/// blackout", "stop right on the line".
pub(crate) const STOP_STARTS: [&str; 16] = [
    "stop",
    "freeze",
    "halt",
    "pause",
    "wait",
    "stand still",
    "hold still",
    "keep still",
    "stay still",
    "stay put",
    "stand there",
    "hold your position",
    "hold position",
    "come to a stop",
    "come to a halt",
    "come to a standstill",
];

/// Words that say travel forward or back: a clause that says one is no turn or stop on the spot
/// whatever its verb ("two seconds of walking forward" said after "turn left for two seconds"
/// takes the verb "turn").
const TRAVEL_WORDS: [&str; 5] = ["forward", "forwards", "ahead", "backward", "backwards"];

/// Stems of the verbs that, at a clause's start, say a turn on the spot: "turn to your left
/// toward the pigpen".
const TURN_VERBS: [&str; 5] = ["turn", "rotat", "spin", "pivot", "swivel"];

/// Words that say a side-step ("side step" and "side-step" as two words too).
const SIDEWAYS_WORDS: [&str; 8] = [
    "sideways",
    "sidestep",
    "sidesteps",
    "sidestepping",
    "crab",
    "crabwalk",
    "sidle",
    "sidling",
];

/// Words that say going forward, and those that say going back ("back" only where no
/// determiner comes before it: "the back of the set" is a place).
const FORWARD_WORDS: [&str; 3] = ["forward", "forwards", "ahead"];
const BACKWARD_WORDS: [&str; 6] = [
    "backward",
    "backwards",
    "reverse",
    "reversing",
    "backing",
    "retreat",
];
const DETERMINERS: [&str; 8] = ["the", "your", "my", "his", "her", "its", "their", "our"];

/// Stems of the words that say running, and of those that say walking.
const RUN_STEMS: [&str; 4] = ["run", "jog", "sprint", "dash"];
const WALK_STEMS: [&str; 4] = ["walk", "stroll", "ambl", "march"];

/// Words that say not to ("no running", "don't jog", "but don't turn"): just before a running
/// word they say not to run, and a "but" with one in either side joins no two moves.
const NEGATING_WORDS: [&str; 5] = ["no", "not", "t", "without", "never"];

/// Word beginnings that say a motion or standing still besides the primitives' own phrasings,
/// turning ([`TURN_WORDS`]), sideways ([`SIDEWAYS_WORDS`]), directions, running and walking
/// ("waiting", "stopping", "holding"); and short words that say one only whole ("go", "come").
const MOTION_STEMS: [&str; 22] = [
    "stop", "wait", "paus", "halt", "freez", "stand", "hold", "stay", "keep", "carry", "continu",
    "head", "step", "pace", "stride", "mov", "revers", "back", "advanc", "retreat", "shuffl",
    "shift",
];
const MOTION_WORDS: [&str; 6] = ["go", "going", "goes", "come", "coming", "still"];

/// Whether `clause` says any motion or standing still ([`MOTION_STEMS`], [`MOTION_WORDS`], a
/// word of a primitive's phrasings or gerunds, a turn, sideways, a direction, running or
/// walking): "prove him wrong" and "you're at the mackerel" say none.
pub(crate) fn says_motion(clause: &str) -> bool {
    let words: Vec<&str> = clause
        .split(|c: char| !c.is_alphanumeric())
        .filter(|word| !word.is_empty())
        .collect();
    let phrasing = Primitive::ALL
        .iter()
        .flat_map(|primitive| primitive.phrasings().iter().chain(primitive.gerunds()))
        .flat_map(|phrasing| phrasing.split(' '))
        .filter(|word| !["to", "the", "in", "up"].contains(word))
        .any(|word| words.contains(&word));
    let stem = words.iter().any(|word| {
        RUN_STEMS
            .iter()
            .chain(&WALK_STEMS)
            .chain(&MOTION_STEMS)
            .any(|stem| word.starts_with(stem))
    });
    phrasing
        || stem
        || says_turn(clause)
        || says_any(clause, &SIDEWAYS_WORDS)
        || says_any(clause, &MOTION_WORDS)
        || says_any(clause, &lexicon::DIRECTIONS)
}

/// What a clause's own words say it is, beside its code: a clause of a composition is read as
/// the nearest single instruction its words admit ([`WordCues::admits`]).
#[derive(Debug, Clone, Copy)]
struct WordCues {
    /// It starts by saying to stand still ([`STOP_STARTS`]) and says no motion.
    stop: bool,
    /// It starts with a turning verb ([`TURN_VERBS`]) and says no travel.
    turn: bool,
    /// It says sideways ([`SIDEWAYS_WORDS`]).
    sideways: bool,
    /// It says running, not negated ([`RUN_STEMS`]).
    run: bool,
    /// It says walking ([`WALK_STEMS`]).
    walk: bool,
    /// It says forward ([`FORWARD_WORDS`]) and nothing that says back ([`BACKWARD_WORDS`], or
    /// "back" with no determiner before it).
    forward: bool,
}

impl WordCues {
    /// The cues of `clause` (lower case, as [`split`] gives it).
    fn of(clause: &str) -> Self {
        let words: Vec<&str> = clause
            .split(|c: char| !c.is_alphanumeric())
            .filter(|word| !word.is_empty())
            .collect();
        let verb_at = words
            .iter()
            .position(|word| !BEFORE_VERB.contains(word))
            .unwrap_or(words.len());
        let from_verb = words[verb_at..].join(" ");
        let starts = |start: &&str| {
            from_verb
                .strip_prefix(*start)
                .is_some_and(|rest| rest.is_empty() || rest.starts_with(' '))
        };
        let said = |stems: &[&str], k: usize| stems.iter().any(|stem| words[k].starts_with(stem));
        let negated = |k: usize| k > 0 && NEGATING_WORDS.contains(&words[k - 1]);
        let sideways = says_any(clause, &SIDEWAYS_WORDS)
            || words.windows(2).any(|pair| pair == ["side", "step"]);
        let run = (0..words.len()).any(|k| said(&RUN_STEMS, k) && !negated(k));
        let walk = (0..words.len()).any(|k| said(&WALK_STEMS, k));
        let on_the_spot = !(sideways || run || walk || says_any(clause, &TRAVEL_WORDS));
        let says_back = (0..words.len()).any(|k| {
            BACKWARD_WORDS.contains(&words[k])
                || words[k] == "back" && !(k > 0 && DETERMINERS.contains(&words[k - 1]))
        });
        let forward = says_any(clause, &FORWARD_WORDS) && !says_back;
        Self {
            stop: on_the_spot && STOP_STARTS.iter().any(starts),
            turn: on_the_spot
                && words
                    .get(verb_at)
                    .is_some_and(|verb| TURN_VERBS.iter().any(|stem| verb.starts_with(stem))),
            sideways,
            run,
            walk,
            forward,
        }
    }

    /// Whether a clause with these cues can be `part`: only a stop if it starts by saying to
    /// stand still, only a turn if it starts with a turning verb (either of them only when it
    /// says no travel, [`TRAVEL_WORDS`], walking, running or sideways), only a side-step if it says
    /// sideways, not a walk forward if it says running and no walking, not a run if it says
    /// walking and no running, not a walk backward if it says forward and not back ("walk
    /// forward round the back of the set").
    fn admits(self, part: &Part) -> bool {
        let primitive = part.primitive;
        !(self.stop && primitive != Primitive::Stop
            || self.turn && !primitive.is_turn()
            || self.sideways && !matches!(primitive, Primitive::StepLeft | Primitive::StepRight)
            || self.run && !self.walk && primitive == Primitive::WalkForward
            || self.walk && !self.run && primitive == Primitive::RunForward
            || self.forward && primitive == Primitive::WalkBackward)
    }
}

/// A clause read as a single instruction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClauseReading {
    /// The nearest single instruction.
    pub instruction: Part,
    /// Euclidean distance from the clause's code to that instruction's nearest wording's code.
    pub distance: f32,
}

/// An instruction read clause by clause.
#[derive(Debug, Clone, PartialEq)]
pub struct CompositionReading {
    /// The grammar's canonical instruction it was read as; `None` when its clauses make none
    /// (two translations at once, longer than the context), and the whole sentence is read.
    pub canonical: Option<String>,
    /// The first clause and how it was read.
    pub first: (String, ClauseReading),
    /// The second clause and how it was read.
    pub second: (String, ClauseReading),
}

/// Reads clauses as single instructions with a transformer's own instruction encoder: the
/// nearest, in the encoder's code (`[part_dim]`), of the codes of every wording of every single
/// instruction ([`wordings`]).
pub struct ClauseReader {
    /// Each wording's instruction and code.
    wordings: Vec<(Part, Vec<f32>)>,
}

/// The transformer's instruction codes `[N, part_dim]` of raw `embeddings`, row by row.
fn codes(
    behavior: &TrainedBehavior,
    embeddings: &[Vec<f32>],
) -> Result<Vec<Vec<f32>>, BehaviorError> {
    let dim = behavior.config.model.embedding_dim;
    let mut rows = Vec::with_capacity(embeddings.len() * dim);
    for embedding in embeddings {
        if embedding.len() != dim {
            return Err(BehaviorError::EmbeddingSize {
                expected: dim,
                got: embedding.len(),
            });
        }
        rows.extend(behavior.config.normalize_embedding(embedding));
    }
    let input = Tensor::from_vec(rows, (embeddings.len(), dim), &Device::Cpu)?;
    Ok(behavior.model.encode_instruction(&input)?.to_vec2()?)
}

impl ClauseReader {
    /// The wordings to embed for [`ClauseReader::new`], each with its single instruction:
    /// [`unconstrained_wordings`] for the 8 primitives and the grammar's own constrained
    /// instructions ([`generator::instructions`]), each also as a gerund where the paraphrase
    /// generator has one ([`paraphrase::gerund`]: "after backing up for 2 seconds").
    pub fn wordings() -> Vec<(Part, String)> {
        let unconstrained = Primitive::ALL.into_iter().flat_map(|primitive| {
            let part = Part {
                primitive,
                constraint: None,
            };
            unconstrained_wordings(primitive)
                .into_iter()
                .map(move |wording| (part, wording.to_string()))
        });
        let constrained = generator::instructions(Category::Constrained)
            .iter()
            .filter_map(|instruction| match Shape::of(instruction) {
                Ok(Shape::Single(part)) => Some((part, instruction.clone())),
                _ => None,
            });
        let said: Vec<(Part, String)> = unconstrained.chain(constrained).collect();
        let gerunds: Vec<(Part, String)> = said
            .iter()
            .filter_map(|(part, wording)| Some((*part, paraphrase::gerund(wording)?)))
            .collect();
        let mut all = said;
        for gerund in gerunds {
            if !all.contains(&gerund) {
                all.push(gerund);
            }
        }
        all
    }

    /// A reader for `behavior`, given the embeddings of [`ClauseReader::wordings`] in order
    /// (by the embedder the transformer was trained with).
    ///
    /// # Errors
    /// [`BehaviorError::EmbeddingSize`] for another number of embeddings or a misshapen one;
    /// candle errors.
    pub fn new(behavior: &TrainedBehavior, embeddings: &[Vec<f32>]) -> Result<Self, BehaviorError> {
        let wordings = Self::wordings();
        if embeddings.len() != wordings.len() {
            return Err(BehaviorError::WordingCount {
                expected: wordings.len(),
                got: embeddings.len(),
            });
        }
        let codes = codes(behavior, embeddings)?;
        Ok(Self {
            wordings: wordings
                .into_iter()
                .map(|(instruction, _)| instruction)
                .zip(codes)
                .collect(),
        })
    }

    /// The clause `text` with `code` (its instruction code) read as the nearest single
    /// instruction that `admits` and its words admit ([`WordCues`]), or, when its words admit
    /// none of those, the nearest that `admits`; `None` when none does.
    fn nearest_said(
        &self,
        text: &str,
        code: &[f32],
        admits: impl Fn(&Part) -> bool,
    ) -> Option<ClauseReading> {
        let cues = WordCues::of(text);
        self.nearest(code, |part| admits(part) && cues.admits(part))
            .or_else(|| self.nearest(code, admits))
    }

    /// The clause with `code` (its instruction code) read as the nearest single instruction
    /// that `admits`; `None` when none does.
    fn nearest(&self, code: &[f32], admits: impl Fn(&Part) -> bool) -> Option<ClauseReading> {
        self.wordings
            .iter()
            .filter(|(part, _)| admits(part))
            .map(|(part, wording)| {
                let squared: f32 = code.iter().zip(wording).map(|(a, b)| (a - b).powi(2)).sum();
                ClauseReading {
                    instruction: *part,
                    distance: squared.sqrt(),
                }
            })
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
    }

    /// The clause with `embedding` read as the nearest single instruction.
    ///
    /// # Errors
    /// [`BehaviorError::EmbeddingSize`] for an embedding of the wrong size; candle errors.
    pub fn read(
        &self,
        behavior: &TrainedBehavior,
        embedding: &[f32],
    ) -> Result<ClauseReading, BehaviorError> {
        let code = codes(behavior, &[embedding.to_vec()])?.remove(0);
        self.nearest(&code, |_| true)
            .ok_or(BehaviorError::WordingCount {
                expected: Self::wordings().len(),
                got: 0,
            })
    }

    /// The two clauses (their texts and codes) read as a translation and a turn, whichever way
    /// round is nearer in total: "slide right while rotating left" is a side-step and a turn
    /// even when "slide right" alone lies nearest a turn. Only a clause that says a direction
    /// ([`TURN_DIRECTIONS`]) can be the turn; `None` when neither does.
    fn read_parallel(
        &self,
        first: (&str, &[f32]),
        second: (&str, &[f32]),
    ) -> Option<(ClauseReading, ClauseReading)> {
        let translation = |part: &Part| part.primitive.is_translation();
        let turn = |part: &Part| part.primitive.is_turn();
        let translation_first = says_turn_direction(second.0)
            .then(|| {
                self.nearest_said(first.0, first.1, translation)
                    .zip(self.nearest_said(second.0, second.1, turn))
            })
            .flatten();
        let turn_first = says_turn_direction(first.0)
            .then(|| {
                self.nearest_said(first.0, first.1, turn)
                    .zip(self.nearest_said(second.0, second.1, translation))
            })
            .flatten();
        let total = |(a, b): &(ClauseReading, ClauseReading)| a.distance + b.distance;
        match (translation_first, turn_first) {
            (Some(a), Some(b)) => Some(if total(&b) < total(&a) { b } else { a }),
            (a, b) => a.or(b),
        }
    }

    /// `text` read clause by clause, or `None` when it is an instruction of the grammar (the
    /// transformer reads those as they are) or does not split into two clauses that each say a
    /// motion ([`says_motion`]: "turn to your left in place, darling" is no composition).
    /// `embed` embeds one clause with the transformer's embedder. The clauses of a sequence or a plain "and"
    /// are each read as their nearest single instruction; those of a parallel composition, and
    /// of an "and" where one clause says a turn ([`TURN_WORDS`]: "walk forward and arc gently
    /// to your left") and the other not, as the nearest translation and turn. An "and" whose
    /// second clause says to stand still is a sequence ("walk six steps forward and stop"); one
    /// with a clause read as a turn that says no direction ("... and prove him wrong") is no
    /// composition. A second clause with a bare count ("... then walk forward for two") takes
    /// the first's unit ([`with_unit_of`]).
    ///
    /// # Errors
    /// `embed`'s errors, and the reader's as [`BehaviorError`].
    pub fn read_instruction<E: From<BehaviorError>>(
        &self,
        behavior: &TrainedBehavior,
        text: &str,
        mut embed: impl FnMut(&str) -> Result<Vec<f32>, E>,
    ) -> Result<Option<CompositionReading>, E> {
        if parse(text).is_ok() {
            return Ok(None);
        }
        let Some(split) = split(text).filter(|s| says_motion(&s.first) && says_motion(&s.second))
        else {
            return Ok(None);
        };
        let split = ClauseSplit {
            second: with_unit_of(&split.second, &split.first),
            ..split
        };
        let embeddings = [embed(&split.first)?, embed(&split.second)?];
        let [first, second]: [Vec<f32>; 2] =
            codes(behavior, &embeddings)?
                .try_into()
                .map_err(|_| BehaviorError::WordingCount {
                    expected: 2,
                    got: 0,
                })?;
        let readings = match split.relation {
            Relation::Parallel => {
                self.read_parallel((&split.first, &first), (&split.second, &second))
            }
            Relation::And if says_turn(&split.first) != says_turn(&split.second) => {
                self.read_parallel((&split.first, &first), (&split.second, &second))
            }
            Relation::Sequence | Relation::And => self
                .nearest_said(&split.first, &first, |_| true)
                .zip(self.nearest_said(&split.second, &second, |_| true)),
        };
        let Some((first, second)) = readings else {
            return Ok(None);
        };
        let relation = match split.relation {
            Relation::And if WordCues::of(&split.second).stop => Relation::Sequence,
            Relation::And
                if [(&split.first, first), (&split.second, second)].iter().any(
                    |(clause, reading)| {
                        reading.instruction.primitive.is_turn() && !says_turn_direction(clause)
                    },
                ) =>
            {
                return Ok(None);
            }
            relation => relation,
        };
        Ok(Some(CompositionReading {
            canonical: compose(first.instruction, second.instruction, relation),
            first: (split.first, first),
            second: (split.second, second),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paraphrase::Constraint;

    #[test]
    fn a_bare_count_takes_the_other_clause_s_unit() {
        for (clause, other, said) in [
            (
                "walk forward for two",
                "three seconds turning left",
                "walk forward for two seconds",
            ),
            (
                "back up for 1",
                "turn left for 2 steps",
                "back up for 1 step",
            ),
            ("walk forward for two", "turn left", "walk forward for two"),
            (
                "walk forward for 2 seconds",
                "turn left for 3 steps",
                "walk forward for 2 seconds",
            ),
            ("wait for me", "turn left for 3 steps", "wait for me"),
        ] {
            assert_eq!(with_unit_of(clause, other), said, "'{clause}'");
        }
    }

    #[test]
    fn clauses_that_say_no_motion_are_told_apart() {
        for clause in [
            "prove him wrong",
            "you're at the mackerel",
            "darling",
            "melt your feet",
        ] {
            assert!(!says_motion(clause), "'{clause}'");
        }
        for clause in [
            "arc gently to your left",
            "hold it there",
            "jogging",
            "keep going",
            "sidle over",
            "back up",
            "three paces",
            "after two seconds of waiting",
            "before stopping",
        ] {
            assert!(says_motion(clause), "'{clause}'");
        }
    }

    fn split_of(text: &str) -> (String, String, Relation) {
        let split = split(text).unwrap_or_else(|| panic!("'{text}' should split"));
        (split.first, split.second, split.relation)
    }

    fn part(primitive: Primitive, constraint: Option<Constraint>) -> Part {
        Part {
            primitive,
            constraint,
        }
    }

    #[test]
    fn written_compositions_are_labelled_clause_by_clause() {
        let walk = part(Primitive::WalkForward, None);
        let turn_left = part(Primitive::TurnLeft, None);
        let cases = [
            (
                "after backing up for three steps, stop",
                "walk backward for 3 steps then stop",
                Some([
                    (
                        part(Primitive::WalkBackward, Some(Constraint::Steps(3))),
                        "backing up for three steps",
                    ),
                    (part(Primitive::Stop, None), "stop"),
                ]),
            ),
            (
                "spin to the left as you head forward",
                "walk forward while turning left",
                Some([(turn_left, "spin to the left"), (walk, "head forward")]),
            ),
            (
                "head forward while you turn left",
                "walk forward while turning left",
                Some([(walk, "head forward"), (turn_left, "turn left")]),
            ),
            (
                "walk forward then turn left",
                "walk forward while turning left",
                None,
            ),
            (
                "turn left while walking forward",
                "turn left then walk forward",
                None,
            ),
            ("march on", "walk forward then stop", None),
            (
                "turn right and come to a stop",
                "turn right then stop",
                Some([
                    (part(Primitive::TurnRight, None), "turn right"),
                    (part(Primitive::Stop, None), "come to a stop"),
                ]),
            ),
        ];
        for (text, canonical, expected) in cases {
            let expected =
                expected.map(|pair| pair.map(|(part, clause)| (part, clause.to_string())));
            assert_eq!(labelled_clauses(text, canonical), expected, "{text}");
        }
    }

    #[test]
    fn sequences_split_in_the_order_they_run() {
        use Relation::Sequence;
        let cases = [
            (
                "Walk ahead, then come to a halt.",
                "walk ahead",
                "come to a halt",
            ),
            (
                "Walk forward. Once that's done, reverse!",
                "walk forward",
                "reverse",
            ),
            (
                "Rotate clockwise... Next, back up.",
                "rotate clockwise",
                "back up",
            ),
            (
                "do a sidestep to the right and follow it up with a right turn",
                "do a sidestep to the right",
                "a right turn",
            ),
            ("first back up and then turn right", "back up", "turn right"),
            (
                "turn left, after which walk forward",
                "turn left",
                "walk forward",
            ),
            (
                "run for two seconds followed by a left turn",
                "run for two seconds",
                "a left turn",
            ),
            ("stop after walking forward", "walking forward", "stop"),
            (
                "after backing up for three steps, stop",
                "backing up for three steps",
                "stop",
            ),
            (
                "before you turn right, walk forward",
                "walk forward",
                "turn right",
            ),
            (
                "sidestep left for one second before stopping",
                "sidestep left for one second",
                "stopping",
            ),
            (
                "turn left and walk forward after that",
                "turn left",
                "walk forward",
            ),
            (
                "back up and finish by moving left",
                "back up",
                "moving left",
            ),
            (
                "back up three steps; after that, hold still",
                "back up three steps",
                "hold still",
            ),
            (
                "spin clockwise, and when that's done, strafe left",
                "spin clockwise",
                "strafe left",
            ),
        ];
        for (text, first, second) in cases {
            assert_eq!(
                split_of(text),
                (first.into(), second.into(), Sequence),
                "{text}"
            );
        }
    }

    #[test]
    fn parallel_compositions_and_plain_ands_split_without_their_fillers() {
        use Relation::{And, Parallel};
        let cases = [
            (
                "walk forward while you turn left",
                "walk forward",
                "turn left",
                Parallel,
            ),
            (
                "as you run forward, bear left",
                "run forward",
                "bear left",
                Parallel,
            ),
            (
                "while walking backward, turn to the left",
                "walking backward",
                "turn to the left",
                Parallel,
            ),
            (
                "turning right, keep going forward",
                "turning right",
                "keep going forward",
                Parallel,
            ),
            (
                "walk forward, turning left as you walk",
                "walk forward",
                "turning left",
                Parallel,
            ),
            (
                "shuffle left, turning right as you go",
                "shuffle left",
                "turning right",
                Parallel,
            ),
            (
                "step right and turn left at the same time",
                "step right",
                "turn left",
                Parallel,
            ),
            (
                "step right and turn right together",
                "step right",
                "turn right",
                Parallel,
            ),
            ("go forward and bear right", "go forward", "bear right", And),
            (
                "slide left but rotate to your right as you do it",
                "slide left",
                "rotate to your right",
                And,
            ),
            (
                "back up and rotate left as you do that",
                "back up",
                "rotate left",
                And,
            ),
        ];
        for (text, first, second, relation) in cases {
            assert_eq!(
                split_of(text),
                (first.into(), second.into(), relation),
                "{text}"
            );
        }
    }

    #[test]
    fn a_clause_without_its_verb_takes_the_other_clauses() {
        assert_eq!(
            split_of("sidestep to the right, then to the left").1,
            "sidestep to the left"
        );
        assert_eq!(
            split_of("turn left for three seconds, then right for three seconds").1,
            "turn right for three seconds"
        );
        assert_eq!(split_of("walk ahead and then back up").1, "back up");
    }

    #[test]
    fn single_commands_do_not_split() {
        for text in [
            "walk forward",
            "go as fast as you can",
            "move a little to the left, sideways",
            "stand still for a while",
            "lasting 3 seconds, shimmy left",
            "spin clockwise in place, nice and slow",
            "slide right but don't turn your body",
            "advance, but mind the rebar sticking out on the left",
            "turn to the right in place, like a pirouette but slow",
            "and",
            "",
        ] {
            assert_eq!(split(text), None, "{text}");
        }
    }

    #[test]
    fn compositions_are_said_as_the_grammar_says_them() {
        use Primitive::{RunForward, StepLeft, StepRight, Stop, TurnLeft, TurnRight, WalkForward};
        let seconds = |n| Some(Constraint::Seconds(n));
        assert_eq!(
            compose(
                part(WalkForward, seconds(2)),
                part(TurnLeft, None),
                Relation::Sequence
            ),
            Some("walk forward for 2 seconds then turn left".into())
        );
        assert_eq!(
            compose(
                part(TurnLeft, None),
                part(StepRight, None),
                Relation::Parallel
            ),
            Some("step right while turning left".into()),
            "the turn said first is said second"
        );
        assert_eq!(
            compose(
                part(RunForward, None),
                part(TurnRight, seconds(3)),
                Relation::Parallel
            ),
            Some("run forward for 3 seconds while turning right".into()),
            "the turn's constraint moves to the translation"
        );
        assert_eq!(
            compose(part(StepLeft, None), part(TurnRight, None), Relation::And),
            Some("step left while turning right".into())
        );
        assert_eq!(
            compose(part(Stop, None), part(WalkForward, None), Relation::And),
            None
        );
        assert_eq!(
            compose(
                part(StepLeft, None),
                part(WalkForward, None),
                Relation::Parallel
            ),
            None
        );
        assert_eq!(
            compose(
                part(WalkForward, seconds(4)),
                part(RunForward, seconds(3)),
                Relation::Sequence
            ),
            None,
            "7 s is longer than the context"
        );
        assert_eq!(
            compose(part(Stop, None), part(Stop, None), Relation::Sequence),
            Some("stop".into())
        );
    }

    #[test]
    fn a_clause_is_read_as_what_its_words_admit() {
        let stop = part(Primitive::Stop, None);
        let turn_left = part(Primitive::TurnLeft, Some(Constraint::Steps(3)));
        let step_left = part(Primitive::StepLeft, None);
        let walk = part(Primitive::WalkForward, None);
        let run = part(Primitive::RunForward, None);
        let back = part(Primitive::WalkBackward, None);
        let cases = [
            ("stop right on the line", stop, step_left),
            ("please freeze for the blackout", stop, walk),
            ("turn to your left toward the pigpen", turn_left, step_left),
            ("slowly rotate for three steps", turn_left, walk),
            ("turn two seconds of walking forward", walk, run),
            ("stop two seconds of walking", walk, run),
            ("slide sideways to the left", step_left, walk),
            ("side-step to your left", step_left, turn_left),
            ("jog ahead along the path", run, walk),
            ("slow down to a normal walk", walk, run),
            ("walk on, no running", walk, run),
            ("walk forward round the back of the set", walk, back),
        ];
        for (clause, admitted, refused) in cases {
            let cues = WordCues::of(clause);
            assert!(
                cues.admits(&admitted),
                "'{clause}' should admit {admitted:?}"
            );
            assert!(
                !cues.admits(&refused),
                "'{clause}' should not admit {refused:?}"
            );
        }
        // Words that say nothing admit everything; running and walking said together, both.
        let nothing = WordCues::of("head over to the door");
        assert!(
            [stop, turn_left, step_left, walk, run, back]
                .iter()
                .all(|p| nothing.admits(p))
        );
        assert!(WordCues::of("go ahead and back up").admits(&back));
        let both = WordCues::of("walk at a jogging pace");
        assert!(both.admits(&walk) && both.admits(&run));
    }

    #[test]
    fn only_a_clause_that_says_a_direction_can_be_a_turn() {
        assert!(says_turn_direction("rotating counterclockwise"));
        assert!(says_turn_direction("bear to the right"));
        assert!(!says_turn_direction("keeping your heading"));
        assert!(!says_turn_direction("walking"));
    }

    #[test]
    fn every_single_instruction_has_wordings_that_parse_to_it() {
        let wordings = ClauseReader::wordings();
        let mut parts: Vec<Part> = Vec::new();
        for (part, _) in &wordings {
            if !parts.contains(part) {
                parts.push(*part);
            }
        }
        assert_eq!(
            parts.len(),
            104,
            "8 primitives, each alone and with 12 constraints"
        );
        for part in parts {
            let canonical = Shape::Single(part).canonical();
            let own: Vec<&String> = wordings
                .iter()
                .filter(|(p, _)| *p == part)
                .map(|(_, w)| w)
                .collect();
            assert!(own.contains(&&canonical), "{canonical}");
            if part.constraint.is_some() {
                for wording in own.iter().filter(|w| !w.contains("ing ")) {
                    assert_eq!(parse(wording), parse(&canonical), "{wording}");
                }
            }
        }
    }
}
