//! From an instruction of the grammar to its [`Program`].

use std::collections::HashMap;
use std::sync::OnceLock;

use crate::ParseError;
use crate::grammar::{
    Category, MAX_TICKS_PER_STEP, Primitive, Program, SEQUENCE_PART_TICKS, Segment,
    TICKS_PER_SECOND, Until,
};

const NUMBER_WORDS: [&str; 6] = ["one", "two", "three", "four", "five", "six"];

fn phrasebook() -> &'static HashMap<&'static str, Primitive> {
    static BOOK: OnceLock<HashMap<&'static str, Primitive>> = OnceLock::new();
    BOOK.get_or_init(|| {
        Primitive::ALL
            .iter()
            .flat_map(|&p| p.phrasings().iter().map(move |&s| (s, p)))
            .collect()
    })
}

fn gerundbook() -> &'static HashMap<&'static str, Primitive> {
    static BOOK: OnceLock<HashMap<&'static str, Primitive>> = OnceLock::new();
    BOOK.get_or_init(|| {
        Primitive::ALL
            .iter()
            .flat_map(|&p| p.gerunds().iter().map(move |&s| (s, p)))
            .collect()
    })
}

/// Lower case, punctuation to spaces (apostrophes dropped), single spaces.
pub fn normalize(text: &str) -> String {
    let cleaned: String = text
        .chars()
        .filter(|c| *c != '\'')
        .map(|c| {
            if c.is_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                ' '
            }
        })
        .collect();
    cleaned.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A part: a primitive with an optional constraint, e.g. "walk forward for 3 seconds".
struct Part {
    primitive: Primitive,
    until: Option<Until>,
}

/// The count `word` of `phrase` (digits or a number word), 1 to 6.
pub(crate) fn parse_count(phrase: &str, word: &str) -> Result<u32, ParseError> {
    let n = word.parse::<u32>().ok().or_else(|| {
        NUMBER_WORDS
            .iter()
            .position(|w| *w == word)
            .map(|i| i as u32 + 1)
    });
    match n {
        Some(n) if (1..=6).contains(&n) => Ok(n),
        _ => Err(ParseError::BadCount {
            phrase: phrase.to_string(),
            count: word.to_string(),
        }),
    }
}

fn parse_part(phrase: &str, book: &HashMap<&'static str, Primitive>) -> Result<Part, ParseError> {
    let words: Vec<&str> = phrase.split(' ').collect();
    let n = words.len();
    if n >= 4 && words[n - 3] == "for" {
        let unit = words[n - 1];
        let count = parse_count(phrase, words[n - 2])?;
        let until = match unit {
            "second" | "seconds" => Some(Until::Ticks(count * TICKS_PER_SECOND)),
            "step" | "steps" => Some(Until::Footsteps {
                count,
                max_ticks: count * MAX_TICKS_PER_STEP,
            }),
            _ => None,
        };
        if let Some(until) = until {
            let behavior = words[..n - 3].join(" ");
            let primitive = *book
                .get(behavior.as_str())
                .ok_or(ParseError::UnknownBehavior {
                    phrase: behavior.clone(),
                })?;
            return Ok(Part {
                primitive,
                until: Some(until),
            });
        }
    }
    let primitive = *book
        .get(phrase)
        .ok_or_else(|| ParseError::UnknownBehavior {
            phrase: phrase.to_string(),
        })?;
    Ok(Part {
        primitive,
        until: None,
    })
}

/// Parses an instruction of the grammar (case and punctuation are ignored).
///
/// # Errors
/// A [`ParseError`] naming the part that is not understood.
pub fn parse(instruction: &str) -> Result<Program, ParseError> {
    let text = normalize(instruction);
    if text.is_empty() {
        return Err(ParseError::Empty);
    }
    let then_parts: Vec<&str> = text.split(" then ").collect();
    let while_parts: Vec<&str> = text.split(" while ").collect();
    let program = match (then_parts.len(), while_parts.len()) {
        (1, 1) => {
            let part = parse_part(&text, phrasebook())?;
            let category = if part.until.is_some() {
                Category::Constrained
            } else {
                Category::Primitive
            };
            Program {
                category,
                segments: vec![Segment {
                    classes: part.primitive.classes(),
                    until: part.until.unwrap_or(Until::Forever),
                }],
            }
        }
        (2, 1) => {
            let first = parse_part(then_parts[0], phrasebook())?;
            let second = parse_part(then_parts[1], phrasebook())?;
            Program {
                category: Category::Composition,
                segments: vec![
                    Segment {
                        classes: first.primitive.classes(),
                        until: first.until.unwrap_or(Until::Ticks(SEQUENCE_PART_TICKS)),
                    },
                    Segment {
                        classes: second.primitive.classes(),
                        until: second.until.unwrap_or(Until::Forever),
                    },
                ],
            }
        }
        (1, 2) => {
            let left = parse_part(while_parts[0], phrasebook())?;
            let right = parse_part(while_parts[1], gerundbook())?;
            let (translation, turn) =
                match (left.primitive.is_translation(), right.primitive.is_turn()) {
                    (true, true) if right.until.is_none() => (left, right),
                    _ => {
                        return Err(ParseError::IncompatibleParallel {
                            left: while_parts[0].to_string(),
                            right: while_parts[1].to_string(),
                        });
                    }
                };
            let t = translation.primitive.classes();
            let r = turn.primitive.classes();
            Program {
                category: Category::Composition,
                segments: vec![Segment {
                    classes: [t[0], t[1], r[2]],
                    until: translation.until.unwrap_or(Until::Forever),
                }],
            }
        }
        _ => return Err(ParseError::TooManyParts { instruction: text }),
    };
    let seconds = program.finite_seconds();
    if seconds > 6.0 + 1e-9 {
        return Err(ParseError::TooLong {
            instruction: text,
            seconds,
        });
    }
    Ok(program)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_primitives_parse_to_their_targets() {
        for p in Primitive::ALL {
            let program = parse(p.phrasings()[0]).expect("canonical phrasing");
            assert_eq!(program.category, Category::Primitive);
            assert_eq!(
                program.segments,
                vec![Segment {
                    classes: p.classes(),
                    until: Until::Forever
                }]
            );
        }
        assert_eq!(
            parse("Walk forward.").expect("punctuation").segments[0].velocities(),
            [0.8, 0.0, 0.0]
        );
        assert_eq!(
            parse("run forward").expect("run").segments[0].velocities(),
            [2.0, 0.0, 0.0]
        );
    }

    #[test]
    fn constraints_accept_singular_plural_and_number_words() {
        assert_eq!(
            parse("turn left for 1 second").expect("1 second").segments[0].until,
            Until::Ticks(50)
        );
        assert_eq!(
            parse("turn left for 3 seconds").expect("3 s").segments[0].until,
            Until::Ticks(150)
        );
        assert_eq!(
            parse("step right for three steps").expect("words").segments[0].until,
            Until::Footsteps {
                count: 3,
                max_ticks: 180
            }
        );
        assert_eq!(
            parse("walk forward for 1 step").expect("1 step").category,
            Category::Constrained
        );
        assert!(matches!(
            parse("walk forward for 7 seconds"),
            Err(ParseError::BadCount { .. })
        ));
        assert!(matches!(
            parse("walk forward for 0 steps"),
            Err(ParseError::BadCount { .. })
        ));
    }

    #[test]
    fn compositions_and_their_bounds() {
        let seq = parse("walk forward then turn left for 2 seconds").expect("sequence");
        assert_eq!(seq.segments.len(), 2);
        assert_eq!(seq.segments[0].until, Until::Ticks(150));
        let par = parse("walk backward while turning right").expect("parallel");
        assert_eq!(par.segments[0].velocities(), [-0.8, 0.0, -0.2]);
        assert!(matches!(
            parse("turn left while turning right"),
            Err(ParseError::IncompatibleParallel { .. })
        ));
        assert!(matches!(
            parse("walk forward for 4 seconds then run forward for 3 seconds"),
            Err(ParseError::TooLong { .. })
        ));
        assert!(matches!(
            parse("stop then walk forward then run"),
            Err(ParseError::TooManyParts { .. })
        ));
    }

    #[test]
    fn unknown_and_empty_instructions_are_named() {
        assert_eq!(parse("  !! "), Err(ParseError::Empty));
        match parse("fly to the moon") {
            Err(ParseError::UnknownBehavior { phrase }) => assert_eq!(phrase, "fly to the moon"),
            other => panic!("{other:?}"),
        }
    }
}
