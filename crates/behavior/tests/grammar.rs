//! Every generated instruction parses to its own category and fits the context; sampling is
//! reproducible from a seed.

use ilc_behavior::generator::{
    instructions, parallel_compositions, sample, sample_parallel,
    unconstrained_parallel_compositions,
};
use ilc_behavior::grammar::{Category, Primitive};
use ilc_behavior::parse;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn every_instruction_of_every_category_parses_to_that_category() {
    for category in Category::ALL {
        let all = instructions(category);
        assert!(!all.is_empty());
        for text in all {
            let program = parse(text).unwrap_or_else(|e| panic!("'{text}': {e}"));
            assert_eq!(program.category, category, "'{text}'");
            assert!(program.finite_seconds() <= 6.0 + 1e-9, "'{text}'");
        }
    }
    assert_eq!(instructions(Category::Primitive).len(), 40);
    assert_eq!(instructions(Category::Constrained).len(), 480);
}

#[test]
fn the_parallel_compositions_are_the_compositions_said_with_while() {
    let compositions = instructions(Category::Composition);
    let parallel = parallel_compositions();
    let with_while: Vec<&String> = compositions
        .iter()
        .filter(|c| c.contains(" while "))
        .collect();
    assert_eq!(with_while.len(), parallel.len());
    assert!(with_while.into_iter().eq(parallel.iter()));
    // 5 translations x 5 phrasings x 13 (unconstrained, 6 seconds, 6 steps) x 2 turns x 4 gerunds.
    assert_eq!(parallel.len(), 2600);
    assert!(
        parallel.len() * 20 < compositions.len(),
        "{}",
        compositions.len()
    );
    let unconstrained = unconstrained_parallel_compositions();
    assert_eq!(
        unconstrained.len(),
        200,
        "5 x 5 phrasings x 2 turns x 4 gerunds"
    );
    for free in unconstrained {
        assert!(parse(free).is_ok_and(|p| !p.is_finite()), "{free} runs on");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..50 {
        let drawn = sample_parallel(&mut rng);
        assert!(parallel.iter().any(|p| p == drawn), "'{drawn}'");
    }
}

#[test]
fn at_least_four_phrasings_including_the_canonical_ones() {
    let canonical = [
        "stop",
        "walk forward",
        "walk backward",
        "step left",
        "step right",
        "turn left",
        "turn right",
        "run forward",
    ];
    for (p, c) in Primitive::ALL.iter().zip(canonical) {
        assert!(p.phrasings().len() >= 4);
        assert_eq!(p.phrasings()[0], c);
    }
}

#[test]
fn sampling_is_reproducible() {
    let draw = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..20)
            .map(|_| sample(Category::Composition, &mut rng).to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(draw(3), draw(3));
    assert_ne!(draw(3), draw(4));
}

#[test]
fn the_paraphrase_sets_are_new_language_with_canonical_meanings() {
    for file in [
        "paraphrases.jsonl",
        "paraphrases_heldout.jsonl",
        "paraphrases_dev2.jsonl",
        "paraphrases_fresh34.jsonl",
        "paraphrases_dev3.jsonl",
        "paraphrases_dev4.jsonl",
        "paraphrases_fresh41.jsonl",
        "paraphrases_fresh42.jsonl",
        "paraphrases_fresh43.jsonl",
        "paraphrases_fresh44.jsonl",
        "paraphrases_fresh45.jsonl",
        "paraphrases_fresh46.jsonl",
        "paraphrases_fresh48.jsonl",
        "paraphrases_fresh51.jsonl",
        "paraphrases_fresh52.jsonl",
        "paraphrases_dev52.jsonl",
        "paraphrases_fresh52b.jsonl",
        "paraphrases_fresh53.jsonl",
        "paraphrases_dev53.jsonl",
        "paraphrases_fresh53c.jsonl",
    ] {
        check_paraphrase_set(file);
    }
}

fn check_paraphrase_set(file: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/language")
        .join(file);
    let text = std::fs::read_to_string(path).expect("paraphrase set");
    let mut categories = std::collections::HashSet::new();
    let mut in_grammar = Vec::new();
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let value: serde_json::Value = serde_json::from_str(line).expect("JSON line");
        let paraphrase = value["text"].as_str().expect("text");
        let canonical = value["canonical"].as_str().expect("canonical");
        categories.insert(format!(
            "{:?}",
            parse(canonical)
                .unwrap_or_else(|e| panic!("'{canonical}': {e}"))
                .category
        ));
        if parse(paraphrase).is_ok() {
            in_grammar.push(paraphrase.to_string());
        }
    }
    assert!(
        in_grammar.is_empty(),
        "{file}: {in_grammar:?} already in the grammar: not paraphrases"
    );
    assert_eq!(
        categories.len(),
        3,
        "primitives, constrained commands and compositions alike"
    );
}

#[test]
fn categories_are_named_in_any_case_and_a_wrong_name_lists_the_choices() {
    for category in Category::ALL {
        let name = format!("{category:?}");
        assert_eq!(name.to_uppercase().parse::<Category>(), Ok(category));
        assert_eq!(name.to_lowercase().parse::<Category>(), Ok(category));
    }
    let error = "compositions".parse::<Category>().unwrap_err();
    assert!(
        error.contains("primitive, constrained or composition"),
        "{error}"
    );
}
