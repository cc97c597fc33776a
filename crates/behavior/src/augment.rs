//! Surface variants of a grammar instruction with the same meaning, for training the
//! transformer to read meaning rather than one exact wording: phrasings of the primitives that
//! the grammar does not have, politeness and filler, number words, other connectives for "then"
//! and "while", and a parallel composition said as a conjunction ("walk forward and turn left
//! simultaneously"). The program of a variant is the program of its instruction, so a
//! demonstration recorded for the instruction is a demonstration of every variant (no new
//! physics).
//!
//! The word lists avoid the words of the paraphrase sets in `assets/language/` (development
//! and held-out) except the commonest English ones ("please", "and then") and the grammar's own,
//! so that both sets keep measuring generalisation; a test checks the extra phrasings and
//! connectives against both files.

use rand::Rng;

use crate::grammar::Primitive;

/// Phrasings of `primitive` beyond the grammar's ([`Primitive::phrasings`]), for variants.
pub fn extra_phrasings(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::Stop => &[
            "remain stationary",
            "cease all motion",
            "be still",
            "remain in place",
            "come to a standstill",
            "wait here",
        ],
        Primitive::WalkForward => &[
            "stride forward",
            "amble forward",
            "walk onward",
            "travel forward",
            "saunter ahead",
        ],
        Primitive::WalkBackward => &[
            "stride backward",
            "travel backward",
            "amble backward",
            "walk rearward",
            "step back",
            "withdraw",
        ],
        Primitive::StepLeft => &[
            "sidle left",
            "sidle to the left",
            "glide left",
            "translate left",
            "move laterally to the left",
            "crab walk left",
        ],
        Primitive::StepRight => &[
            "sidle right",
            "sidle to the right",
            "glide right",
            "translate right",
            "move laterally to the right",
            "crab walk right",
        ],
        Primitive::TurnLeft => &[
            "swivel left",
            "yaw left",
            "twist to the left",
            "wheel left",
            "rotate counterclockwise",
            "turn your body left",
        ],
        Primitive::TurnRight => &[
            "swivel right",
            "yaw right",
            "twist to the right",
            "wheel right",
            "rotate clockwise",
            "turn your body right",
        ],
        Primitive::RunForward => &[
            "race forward",
            "hurry forward",
            "rush forward",
            "charge forward",
            "bolt forward",
            "sprint ahead",
        ],
    }
}

/// Gerunds of a turn beyond the grammar's ([`Primitive::gerunds`]); empty for translations.
pub fn extra_gerunds(primitive: Primitive) -> &'static [&'static str] {
    match primitive {
        Primitive::TurnLeft => &[
            "swiveling left",
            "yawing left",
            "twisting to the left",
            "wheeling left",
            "turning counterclockwise",
        ],
        Primitive::TurnRight => &[
            "swiveling right",
            "yawing right",
            "twisting to the right",
            "wheeling right",
            "turning clockwise",
        ],
        _ => &[],
    }
}

/// The optional kinds of variant, beyond the grammar's phrasings, number words, politeness and
/// the base connectives. Each one off leaves the random draws of a variant exactly as without it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Extras {
    /// A primitive's grammar phrasing may give way to one of its [`extra_phrasings`] (and a
    /// turn's gerund to one of its [`extra_gerunds`]).
    pub phrasings: bool,
    /// "then" may also become one of [`EXTRA_SEQUENCE_CONNECTIVES`], and "T while G" may be said
    /// as a conjunction of T and the turn's imperative ([`PARALLEL_CONJUNCTIONS`]).
    pub connectives: bool,
}

/// Probability that a variant swaps one grammar phrasing for one of its extra phrasings.
const SWAP_PROBABILITY: f64 = 0.5;
/// Probability that a parallel composition is said as a conjunction, with extra connectives.
const CONJUNCTION_PROBABILITY: f64 = 0.5;

pub(crate) const NUMBER_WORDS: [&str; 6] = ["one", "two", "three", "four", "five", "six"];
pub(crate) const PREFIXES: [&str; 8] = [
    "please ",
    "now ",
    "okay ",
    "robot ",
    "can you ",
    "i want you to ",
    "go ahead and ",
    "i need you to ",
];
pub(crate) const SUFFIXES: [&str; 5] = [" please", " now", " for me", " thanks", " right away"];
pub(crate) const SEQUENCE_CONNECTIVES: [&str; 4] =
    [" then ", " and then ", " then next ", " and next "];
/// Connectives for "then" with [`Extras::connectives`].
pub const EXTRA_SEQUENCE_CONNECTIVES: [&str; 4] = [
    ", then ",
    " and afterwards ",
    " then afterwards ",
    " and subsequently ",
];
pub(crate) const PARALLEL_CONNECTIVES: [&str; 3] = [" while ", " while also ", " whilst "];
/// With [`Extras::connectives`], "T while G" may become T, the first string, an imperative
/// phrasing of G's turn, the second string: "walk forward and turn left simultaneously".
pub const PARALLEL_CONJUNCTIONS: [(&str, &str); 4] = [
    (" and ", " simultaneously"),
    (" and simultaneously ", ""),
    (" and concurrently ", ""),
    (" and ", " concurrently"),
];

/// A random surface variant of `instruction` (a canonical grammar instruction); the original
/// wording is one of the possible outcomes; `extras` says which optional kinds it may use.
pub fn variant(instruction: &str, extras: Extras, rng: &mut impl Rng) -> String {
    let instruction = if extras.phrasings {
        swap_phrasings(instruction, rng)
    } else {
        instruction.to_string()
    };
    let instruction = match instruction.split_once(" while ") {
        Some((translation, gerund))
            if extras.connectives && rng.random_bool(CONJUNCTION_PROBABILITY) =>
        {
            as_conjunction(translation, gerund, extras, rng).unwrap_or(instruction)
        }
        _ => instruction,
    };
    let mut words: Vec<String> = Vec::new();
    for word in instruction.split(' ') {
        match word.parse::<usize>() {
            Ok(n) if (1..=NUMBER_WORDS.len()).contains(&n) && rng.random_bool(0.5) => {
                words.push(NUMBER_WORDS[n - 1].to_string());
            }
            _ => words.push(word.to_string()),
        }
    }
    let mut text = words.join(" ");
    let sequence = options(
        &SEQUENCE_CONNECTIVES,
        &EXTRA_SEQUENCE_CONNECTIVES,
        extras.connectives,
    );
    for (keyword, options) in [
        (" then ", &sequence[..]),
        (" while ", &PARALLEL_CONNECTIVES),
    ] {
        if text.contains(keyword) {
            let replacement = options[rng.random_range(0..options.len())];
            text = text.replacen(keyword, replacement, 1);
        }
    }
    if rng.random_bool(0.4) {
        text = format!("{}{text}", PREFIXES[rng.random_range(0..PREFIXES.len())]);
    }
    if rng.random_bool(0.25) {
        text.push_str(SUFFIXES[rng.random_range(0..SUFFIXES.len())]);
    }
    text
}

/// `base`, followed by `extra` when `with_extra`: the choices of one draw.
fn options<'a>(base: &[&'a str], extra: &[&'a str], with_extra: bool) -> Vec<&'a str> {
    let extra = if with_extra { extra } else { &[] };
    base.iter().chain(extra).copied().collect()
}

/// "`translation` while `gerund`" as a conjunction of the translation and an imperative
/// phrasing of the gerund's turn ([`PARALLEL_CONJUNCTIONS`]); `None` if `gerund` is no turn's.
fn as_conjunction(
    translation: &str,
    gerund: &str,
    extras: Extras,
    rng: &mut impl Rng,
) -> Option<String> {
    let turn = Primitive::ALL
        .into_iter()
        .find(|&p| p.gerunds().contains(&gerund) || extra_gerunds(p).contains(&gerund))?;
    let imperatives = options(turn.phrasings(), extra_phrasings(turn), extras.phrasings);
    let imperative = imperatives[rng.random_range(0..imperatives.len())];
    let (between, after) = PARALLEL_CONJUNCTIONS[rng.random_range(0..PARALLEL_CONJUNCTIONS.len())];
    Some(format!("{translation}{between}{imperative}{after}"))
}

/// `instruction` with each grammar phrasing of a primitive (or gerund of a turn) replaced, with
/// probability [`SWAP_PROBABILITY`], by one of its extra ones; phrasings are matched as whole
/// words, longest first ("side step left" before "step left", "run forward" before "run").
fn swap_phrasings(instruction: &str, rng: &mut impl Rng) -> String {
    let mut candidates: Vec<(Vec<&str>, &[&str])> = Primitive::ALL
        .iter()
        .flat_map(|&p| {
            let phrasings = p.phrasings().iter().map(move |s| (*s, extra_phrasings(p)));
            let gerunds = p.gerunds().iter().map(move |s| (*s, extra_gerunds(p)));
            phrasings.chain(gerunds)
        })
        .map(|(phrase, extras)| (phrase.split(' ').collect(), extras))
        .collect();
    candidates.sort_by_key(|(words, _)| std::cmp::Reverse(words.len()));
    let words: Vec<&str> = instruction.split(' ').collect();
    let mut out: Vec<&str> = Vec::new();
    let mut i = 0;
    while i < words.len() {
        match candidates
            .iter()
            .find(|(phrase, _)| words[i..].starts_with(phrase))
        {
            Some((phrase, extras)) => {
                if !extras.is_empty() && rng.random_bool(SWAP_PROBABILITY) {
                    out.push(extras[rng.random_range(0..extras.len())]);
                } else {
                    out.extend_from_slice(phrase);
                }
                i += phrase.len();
            }
            None => {
                out.push(words[i]);
                i += 1;
            }
        }
    }
    out.join(" ")
}

/// `count` distinct wordings of `instruction`, the instruction itself first (fewer when the
/// variants run out after a bounded number of draws); `extras` as for [`variant`].
pub fn wordings(
    instruction: &str,
    count: usize,
    extras: Extras,
    rng: &mut impl Rng,
) -> Vec<String> {
    distinct_draws(instruction, count, || variant(instruction, extras, rng))
}

/// `first`, then distinct results of `draw` until there are `count` (fewer when `8 * count`
/// draws do not find them).
pub(crate) fn distinct_draws(
    first: &str,
    count: usize,
    mut draw: impl FnMut() -> String,
) -> Vec<String> {
    let mut out = vec![first.to_string()];
    for _ in 0..count.saturating_mul(8) {
        if out.len() >= count {
            break;
        }
        let v = draw();
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// The words a phrasing for training may use without weakening the paraphrase sets in
/// `assets/language/` (development and held-out) as measures of generalisation.
#[cfg(test)]
pub(crate) mod word_check {
    use std::collections::HashSet;

    use crate::grammar::Primitive;

    /// The paraphrase sets the wide and extra phrasings avoid: the first development set and
    /// the held-out set.
    pub(crate) const WIDE_CHECKED_SETS: [&str; 2] =
        ["paraphrases.jsonl", "paraphrases_heldout.jsonl"];

    /// Whether a word may appear in a training phrasing: a word of the grammar's phrasings, one
    /// of the commonest English words or of `also_common`, or no word of the paraphrase sets
    /// `sets` (file names in `assets/language/`).
    pub(crate) fn allowed_words(
        also_common: &[&str],
        sets: &[&str],
    ) -> impl Fn(&str) -> bool + use<> {
        let common: HashSet<String> = Primitive::ALL
            .iter()
            .flat_map(|p| p.phrasings().iter().chain(p.gerunds()))
            .flat_map(|s| s.split(' '))
            .chain(["a", "the", "your", "and", "then", "while"])
            .chain(also_common.iter().copied())
            .map(str::to_string)
            .collect();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/language");
        let mut paraphrase_words = HashSet::new();
        for file in sets {
            let text = std::fs::read_to_string(root.join(file)).expect("paraphrase set");
            for line in text.lines().filter(|l| !l.trim().is_empty()) {
                let value: serde_json::Value = serde_json::from_str(line).expect("JSON line");
                let paraphrase = value["text"].as_str().expect("text").to_lowercase();
                paraphrase_words.extend(words(&paraphrase).map(str::to_string));
            }
        }
        move |word: &str| common.contains(word) || !paraphrase_words.contains(word)
    }

    /// The alphabetic words of `text`.
    pub(crate) fn words(text: &str) -> impl Iterator<Item = &str> {
        text.split(|c: char| !c.is_ascii_alphabetic())
            .filter(|w| !w.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// `text` with every extra phrasing put back as its primitive's canonical phrasing (and
    /// every extra gerund as the turn's first gerund), longest first.
    fn canonical_phrasings(text: &str) -> String {
        let mut pairs: Vec<(&str, &str)> = Primitive::ALL
            .iter()
            .flat_map(|&p| {
                let phrasings = extra_phrasings(p)
                    .iter()
                    .map(move |e| (*e, p.phrasings()[0]));
                let gerunds = extra_gerunds(p).iter().map(move |e| (*e, p.gerunds()[0]));
                phrasings.chain(gerunds)
            })
            .collect();
        pairs.sort_by_key(|(extra, _)| std::cmp::Reverse(extra.len()));
        pairs
            .iter()
            .fold(text.to_string(), |t, (extra, canonical)| {
                t.replace(extra, canonical)
            })
    }

    #[test]
    fn extra_phrasings_avoid_the_words_of_the_paraphrase_sets() {
        let allowed = word_check::allowed_words(&[], &word_check::WIDE_CHECKED_SETS);
        for p in Primitive::ALL {
            for extra in extra_phrasings(p).iter().chain(extra_gerunds(p)) {
                assert!(
                    crate::parse(extra).is_err(),
                    "'{extra}' is already in the grammar"
                );
                for word in extra.split(' ') {
                    assert!(
                        allowed(word),
                        "'{word}' of '{extra}' is a word of the paraphrase sets"
                    );
                }
            }
        }
        let conjunctions = PARALLEL_CONJUNCTIONS.iter().flat_map(|(b, a)| [*b, *a]);
        for connective in EXTRA_SEQUENCE_CONNECTIVES
            .iter()
            .copied()
            .chain(conjunctions)
        {
            for word in word_check::words(connective) {
                assert!(
                    allowed(word),
                    "'{word}' of '{connective}' is a word of the paraphrase sets"
                );
            }
        }
    }

    #[test]
    fn variants_keep_the_meaning_the_parser_reads() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let instruction = "walk forward for 3 steps then turn left for 2 seconds";
        let extras = Extras {
            phrasings: true,
            connectives: true,
        };
        let all = wordings(instruction, 24, extras, &mut rng);
        assert_eq!(all[0], instruction);
        assert!(all.len() > 6, "{all:?}");
        let mut seen_number_word = false;
        let mut seen_extra_phrasing = false;
        let mut seen_extra_connective = false;
        for v in &all {
            let core = PREFIXES.iter().fold(v.clone(), |t, p| {
                t.strip_prefix(p).unwrap_or(&t).to_string()
            });
            let core = SUFFIXES
                .iter()
                .fold(core, |t, s| t.strip_suffix(s).unwrap_or(&t).to_string());
            let core = SEQUENCE_CONNECTIVES
                .iter()
                .chain(&EXTRA_SEQUENCE_CONNECTIVES)
                .fold(core, |t, c| t.replace(c, " then "));
            seen_extra_connective |= EXTRA_SEQUENCE_CONNECTIVES.iter().any(|c| v.contains(c));
            let core = canonical_phrasings(&core);
            seen_extra_phrasing |= Primitive::ALL
                .iter()
                .flat_map(|&p| extra_phrasings(p))
                .any(|e| v.contains(e));
            seen_number_word |= core.contains("three");
            assert_eq!(
                crate::parse(&core.replace("three", "3").replace("two", "2")),
                crate::parse(instruction),
                "{v}"
            );
        }
        assert!(seen_number_word, "{all:?}");
        assert!(seen_extra_phrasing, "{all:?}");
        assert!(seen_extra_connective, "{all:?}");
        let again = wordings(instruction, 24, extras, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(all, again, "same seed, same wordings");
    }

    #[test]
    fn a_parallel_composition_said_as_a_conjunction_keeps_its_parts() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let extras = Extras {
            phrasings: false,
            connectives: true,
        };
        let translation = "walk forward for 3 seconds";
        let instruction = format!("{translation} while turning left");
        let mut conjunctions = 0;
        for _ in 0..60 {
            let v = variant(&instruction, extras, &mut rng);
            let core = PREFIXES.iter().fold(v.clone(), |t, p| {
                t.strip_prefix(p).unwrap_or(&t).to_string()
            });
            let core = SUFFIXES
                .iter()
                .fold(core, |t, s| t.strip_suffix(s).unwrap_or(&t).to_string())
                .replace("three", "3");
            if PARALLEL_CONNECTIVES.iter().any(|c| core.contains(c)) {
                continue;
            }
            let (between, after) = PARALLEL_CONJUNCTIONS
                .iter()
                .find(|(b, a)| core.contains(b) && core.ends_with(a))
                .unwrap_or_else(|| panic!("'{v}' is neither form"));
            let (left, right) = core.split_once(between).expect("the conjunction");
            let right = right.strip_suffix(after).expect("the ending");
            assert_eq!(crate::parse(left), crate::parse(translation), "{v}");
            assert!(Primitive::TurnLeft.phrasings().contains(&right), "{v}");
            conjunctions += 1;
        }
        assert!((10..50).contains(&conjunctions), "{conjunctions} of 60");
    }

    #[test]
    fn without_extras_no_extra_connective_appears() {
        for instruction in [
            "walk backward for 2 steps then run forward",
            "step left while turning right",
        ] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            for v in wordings(instruction, 12, Extras::default(), &mut rng) {
                assert!(
                    !EXTRA_SEQUENCE_CONNECTIVES.iter().any(|c| v.contains(c))
                        && !v.contains("simultaneously")
                        && !v.contains("concurrently"),
                    "{v}"
                );
            }
        }
    }

    #[test]
    fn without_extra_phrasings_only_the_grammar_phrasings_appear() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for v in wordings(
            "run forward for 2 seconds then stop",
            12,
            Extras::default(),
            &mut rng,
        ) {
            assert!(v.contains("run forward") && v.contains("stop"), "{v}");
        }
    }

    #[test]
    fn a_parallel_composition_gets_other_turn_gerunds_and_keeps_its_meaning() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let instruction = "walk backward while turning right";
        let swapped: Vec<String> = (0..40)
            .map(|_| swap_phrasings(instruction, &mut rng))
            .collect();
        assert!(
            swapped.iter().any(|s| extra_gerunds(Primitive::TurnRight)
                .iter()
                .any(|g| s.ends_with(g))),
            "{swapped:?}"
        );
        for s in &swapped {
            assert_eq!(
                crate::parse(&canonical_phrasings(s)),
                crate::parse(instruction),
                "{s}"
            );
        }
    }
}
