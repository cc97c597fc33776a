//! The protocol end to end on the real stack (shipped policy, MiniLM, an untrained behavior
//! transformer of reduced size): reproducible episodes, argument errors, shards that merge into
//! the whole run, Wilson intervals.

use std::collections::HashMap;
use std::path::Path;

use ilc_behavior::controller::GentleBounds;
use ilc_behavior::demonstrations::{Dataset, DatasetIndex, DemoEntry, STATE_DIM};
use ilc_behavior::grammar::Category;
use ilc_behavior::training::{BehaviorTrainConfig, BehaviorTrainer, TrainedBehavior};
use ilc_behavior::transformer::BehaviorConfig;
use ilc_eval::grid::{GridConfig, Stack, merge, run_grid, wilson_pct};
use ilc_eval::{Distribution, DropEveryInterruption, EvalError, Gate, GateDecision};
use ilc_language::{CachedEmbedder, Device, Embedder, ModelSource};
use ilc_sim::{CassieModel, CassieState, SimConfig};

fn untrained_behavior(embedder: &dyn Embedder, dir: &Path) -> anyhow::Result<TrainedBehavior> {
    let text = "walk forward";
    let index = DatasetIndex {
        state_dim: STATE_DIM,
        demos: (0..4)
            .map(|k| DemoEntry {
                instruction: text.into(),
                category: Category::Primitive,
                offset: k * 3,
                length: 3,
                fell: false,
                seed: 0,
            })
            .collect(),
        policy: "none".into(),
        executed_by: None,
        wall_seconds: 0.0,
    };
    let dataset = Dataset {
        index,
        states: vec![0.5; 12 * STATE_DIM],
        targets: [2, 1, 1, 0].repeat(12),
        parts: Vec::new(),
    };
    let embeddings = HashMap::from([(text.to_string(), vec![embedder.embed(text)?])]);
    let model = BehaviorConfig {
        part_dim: 32,
        encoder_hidden: 64,
        layers: 1,
        heads: 4,
        feed_forward: 64,
        ..BehaviorConfig::paper(embedder.dim(), embedder.model_id(), STATE_DIM)
    };
    let trainer = BehaviorTrainer::new(BehaviorTrainConfig::default(), model, dataset, embeddings)?;
    trainer.save(dir, "untrained, for protocol tests")?;
    Ok(TrainedBehavior::load(dir)?)
}

#[test]
fn shards_merge_into_the_whole_run_and_episodes_are_reproducible() -> anyhow::Result<()> {
    let embedder = CachedEmbedder::in_memory(ilc_language::load(
        &ModelSource::default_model()?,
        &Device::Cpu,
    )?);
    let dir = std::env::temp_dir().join(format!("ilc-grid-{}", std::process::id()));
    let behavior = untrained_behavior(&embedder, &dir)?;
    let model = CassieModel::embedded()?;
    let policy_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/policy");
    let stack = Stack {
        model: &model,
        sim: SimConfig {
            physics_rate_hz: 1000.0,
            ..SimConfig::default()
        },
        policy_dir: &policy_dir,
        behavior: &behavior,
        embedder: &embedder,
        // Fewer lanes than a thread's episodes: lanes take new episodes as theirs end.
        lanes: 3,
    };
    let config = GridConfig {
        distributions: vec![Distribution::Adversarial],
        frequencies: vec![2.0],
        counts: vec![1, 2],
        episodes_per_cell: 2,
        seed: 9,
        shard: (0, 1),
    };
    let whole = run_grid(&stack, &config, 2, &|| None, &|_| {})?;
    assert_eq!(whole.cells.len(), 2);
    assert!(
        whole
            .cells
            .iter()
            .all(|c| c.episodes == 2 && c.interruptions_issued == 2 * c.interruptions as usize)
    );
    let again = run_grid(&stack, &config, 1, &|| None, &|_| {})?;
    assert_eq!(
        whole, again,
        "same seeds, any thread count (other episodes beside each in its lanes), same results"
    );
    let shards: Vec<_> = (0..2)
        .map(|i| {
            run_grid(
                &stack,
                &GridConfig {
                    shard: (i, 2),
                    ..config.clone()
                },
                1,
                &|| None,
                &|_| {},
            )
        })
        .collect::<Result<_, _>>()?;
    let shard_cells: Vec<_> = shards.iter().map(|s| s.cells.clone()).collect();
    assert_eq!(merge(&shard_cells)?, whole.cells);
    let fell: usize = whole.cells.iter().map(|c| c.failures).sum();
    assert_eq!(whole.falls.len(), fell, "one record per fall");
    for fall in &whole.falls {
        assert!(fall.outcome.failed && fall.outcome.fall_time.is_some());
        assert!(
            fall.outcome.ticks.is_empty(),
            "no per-tick records in a grid run"
        );
        assert!(fall.outcome.interruptions.len() <= fall.cell.interruptions as usize);
    }
    let sharded_falls: usize = shards.iter().map(|s| s.falls.len()).sum();
    assert_eq!(sharded_falls, fell, "the shards hold the same falls");

    let drop_all = || Some(Box::new(DropEveryInterruption) as Box<dyn Gate>);
    let dropped = run_grid(&stack, &config, 2, &drop_all, &|_| {})?;
    for cell in &dropped.cells {
        assert_eq!(cell.interruptions_ignored, cell.interruptions_issued);
        assert_eq!(cell.delay_ticks_sum, 0);
    }

    let watching = |first| move || Some(Box::new(Watching { first }) as Box<dyn Gate>);
    let watched = run_grid(&stack, &config, 2, &watching(false), &|_| {})?;
    assert!(
        watched
            .cells
            .iter()
            .all(|c| c.first_instructions_made_gentle == 0 && c.first_gentle_ticks_sum == 0),
        "the first instruction is not watched unless the gate asks"
    );
    for cell in watched.cells.iter().filter(|c| c.failures == 0) {
        assert_eq!(
            cell.interruptions_gentle, cell.interruptions_issued,
            "every interruption switched at once, then was made gentle a tick later"
        );
    }
    assert!(watched.cells.iter().any(|c| c.interruptions_gentle > 0));
    for fall in &watched.falls {
        for record in &fall.outcome.interruptions {
            assert!(!record.gentle, "switched at once");
            let made_gentle = record.made_gentle_after_ticks;
            assert!(
                made_gentle.is_none_or(|ticks| ticks == 1),
                "{made_gentle:?}"
            );
        }
    }
    let watched_first = run_grid(&stack, &config, 2, &watching(true), &|_| {})?;
    for (first, not_first) in watched_first.cells.iter().zip(&watched.cells) {
        assert_eq!(first.first_instructions_made_gentle, first.episodes);
        assert_eq!(first.interruptions_issued, not_first.interruptions_issued);
    }
    assert!(
        watched_first
            .cells
            .iter()
            .any(|c| c.first_gentle_ticks_sum > 0),
        "a first instruction made gentle at its first tick ramps its commands"
    );
    for fall in &watched_first.falls {
        assert_eq!(
            fall.outcome.first_made_gentle_at_tick,
            Some(0),
            "made gentle at the episode's first tick"
        );
    }

    let bad = GridConfig {
        frequencies: vec![0.0],
        ..config.clone()
    };
    assert!(matches!(
        run_grid(&stack, &bad, 1, &|| None, &|_| {}),
        Err(EvalError::InvalidArgument(_))
    ));
    let bad = GridConfig {
        shard: (2, 2),
        ..config.clone()
    };
    assert!(matches!(
        run_grid(&stack, &bad, 1, &|| None, &|_| {}),
        Err(EvalError::InvalidArgument(_))
    ));
    let no_lanes = Stack { lanes: 0, ..stack };
    assert!(matches!(
        run_grid(&no_lanes, &config, 1, &|| None, &|_| {}),
        Err(EvalError::InvalidArgument(_))
    ));
    Ok(())
}

/// A gate that switches every instruction at once and makes it gentle at the first tick after
/// (the first instruction of an episode too, at its first tick, when `first` is set).
struct Watching {
    first: bool,
}

impl Gate for Watching {
    fn decide(&mut self, _: &CassieState, _: f64, _: &[f32], _: u32) -> GateDecision {
        GateDecision::Switch
    }

    fn monitor(&mut self, _: &CassieState, _: f64, _: &[f32], ticks: u32) -> Option<GentleBounds> {
        (ticks == 1).then_some(GentleBounds::symmetric(0.5))
    }

    fn watches_first_instruction(&self) -> bool {
        self.first
    }
}

#[test]
fn wilson_interval_matches_a_hand_computation() {
    // 5 of 100: centre (0.05 + 1.92/100) / 1.0384 = 0.06664, half-width 0.04447 -> [2.15%, 11.18%].
    let (lo, hi) = wilson_pct(5, 100);
    assert!(
        (lo - 2.154).abs() < 0.01 && (hi - 11.175).abs() < 0.01,
        "{lo} {hi}"
    );
    let (lo, hi) = wilson_pct(0, 2048);
    assert_eq!(lo, 0.0);
    assert!(hi > 0.0 && hi < 0.2);
}

#[test]
fn gate_totals_sum_a_distributions_cells_and_pair_them_with_a_baseline() {
    use ilc_eval::grid::{CellResult, GateTotals};
    let cell = |distribution, failures, ignored, delay| CellResult {
        distribution,
        frequency: 1.0,
        interruptions: 2,
        episodes: 10,
        failures,
        failure_pct: 10.0 * failures as f64,
        ci_low_pct: 0.0,
        ci_high_pct: 0.0,
        ignored_pct: None,
        mean_delay_ticks: None,
        interruptions_issued: 20,
        interruptions_ignored: ignored,
        delay_ticks_sum: delay,
        interruptions_gentle: 2,
        gentle_ticks_sum: 50,
        first_instructions_made_gentle: 0,
        first_gentle_ticks_sum: 0,
        simulated_ms: 0,
    };
    let gated = [
        cell(Distribution::Random, 1, 2, 30),
        cell(Distribution::Random, 0, 1, 10),
        cell(Distribution::Adversarial, 5, 9, 99),
    ];
    let random = GateTotals::of(&gated, Distribution::Random);
    assert_eq!(
        random,
        GateTotals {
            episodes: 20,
            failures: 1,
            issued: 40,
            ignored: 3,
            delay_ticks: 40,
            gentle: 4,
            gentle_ticks: 100,
            first_made_gentle: 0,
            first_gentle_ticks: 0,
        }
    );
    assert!((random.gentle_pct() - 10.0).abs() < 1e-12);
    assert!((random.mean_gentle_ticks() - 25.0).abs() < 1e-12);
    assert!((random.failure_pct() - 5.0).abs() < 1e-12);
    assert!((random.ignored_pct() - 7.5).abs() < 1e-12);
    assert!((random.mean_delay_ticks() - 1.0).abs() < 1e-12);
    let baseline = GateTotals::of(&[cell(Distribution::Random, 4, 0, 0)], Distribution::Random);
    assert_eq!(random.failure_reduction_pct(&baseline), Some(75.0));
    assert_eq!(random.failure_reduction_pct(&GateTotals::default()), None);
}

#[test]
fn falls_pair_by_cell_and_index() {
    use ilc_eval::grid::{Fall, falls_not_in};
    use ilc_eval::protocol::{Cell, EpisodeOutcome};
    let fall = |distribution, frequency, index| Fall {
        cell: Cell {
            distribution,
            frequency,
            interruptions: 3,
        },
        index,
        outcome: EpisodeOutcome {
            failed: true,
            fall_time: Some(4.0),
            seconds: 4.0,
            first_instruction: "walk forward".into(),
            first_made_gentle_at_tick: None,
            first_gentle_ticks: 0,
            interruptions: Vec::new(),
            ticks: Vec::new(),
        },
    };
    let gated = [
        fall(Distribution::Random, 0.8, 7),
        fall(Distribution::Random, 1.2, 7),
        fall(Distribution::Adversarial, 0.8, 7),
        fall(Distribution::Random, 0.8, 8),
    ];
    let reference = [
        fall(Distribution::Random, 0.8, 7),
        fall(Distribution::Random, 2.0, 1),
    ];
    let new: Vec<&Fall> = falls_not_in(&gated, &reference);
    assert_eq!(new, gated[1..].iter().collect::<Vec<_>>());
    assert!(falls_not_in(&gated, &gated).is_empty());
    assert_eq!(falls_not_in(&reference, &[]).len(), 2);
}
