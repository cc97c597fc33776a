//! The adversarial function on every behavior the grammar can express.

use ilc_behavior::grammar::Primitive;
use ilc_behavior::parse;
use ilc_eval::adversarial::{most_conflicting, phrase};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Every behavior: the 8 primitives and each translation with each turn.
fn behaviors() -> Vec<[u8; 3]> {
    let mut out: Vec<[u8; 3]> = Primitive::ALL.iter().map(|p| p.classes()).collect();
    for t in Primitive::ALL.iter().filter(|p| p.is_translation()) {
        for turn in [0u8, 2] {
            let c = t.classes();
            out.push([c[0], c[1], turn]);
        }
    }
    out
}

#[test]
fn every_behavior_maps_to_an_expressible_conflicting_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for b in behaviors() {
        let adversary = most_conflicting(b);
        assert_ne!(adversary, b, "{b:?} must change");
        let text =
            phrase(adversary, &mut rng).unwrap_or_else(|| panic!("{adversary:?} has no phrasing"));
        let program = parse(&text).unwrap_or_else(|e| panic!("'{text}': {e}"));
        assert_eq!(program.segments[0].classes, adversary, "'{text}'");
        // Turns always flip; x moves to the far end, or a side step flips side.
        assert_eq!(adversary[2], 2 - b[2]);
        if b[1] != 1 {
            assert_eq!(adversary[1], 2 - b[1]);
        } else {
            assert!(
                matches!((b[0], adversary[0]), (0 | 1, 3) | (2 | 3, 0)),
                "{b:?} -> {adversary:?}"
            );
        }
    }
    assert_eq!(
        most_conflicting([0, 1, 0]),
        [3, 1, 2],
        "walk backward while turning right -> run forward while turning left"
    );
}
