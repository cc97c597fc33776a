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

use crate::clauses::tidy;

/// `text` in the form the stack reads a command in: [`tidy`], then [`in_taught_words`]
/// ("Slide over to port, please!" as "sidestep over to the left, please").
pub fn reading_form(text: &str) -> String {
    in_taught_words(&tidy(text))
}

/// Word sequences and what they are said as, the longer of two that start alike first.
const TAUGHT_WORDS: [(&[&str], &str); 64] = [
    (&["forward", "march"], "walk forward"),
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
        ] {
            assert_eq!(in_taught_words(text), said, "'{text}'");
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
            let said = in_taught_words(instruction);
            assert_eq!(
                parse(&said).ok(),
                parse(instruction).ok(),
                "'{instruction}' said as '{said}'"
            );
        }
    }
}
