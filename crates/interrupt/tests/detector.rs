//! Dataset rules on a hand-made episode, and a detector that learns a separable problem and
//! reloads.

use std::collections::HashMap;

use ilc_eval::protocol::{EpisodeOutcome, InterruptionRecord, TickRecord};
use ilc_interrupt::classifier::{Detector, DetectorConfig, save, train};
use ilc_interrupt::dataset::{Example, balance, examples_from_episode, split_by_episode};
use ilc_interrupt::roc::auroc;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn tick(t: u32, active: usize, onset: u32) -> TickRecord {
    TickRecord {
        tick: t,
        state: vec![t as f32; 42],
        active,
        onset,
        command: [0.0; 3],
    }
}

fn episode(failed: bool) -> EpisodeOutcome {
    EpisodeOutcome {
        failed,
        fall_time: failed.then_some(0.12),
        seconds: 0.2,
        first_instruction: "stop".into(),
        interruptions: vec![
            InterruptionRecord {
                time: 0.04,
                text: "walk forward".into(),
                delay_ticks: Some(0),
            },
            InterruptionRecord {
                time: 0.08,
                text: "run forward".into(),
                delay_ticks: Some(0),
            },
        ],
        ticks: vec![
            tick(0, 0, 0),
            tick(1, 0, 0),
            tick(2, 1, 2),
            tick(3, 1, 2),
            tick(4, 2, 4),
            tick(5, 2, 4),
        ],
    }
}

#[test]
fn labels_follow_the_paper() {
    let failed = examples_from_episode(&episode(true), 7);
    assert_eq!(
        failed.len(),
        2,
        "ticks from the last instruction's onset to the fall"
    );
    assert!(
        failed
            .iter()
            .all(|e| e.unstable && e.instruction == "run forward" && e.episode == 7)
    );
    assert_eq!(
        failed.iter().map(|e| e.at_switch).collect::<Vec<_>>(),
        [true, false],
        "the first is the state the gate judged"
    );
    let ok = examples_from_episode(&episode(false), 8);
    assert_eq!(ok.len(), 4, "every tick with an active interruption");
    assert!(ok.iter().all(|e| !e.unstable));
    assert_eq!(
        ok.iter()
            .filter(|e| e.instruction == "walk forward")
            .count(),
        2
    );
    assert_eq!(
        ok.iter().filter(|e| e.at_switch).count(),
        2,
        "one switch per interruption"
    );

    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let balanced = balance(failed.into_iter().chain(ok).collect(), &mut rng);
    assert_eq!(balanced.iter().filter(|e| e.unstable).count(), 2);
    assert_eq!(balanced.len(), 4);
    let many: Vec<Example> = (0..50)
        .flat_map(|k| examples_from_episode(&episode(k % 2 == 0), k))
        .collect();
    let (train_set, test_set) = split_by_episode(many, 0.2, &mut rng);
    let train_episodes: std::collections::HashSet<_> =
        train_set.iter().map(|e| e.episode).collect();
    assert!(
        test_set
            .iter()
            .all(|e| !train_episodes.contains(&e.episode)),
        "no episode on both sides"
    );
    assert_eq!(
        test_set
            .iter()
            .map(|e| e.episode)
            .collect::<std::collections::HashSet<_>>()
            .len(),
        10
    );
}

#[test]
fn detector_learns_a_separable_rule_and_reloads() -> anyhow::Result<()> {
    // Unstable when state[0] > 0 and the instruction is "run forward".
    let embeddings = HashMap::from([
        ("run forward".to_string(), vec![1.0, 0.0, 0.0, 0.0]),
        ("stop".to_string(), vec![0.0, 1.0, 0.0, 0.0]),
    ]);
    let examples: Vec<Example> = (0..400)
        .map(|k| {
            let x = ((k * 37 % 200) as f32 - 100.0) / 50.0;
            let run = k % 3 != 0;
            let mut state = vec![0.0; 42];
            state[0] = x;
            Example {
                state,
                instruction: if run { "run forward" } else { "stop" }.into(),
                unstable: run && x > 0.0,
                episode: k,
                at_switch: false,
            }
        })
        .collect();
    let config = DetectorConfig {
        embedding_dim: 4,
        embedder_id: "toy".into(),
        state_dim: 42,
        state_mean: vec![],
        state_std: vec![],
        threshold: 0.5,
        provenance: "test".into(),
    };
    let wrong_size = DetectorConfig {
        state_dim: 44,
        ..config.clone()
    };
    assert!(
        matches!(
            train(wrong_size, &examples, &embeddings, 1, 1e-3, 2),
            Err(ilc_interrupt::classifier::DetectorError::Size { .. })
        ),
        "states of another size are an error, not a panic"
    );
    let (detector, varmap, losses) = train(config, &examples, &embeddings, 30, 1e-3, 2)?;
    assert!(
        losses.last().expect("epochs") < &(losses[0] * 0.5),
        "{losses:?}"
    );
    let scores = detector.score(&examples, &embeddings)?;
    let labels: Vec<bool> = examples.iter().map(|e| e.unstable).collect();
    assert!(auroc(&labels, &scores) > 0.98);
    let dir = std::env::temp_dir().join(format!("ilc-detector-{}", std::process::id()));
    save(&varmap, detector.config(), &dir)?;
    let loaded = Detector::load(&dir)?;
    let p = loaded.probability(&[1.0, 0.0, 0.0, 0.0], &examples[0].state)?;
    assert!((p - scores[0]).abs() < 1e-5);
    assert!(
        loaded.probability(&[1.0], &examples[0].state).is_err(),
        "a wrong embedding size is an error"
    );
    Ok(())
}
