//! Surface variants of a grammar instruction with the same meaning, for training the
//! transformer to read meaning rather than one exact wording: politeness and filler, number
//! words, other connectives for "then" and "while". The program of a variant is the program of
//! its instruction, so a demonstration recorded for the instruction is a demonstration of every
//! variant (no new physics).
//!
//! The word lists avoid the words of the development paraphrases in
//! `assets/language/paraphrases.jsonl` except the commonest English ones ("please", "and then"),
//! so that set keeps measuring generalisation.

use rand::Rng;

const NUMBER_WORDS: [&str; 6] = ["one", "two", "three", "four", "five", "six"];
const PREFIXES: [&str; 8] = [
    "please ",
    "now ",
    "okay ",
    "robot ",
    "can you ",
    "i want you to ",
    "go ahead and ",
    "i need you to ",
];
const SUFFIXES: [&str; 5] = [" please", " now", " for me", " thanks", " right away"];
const SEQUENCE_CONNECTIVES: [&str; 4] = [" then ", " and then ", " then next ", " and next "];
const PARALLEL_CONNECTIVES: [&str; 3] = [" while ", " while also ", " whilst "];

/// A random surface variant of `instruction` (a canonical grammar instruction); the original
/// wording is one of the possible outcomes.
pub fn variant(instruction: &str, rng: &mut impl Rng) -> String {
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
    for (keyword, options) in [
        (" then ", &SEQUENCE_CONNECTIVES[..]),
        (" while ", &PARALLEL_CONNECTIVES[..]),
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

/// `count` distinct wordings of `instruction`, the instruction itself first (fewer when the
/// variants run out after a bounded number of draws).
pub fn wordings(instruction: &str, count: usize, rng: &mut impl Rng) -> Vec<String> {
    let mut out = vec![instruction.to_string()];
    for _ in 0..count.saturating_mul(8) {
        if out.len() >= count {
            break;
        }
        let v = variant(instruction, rng);
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn variants_keep_the_meaning_the_parser_reads() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let instruction = "walk forward for 3 steps then turn left for 2 seconds";
        let all = wordings(instruction, 12, &mut rng);
        assert_eq!(all[0], instruction);
        assert!(all.len() > 6, "{all:?}");
        let mut seen_number_word = false;
        for v in &all {
            let core = PREFIXES.iter().fold(v.clone(), |t, p| {
                t.strip_prefix(p).unwrap_or(&t).to_string()
            });
            let core = SUFFIXES
                .iter()
                .fold(core, |t, s| t.strip_suffix(s).unwrap_or(&t).to_string());
            let core = SEQUENCE_CONNECTIVES
                .iter()
                .fold(core, |t, c| t.replace(c, " then "));
            seen_number_word |= core.contains("three");
            assert_eq!(
                crate::parse(&core.replace("three", "3").replace("two", "2")),
                crate::parse(instruction),
                "{v}"
            );
        }
        assert!(seen_number_word, "{all:?}");
        let again = wordings(instruction, 12, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(all, again, "same seed, same wordings");
    }
}
