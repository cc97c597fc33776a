//! Words for the robot's motions that the paraphrase generator never teaches, said in words it
//! does: "pivot" as "turn", "slide" as "sidestep", "to port" as "to the left", "paces" as
//! "steps", the drill commands ("left face", "mark time") as what they mean.
//!
//! The transformer reads a command through one pooled sentence embedding, and an untaught word
//! moves that embedding by what the embedder knows of the word in general, not in this
//! robot's world: "slide over to the left" lands nearer the taught turns than the taught
//! side-steps, and "to port" is no direction at all. Each entry here has one meaning in a
//! walking robot's commands. The list was written from the development sets' misreadings
//! (`assets/language/paraphrases_dev52.jsonl` and the earlier development sets); words the
//! wide banks already teach ("spin", "sidle", "clockwise") are not in it.

use crate::clauses::{STOP_STARTS, says_any, says_motion, tidy};

/// `text` in the form the stack reads a command in: [`tidy`], [`without_context`], then
/// [`in_taught_words`] ("Slide over to port, please!" as "sidestep over to the left, please";
/// "You're in the way; back up, there's a cart coming." as "back up").
pub fn reading_form(text: &str) -> String {
    in_taught_words(&without_context(&tidy(text)))
}

/// Words that start a clause saying how things are, not what to do ("you're blocking the
/// door", "there's a bike coming").
const STATEMENT_STARTS: [&str; 14] = [
    "you're",
    "you are",
    "there's",
    "there is",
    "there are",
    "it's",
    "it is",
    "we're",
    "we are",
    "i'm",
    "they're",
    "that's",
    "he's",
    "she's",
];

/// Subjects other than the robot: a clause after "while", "until", "as", "when", "because",
/// "like" or "so" that has one says what others do or why ("while the geese cross").
const OTHER_SUBJECTS: [&str; 28] = [
    "the",
    "those",
    "these",
    "we",
    "we've",
    "we'll",
    "i",
    "i've",
    "i'll",
    "they",
    "they've",
    "they'll",
    "he",
    "she",
    "it",
    "my",
    "our",
    "his",
    "her",
    "their",
    "this",
    "that",
    "everyone",
    "everybody",
    "people",
    "someone",
    "somebody",
    "nobody",
];

/// Conjunctions (and "during") that start a clause about something else when another subject
/// follows ("during the monologue", "before the scene change"; "before that" is a sequence).
const SUBORDINATORS: [&str; 9] = [
    "while", "until", "as", "when", "because", "like", "since", "during", "before",
];

/// Words after a one-word subject that make it a clause about someone else ("so grandma can
/// see you", "so dad has room").
const AUXILIARIES: [&str; 14] = [
    "can", "could", "will", "would", "won't", "may", "might", "is", "isn't", "has", "gets",
    "doesn't", "wants", "needs",
];

/// Starts of an aside to the robot that asks for no motion of this grammar: a warning ("mind the
/// calf"), a heading kept ("keep facing the lens": the grammar's side-steps and straight walks
/// keep the heading anyway) or leave for others ("let the dog sniff you").
const ASIDES: [&str; 13] = [
    "mind",
    "watch out",
    "watch your",
    "careful",
    "be careful",
    "look out",
    "keep facing",
    "keep looking",
    "let the",
    "let them",
    "let him",
    "let her",
    "let me",
];

/// Words that open a command and ask for nothing ("shh, ...", "okay buddy, ...").
const INTERJECTIONS: [&str; 18] = [
    "shh", "sh", "psst", "oi", "hey", "oh", "ooh", "ah", "oops", "okay", "ok", "alright", "um",
    "erm", "hmm", "yo", "look", "listen",
];

/// Verbs that, after "to" and a command (the clause since the last comma) that says its
/// direction or a stop, say what the move is for ("sidestep right for two seconds to get clear
/// of the lorry", "stop to let the cart pass").
const PURPOSE_VERBS: [&str; 16] = [
    "get", "let", "make", "avoid", "keep", "give", "clear", "reach", "catch", "help", "check",
    "show", "allow", "see", "dodge", "save",
];

/// Words that say which way to move or turn: a purpose said after one ("turn left so you're
/// facing the barn") adds nothing to the command, while one after a bare "rotate" says which way.
pub(crate) const DIRECTIONS: [&str; 13] = [
    "left",
    "right",
    "leftward",
    "rightward",
    "clockwise",
    "counterclockwise",
    "forward",
    "forwards",
    "ahead",
    "backward",
    "backwards",
    "back",
    "sideways",
];

/// Words that start a clause saying what not to do ("and don't turn round"): a negation adds no
/// motion to a command of this grammar.
const NEGATIONS: [&str; 4] = ["don't", "dont", "do not", "never"];

/// Whether `text` starts with "no" and an "-ing" word: a negation ("and no running near the
/// horses").
fn says_no_doing(text: &str) -> bool {
    text.strip_prefix("no ")
        .and_then(|rest| rest.split([' ', ',']).next())
        .is_some_and(|word| word.ends_with("ing"))
}

/// Whether `text` starts with the word or words `start`.
fn starts_with_words(text: &str, start: &str) -> bool {
    text.strip_prefix(start)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with([' ', ',']))
}

/// Whether `clause` starts with a subject of its own ([`OTHER_SUBJECTS`] but "that", or any one
/// word before an [`AUXILIARIES`] verb: "grandma can"; with `robot`, "you" and the like too) or a
/// negation.
fn starts_with_subject_or_negation(clause: &str, robot: bool) -> bool {
    let mut words = clause.split(' ');
    if let (Some(subject), Some(verb)) = (words.next(), words.next())
        && subject != "you"
        && AUXILIARIES.contains(&verb)
    {
        return true;
    }
    let robot_words: &[&str] = if robot {
        &["you", "you're", "you'll", "you've", "your", "that"]
    } else {
        &[]
    };
    OTHER_SUBJECTS
        .iter()
        .filter(|w| **w != "that")
        .chain(robot_words)
        .chain(&NEGATIONS)
        .any(|w| starts_with_words(clause, w))
}

/// Whether `clause`, said after a comma, tells what someone else does or wants, or what the
/// command does: it starts with a subject of its own ([`starts_with_subject_or_negation`], a
/// name with "'s" before an "-ing" verb or before a noun and an [`AUXILIARIES`] verb: "dave's
/// calling you", "jamal's ball has rolled behind you", the same after "your": "your sensor's
/// pointed at the wrong pigeonhole", "that" before a verb or a noun and
/// an [`AUXILIARIES`] verb: "that puts you facing the desk", "that blade doesn't care", or
/// "which") and asks nothing of the robot ("i want you to turn left" does). "The gate agent
/// wants to scan your badge", "we need this lane clear", "we've got ninety seconds".
fn tells_of_others(clause: &str) -> bool {
    let mut words = clause.split(' ');
    let (first, second) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
    let third = words.next().unwrap_or("");
    let named = first.ends_with("'s")
        && first != "let's"
        && (second.ends_with("ing") || AUXILIARIES.contains(&third));
    let yours = first == "your" && (second.ends_with("'s") || AUXILIARIES.contains(&third));
    let relative = first == "which"
        || first == "that" && (second.ends_with('s') || AUXILIARIES.contains(&third));
    (named || yours || relative || starts_with_subject_or_negation(clause, false))
        && !clause.contains(" you to ")
}

/// Whether `clause`, said after a comma, tells what will come of the command or of not doing
/// it ("you'll clear the coat rack", "you'll squash the tulips"); "you'll need to turn left"
/// and "you'll have to" ask for a move.
fn tells_what_follows(clause: &str) -> bool {
    ["you'll ", "you will "].iter().any(|start| {
        clause.strip_prefix(start).is_some_and(|rest| {
            !["need", "have", "want"]
                .iter()
                .any(|w| starts_with_words(rest, w))
        })
    })
}

/// Whether the clause starting at `rest` (after a space; `before` is the text before it) says
/// something besides the command: a statement (also after "now"), what others do or want, what
/// will follow, or a simile after a direction ("like a bourree") (after a comma); after "and" a
/// statement or what will follow ("and you're at the mackerel"), and after "and" or "before
/// you" a clause of two words or more that says no motion ("and prove him wrong", "before you
/// melt your feet"; "nice and easy" stays), when it ends the text (no connective's comma
/// follows: "and once that's done, stop"); a negation
/// ("don't", "no running"), an aside ([`ASIDES`], after a comma or "and"), what the move is for
/// after a direction or a stop ([`PURPOSE_VERBS`]: "to get clear of the lorry"), a purpose
/// with another subject or a negation ("so the cart can pass", "so don't go any further"), a
/// purpose of the robot's after a direction ("turn left so you're facing the
/// barn"; after a bare "rotate", "so you face the door" says which way, and stays), or a
/// subordinate clause about others ("while the geese cross", "before the scene change").
fn is_context(before: &str, rest: &str, after_comma: bool) -> bool {
    let starts = |words: &[&str]| words.iter().any(|w| starts_with_words(rest, w));
    let after_now = rest.strip_prefix("now ").unwrap_or(rest);
    let simile = ["like a", "like an"]
        .iter()
        .any(|w| starts_with_words(rest, w));
    if after_comma
        && (STATEMENT_STARTS
            .iter()
            .any(|w| starts_with_words(after_now, w))
            || starts(&ASIDES)
            || tells_of_others(rest)
            || tells_what_follows(rest)
            || simile && says_any(before, &DIRECTIONS))
    {
        return true;
    }
    if let Some(clause) = rest
        .strip_prefix("and ")
        .or_else(|| rest.strip_prefix("before you "))
        && !clause.contains(", ")
        && (!says_motion(clause) && clause.contains(' ')
            || rest.starts_with("and ")
                && (STATEMENT_STARTS
                    .iter()
                    .any(|w| starts_with_words(clause, w))
                    || tells_what_follows(clause)))
    {
        return true;
    }
    if starts(&NEGATIONS)
        || says_no_doing(rest)
        || ["and", "but"].iter().any(|conjunction| {
            rest.strip_prefix(conjunction)
                .and_then(|r| r.strip_prefix(' '))
                .is_some_and(|r| {
                    says_no_doing(r)
                        || NEGATIONS
                            .iter()
                            .chain(&ASIDES)
                            .any(|n| starts_with_words(r, n))
                })
        })
    {
        return true;
    }
    if let Some(purpose) = rest
        .strip_prefix("to ")
        .or_else(|| rest.strip_prefix("in order to "))
        && PURPOSE_VERBS
            .iter()
            .any(|verb| starts_with_words(purpose, verb))
    {
        let command = before
            .rsplit_once(", ")
            .map_or(before, |(_, clause)| clause);
        return says_any(command, &DIRECTIONS)
            || STOP_STARTS.iter().any(|s| starts_with_words(command, s));
    }
    if let Some(purpose) = rest.strip_prefix("so ") {
        return starts_with_subject_or_negation(purpose, false)
            || starts_with_subject_or_negation(purpose, true) && says_any(before, &DIRECTIONS);
    }
    SUBORDINATORS.iter().any(|conjunction| {
        rest.strip_prefix(conjunction)
            .and_then(|r| r.strip_prefix(' '))
            .is_some_and(|r| {
                *conjunction == "because"
                    || OTHER_SUBJECTS
                        .iter()
                        .filter(|w| *conjunction != "before" || !matches!(**w, "that" | "this"))
                        .any(|w| starts_with_words(r, w))
            })
    })
}

/// Whether `head`, said before ", so" and `so_clause`, is the command and `so_clause` how it is
/// to be done ("turn left for two seconds, so do it gently", "walk backwards while turning
/// right, so curve around it", "run ahead, so to speak"): `head` says a direction and has no
/// subject of its own, and `so_clause` says no direction and is no stop ("too far left, so
/// stop" is a stop).
fn says_command_before_manner(head: &str, so_clause: &str) -> bool {
    says_any(head, &DIRECTIONS)
        && !starts_with_subject_or_negation(head, true)
        && !says_any(so_clause, &DIRECTIONS)
        && !STOP_STARTS
            .iter()
            .any(|stop| starts_with_words(so_clause, stop))
}

/// Whether `head`, said before a comma at the start, asks for nothing: an interjection with at
/// most one word after it ("shh", "okay buddy") or a short statement about a named thing
/// ("curtain's up"), saying no motion ([`says_motion`]).
fn is_leading_aside(head: &str) -> bool {
    let words: Vec<&str> = head.split(' ').collect();
    let interjection = INTERJECTIONS.contains(&words[0]) && words.len() <= 2;
    let named = words[0].ends_with("'s") && words[0] != "let's" && words.len() <= 3;
    (interjection || named) && !says_motion(head)
}

/// `text` (as [`tidy`] leaves it) without what it says besides the command: a label before a
/// colon ("big exit: dash ahead"), a leading statement or aside ("you're blocking the lift
/// doors, back up", "shh, curtain's up, turn to your left": [`is_leading_aside`]; the "so" it
/// leaves, "there's a puddle, so reverse"), a reason before ", so" and a command
/// ("the gate's swinging in, so shift right") or a manner after a command and ", so" ("turn left,
/// so do it gently": [`says_command_before_manner`]), and every clause that [`is_context`] up to
/// the next comma ("back up, there's a bike coming", "shift right, and don't turn round", "stand
/// still while the geese cross, then walk on"). A text that would be left empty is kept whole.
pub fn without_context(text: &str) -> String {
    let mut text = text.to_string();
    while let Some((head, tail)) = text.split_once(", ") {
        let statement = STATEMENT_STARTS.iter().any(|w| starts_with_words(head, w))
            && !head.contains(" going to ");
        if !(statement || is_leading_aside(head)) || tail.is_empty() {
            break;
        }
        text = tail.to_string();
    }
    if let Some((_, command)) = text.rsplit_once(": ")
        && !command.is_empty()
    {
        text = command.to_string();
    }
    if let Some(command) = text.strip_prefix("so ")
        && !starts_with_subject_or_negation(command, true)
    {
        text = command.to_string();
    }
    if let Some(at) = text.find(", so ") {
        let (head, command) = (&text[..at], &text[at + ", so ".len()..]);
        let (so_clause, beyond) = command.split_once(", ").unwrap_or((command, ""));
        if says_command_before_manner(head, so_clause) {
            text = if beyond.is_empty() {
                head.to_string()
            } else {
                format!("{head}, {beyond}")
            };
        } else if !command.is_empty() && !starts_with_subject_or_negation(command, true) {
            text = command.to_string();
        }
    }
    let mut at = 0;
    while let Some(offset) = text[at..].find(' ') {
        let space = at + offset;
        let after_comma = text[..space].ends_with(',');
        let rest = &text[space + 1..];
        if space > 0 && is_context(&text[..space], rest, after_comma) {
            let end = rest.find(", ").map_or(text.len(), |e| space + 1 + e);
            let kept = format!("{}{}", text[..space].trim_end_matches(','), &text[end..]);
            if !kept.trim().is_empty() {
                text = kept;
                continue;
            }
        }
        at = space + 1;
    }
    text
}

/// Word sequences and what they are said as, the longer of two that start alike first.
const TAUGHT_WORDS: [(&[&str], &str); 74] = [
    (&["stop", "walking"], "stop"),
    (&["stop", "moving"], "stop"),
    (&["stop", "running"], "stop"),
    (&["stop", "jogging"], "stop"),
    (&["stop", "turning"], "stop"),
    (&["stop", "spinning"], "stop"),
    (&["stop", "rotating"], "stop"),
    (&["stop", "stepping"], "stop"),
    (&["stop", "going"], "stop"),
    (&["forward", "march"], "walk forward"),
    (&["leg", "it"], "run"),
    (&["quick", "march"], "walk forward"),
    (&["left", "face"], "turn left"),
    (&["right", "face"], "turn right"),
    (&["double", "time"], "run"),
    (&["double-time"], "run"),
    (&["mark", "time", "in", "place"], "step in place"),
    (&["mark", "time", "on", "the", "spot"], "step in place"),
    (&["mark", "time"], "step in place"),
    (&["marking", "time"], "stepping in place"),
    (&["march", "on", "the", "spot"], "step in place"),
    (&["march", "in", "place"], "step in place"),
    (&["marching", "on", "the", "spot"], "stepping in place"),
    (&["marching", "in", "place"], "stepping in place"),
    (&["march"], "walk"),
    (&["marching"], "walking"),
    (&["on", "the", "spot"], "in place"),
    (&["to", "port"], "to the left"),
    (&["to", "starboard"], "to the right"),
    (&["port"], "left"),
    (&["starboard"], "right"),
    (&["astern"], "backward"),
    (&["counter-clockwise"], "counterclockwise"),
    (&["anticlockwise"], "counterclockwise"),
    (&["anti-clockwise"], "counterclockwise"),
    (&["pivot"], "turn"),
    (&["pivoting"], "turning"),
    (&["advance", "forward"], "walk forward"),
    (&["advance", "ahead"], "walk forward"),
    (&["advance"], "walk forward"),
    (&["advancing"], "walking forward"),
    (&["retreat", "backward"], "walk backward"),
    (&["retreat", "backwards"], "walk backward"),
    (&["retreat", "back"], "walk backward"),
    (&["retreat"], "walk backward"),
    (&["retreating"], "walking backward"),
    (&["sidestep", "sideways"], "sidestep"),
    (&["move", "sideways"], "sidestep"),
    (&["go", "sideways"], "sidestep"),
    (&["walk", "sideways"], "sidestep"),
    (&["step", "sideways"], "sidestep"),
    (&["edge", "sideways"], "sidestep"),
    (&["shuffle", "sideways"], "sidestep"),
    (&["slide", "sideways"], "sidestep"),
    (&["slide"], "sidestep"),
    (&["sliding"], "sidestepping"),
    (&["scoot", "sideways"], "sidestep"),
    (&["scoot"], "sidestep"),
    (&["scooting"], "sidestepping"),
    (&["shift", "sideways"], "sidestep"),
    (&["shift"], "sidestep"),
    (&["shifting"], "sidestepping"),
    (&["strafe", "sideways"], "sidestep"),
    (&["strafe"], "sidestep"),
    (&["strafing"], "sidestepping"),
    (&["paces"], "steps"),
    (&["footsteps"], "steps"),
    (&["footfalls"], "steps"),
    (&["footstep"], "step"),
    (&["footfall"], "step"),
    (&["one", "pace"], "one step"),
    (&["a", "single", "pace"], "a single step"),
    (&["1", "pace"], "1 step"),
    (&["a", "pace"], "a step"),
];

/// `text` (lower case, words split by single spaces, as [`crate::clauses::tidy`] leaves it)
/// with every word sequence of [`TAUGHT_WORDS`] said as the words the generator teaches, read
/// left to right, the longest sequence at each word first. A comma stays where it was: on
/// the last word of the sequence it ends ("to port, then" as "to the left, then").
pub fn in_taught_words(text: &str) -> String {
    let words: Vec<&str> = text.split(' ').filter(|w| !w.is_empty()).collect();
    let mut said: Vec<String> = Vec::with_capacity(words.len());
    let mut at = 0;
    while at < words.len() {
        let matched = TAUGHT_WORDS
            .iter()
            .filter(|(sequence, _)| {
                let end = at + sequence.len();
                end <= words.len()
                    && sequence.iter().zip(&words[at..end]).enumerate().all(
                        |(offset, (expected, word))| {
                            let last = offset + 1 == sequence.len();
                            // Only the sequence's last word may carry a comma.
                            (last || !word.ends_with(','))
                                && word.trim_end_matches(',') == *expected
                        },
                    )
            })
            .max_by_key(|(sequence, _)| sequence.len());
        match matched {
            Some((sequence, replacement)) => {
                let last = words[at + sequence.len() - 1];
                let comma = if last.ends_with(',') { "," } else { "" };
                said.push(format!("{replacement}{comma}"));
                at += sequence.len();
            }
            None => {
                said.push(words[at].to_string());
                at += 1;
            }
        }
    }
    said.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;

    #[test]
    fn untaught_words_are_said_in_taught_ones() {
        for (text, said) in [
            ("slide over to the left", "sidestep over to the left"),
            ("edge sideways to port", "sidestep to the left"),
            (
                "go sideways right for six steps",
                "sidestep right for six steps",
            ),
            (
                "bring your heading round to starboard",
                "bring your heading round to the right",
            ),
            (
                "pivot to your left on the spot",
                "turn to your left in place",
            ),
            ("mark time in place, soldier", "step in place, soldier"),
            ("march on the spot for 4 steps", "step in place for 4 steps"),
            ("march forward", "walk forward"),
            ("forward march", "walk forward"),
            ("left face", "turn left"),
            ("retreat for one second", "walk backward for one second"),
            ("take four paces ahead", "take four steps ahead"),
            ("one pace forward, please", "one step forward, please"),
            ("spin counter-clockwise", "spin counterclockwise"),
            ("slide sideways to the right", "sidestep to the right"),
            ("leg it forward four steps", "run forward four steps"),
            ("stop walking, please", "stop, please"),
            ("stop turning and walk on", "stop and walk on"),
        ] {
            assert_eq!(in_taught_words(text), said, "'{text}'");
        }
    }

    #[test]
    fn what_is_said_besides_the_command_is_left_out() {
        for (text, command) in [
            (
                "you're blocking the lift doors, back up for two seconds, please",
                "back up for two seconds, please",
            ),
            (
                "the gate's swinging in, so shift sideways to your right a bit, and don't turn round",
                "shift sideways to your right a bit",
            ),
            (
                "back up, you're standing in the middle of the court",
                "back up",
            ),
            (
                "take three little side-steps to your left so the wheelchair can get past",
                "take three little side-steps to your left",
            ),
            (
                "stand still for two seconds while the geese cross, then carry on walking ahead",
                "stand still for two seconds, then carry on walking ahead",
            ),
            (
                "rotate in place to your right for five steps, like the kids do in the routine",
                "rotate in place to your right for five steps",
            ),
            (
                "cut, hold it there and don't move until we reset",
                "cut, hold it there",
            ),
            ("walk forward because i said so", "walk forward"),
            (
                "halt, the sensors are ahead, so don't go any further",
                "halt",
            ),
            (
                "please turn right in place, the gate agent wants to scan your badge",
                "please turn right in place",
            ),
            (
                "swing round to the right in place, dave's calling you from the paint booth",
                "swing round to the right in place",
            ),
            (
                "three steps to the left, we need this lane clear, thanks",
                "three steps to the left, thanks",
            ),
            (
                "walk up to the window, please, lorraine wants a word",
                "walk up to the window, please",
            ),
            (
                "turn in place to your left so you're facing the barn",
                "turn in place to your left",
            ),
            (
                "turn to your left so grandma can see you",
                "turn to your left",
            ),
            (
                "back out of the stall, two steps, and mind the calf",
                "back out of the stall, two steps",
            ),
            (
                "sidestep to your left and keep facing the lens",
                "sidestep to your left",
            ),
            (
                "hold still for one second and let the dog sniff you",
                "hold still for one second",
            ),
            (
                "running test: jog ahead for six steps",
                "jog ahead for six steps",
            ),
            (
                "turn left for six steps during the monologue",
                "turn left for six steps",
            ),
            (
                "turn left for two seconds, the red light's on, so do it gently",
                "turn left for two seconds",
            ),
            (
                "walk backwards while turning right, there's a coffee table behind you, so curve around it",
                "walk backwards while turning right",
            ),
            (
                "run ahead, then stop for one second, so to speak",
                "run ahead, then stop for one second",
            ),
            ("too far to the left, so stop", "stop"),
            ("there's a puddle in front of you, so reverse", "reverse"),
            (
                "bear right while you run ahead, we've got ninety seconds to make the connection",
                "bear right while you run ahead",
            ),
            (
                "walk six steps forward, then turn left for two seconds, that puts you facing the desk",
                "walk six steps forward, then turn left for two seconds",
            ),
            (
                "take two steps back from the slicer, that blade doesn't care whose fingers they are",
                "take two steps back from the slicer",
            ),
            (
                "sidestep left, which gets you out of the shot",
                "sidestep left",
            ),
            (
                "just walk on ahead past the stalls, and no running near the horses",
                "just walk on ahead past the stalls",
            ),
            ("step left, no turning", "step left"),
            (
                "swing round to the right as you reverse, you'll clear the coat rack",
                "swing round to the right as you reverse",
            ),
            (
                "three running steps forward before the scene change",
                "three running steps forward",
            ),
            (
                "back away from the table for one second, those spines will scratch your paint",
                "back away from the table for one second",
            ),
            (
                "three little side-steps to your right, jamal's ball has rolled behind you",
                "three little side-steps to your right",
            ),
            (
                "sidestep right for two seconds to get clear of the skip lorry",
                "sidestep right for two seconds",
            ),
            (
                "stop to let the cart pass, then walk on",
                "stop, then walk on",
            ),
            (
                "shh, curtain's up, turn to your left, quietly",
                "turn to your left, quietly",
            ),
            (
                "okay buddy, twist around to your right",
                "twist around to your right",
            ),
            (
                "so run forward for 3 seconds and prove him wrong",
                "run forward for 3 seconds",
            ),
            (
                "two steps forward and you're at the mackerel",
                "two steps forward",
            ),
            (
                "four side-steps to your right and you'll be at the tray",
                "four side-steps to your right",
            ),
            (
                "take three steps back from the campfire before you melt your feet",
                "take three steps back from the campfire",
            ),
            (
                "just one side-step to the right, now you're in the photo",
                "just one side-step to the right",
            ),
            (
                "turn right in place for one second, your sensor's pointed at the wrong shelf",
                "turn right in place for one second",
            ),
            (
                "turn left in place in four little steps, like a bourree",
                "turn left in place in four little steps",
            ),
        ] {
            assert_eq!(without_context(text), command, "'{text}'");
        }
    }

    #[test]
    fn commands_alone_are_kept_whole() {
        for text in [
            "walk forward while turning left",
            "step left as you turn right",
            "after backing up for 3 steps, stop",
            "so, walk forward",
            "you're going to walk forward, then stop",
            "turn right until you face the door",
            "turn so you face more to the left",
            "rotate, so you're facing the barn",
            "stop there, i want you to turn left",
            "walk forward, but before that, turn left",
            "step left before you walk on",
            "no, turn left",
            "walk forward, you'll need to turn left",
            "let's go, walking forward",
            "there's a wall",
            "run to catch the bus",
            "okay stop, then turn left",
            "walk forward, and once that's done, stop",
            "walk forward and turn left",
            "sidle, like a crab",
            "turn left, nice and easy",
            "",
        ] {
            assert_eq!(without_context(text), text, "'{text}'");
        }
    }

    #[test]
    fn commas_stay_and_split_sequences() {
        assert_eq!(
            in_taught_words("edge over to starboard, sideways"),
            "edge over to the right, sideways"
        );
        // "to," ends a clause: it is not the start of "to port".
        assert_eq!(in_taught_words("move to, port"), "move to, left");
        assert_eq!(in_taught_words("scoot, then stop"), "sidestep, then stop");
    }

    #[test]
    fn taught_words_and_other_words_are_kept() {
        for text in [
            "walk forward",
            "turn right for 3 steps",
            "spin clockwise in place",
            "report to the left",
            "sidle to the right",
            "head forward at a normal pace",
            "",
        ] {
            assert_eq!(in_taught_words(text), text);
        }
    }

    #[test]
    fn every_grammar_phrasing_is_kept() {
        for instruction in crate::generator::instructions(crate::grammar::Category::Primitive)
            .iter()
            .chain(crate::generator::instructions(
                crate::grammar::Category::Constrained,
            ))
        {
            assert_eq!(without_context(instruction), *instruction);
            let said = in_taught_words(instruction);
            assert_eq!(
                parse(&said).ok(),
                parse(instruction).ok(),
                "'{instruction}' said as '{said}'"
            );
        }
    }
}
