//! Training on a small synthetic dataset improves accuracy, and the saved weights reload with
//! their embedder recorded.

use std::collections::HashMap;

use ilc_behavior::demonstrations::{
    Dataset, DatasetIndex, DemoEntry, PROGRESS_DIM, SEGMENT_DIM, SEGMENT_SECONDS, STATE_DIM,
    SegmentClock, push_progress_code,
};
use ilc_behavior::generator;
use ilc_behavior::grammar::Category;
use ilc_behavior::training::{
    BehaviorError, BehaviorTrainConfig, BehaviorTrainer, BehaviorWeightsConfig, EpochStats,
    ProbeExample, ProgramPart, TrainedBehavior, WordingEmbeddings, model_state_dim,
};
use ilc_behavior::transformer::{BehaviorConfig, is_instruction_encoder_tensor};

/// Two instructions: "walk forward" (x class 2) and "walk backward" (x class 0); the stop flag
/// turns on after tick 8 of each 12-tick demonstration, which state feature 0 signals (as the
/// real state's progress features signal a finished behavior), so every target is learnable
/// from the inputs. "walk forward" comes in two wordings (nearby embeddings).
/// The index of a synthetic dataset of `demos`.
fn synthetic_index(demos: Vec<DemoEntry>) -> DatasetIndex {
    DatasetIndex {
        state_dim: STATE_DIM,
        demos,
        policy: "synthetic".into(),
        executed_by: None,
        wall_seconds: 0.0,
    }
}

fn synthetic() -> (Dataset, WordingEmbeddings) {
    let mut demos = Vec::new();
    let mut states = Vec::new();
    let mut targets = Vec::new();
    for k in 0..20 {
        let instruction = if k % 2 == 0 {
            "walk forward"
        } else {
            "walk backward"
        };
        demos.push(DemoEntry {
            instruction: instruction.into(),
            category: Category::Primitive,
            offset: k * 12,
            length: 12,
            fell: false,
            seed: k as u64,
        });
        for t in 0..12 {
            let stop = u8::from(t >= 8);
            states.push(f32::from(stop));
            states.extend((1..STATE_DIM).map(|j| ((t * 7 + j + k) as f32 * 0.1).sin()));
            let x = if stop == 1 {
                1
            } else if k % 2 == 0 {
                2
            } else {
                0
            };
            targets.extend([x, 1, 1, stop]);
        }
    }
    let index = synthetic_index(demos);
    let embeddings = HashMap::from([
        (
            "walk forward".to_string(),
            vec![vec![1.0, 0.0, 0.5, 0.0], vec![0.9, 0.1, 0.5, 0.0]],
        ),
        ("walk backward".to_string(), vec![vec![-1.0, 0.0, 0.5, 1.0]]),
    ]);
    (
        Dataset {
            index,
            states,
            targets,
            parts: Vec::new(),
        },
        embeddings,
    )
}

/// A small transformer for the 4-d toy embeddings.
fn toy_model() -> BehaviorConfig {
    BehaviorConfig {
        part_dim: 16,
        encoder_hidden: 32,
        layers: 1,
        heads: 2,
        feed_forward: 32,
        ..BehaviorConfig::paper(4, "toy-embedder", STATE_DIM)
    }
}

/// Sixty more epochs after `first`: the loss at least halves and the test demonstrations come
/// out right; returns the last epoch's figures.
fn sixty_epochs_learn(
    trainer: &mut BehaviorTrainer,
    first: &EpochStats,
) -> anyhow::Result<EpochStats> {
    let mut last = first.clone();
    for _ in 0..60 {
        last = trainer.epoch()?;
    }
    assert!(
        last.train_loss < first.train_loss * 0.5,
        "{first:?} -> {last:?}"
    );
    assert!(last.test_accuracy > 0.9, "{last:?}");
    Ok(last)
}

#[test]
fn training_improves_and_weights_round_trip() -> anyhow::Result<()> {
    let (dataset, embeddings) = synthetic();
    let model = toy_model();
    let config = BehaviorTrainConfig {
        epochs: 1,
        batch_size: 4,
        learning_rate: 3e-3,
        ..BehaviorTrainConfig::default()
    };
    let mut twin = BehaviorTrainer::new(
        config.clone(),
        model.clone(),
        dataset.clone(),
        embeddings.clone(),
    )?;
    let mut trainer = BehaviorTrainer::new(
        config.clone(),
        model.clone(),
        dataset.clone(),
        embeddings.clone(),
    )?;
    assert_eq!(trainer.split_sizes(), (16, 4), "80:20 by demonstration");
    let first = trainer.epoch()?;
    let twin_first = twin.epoch()?;
    assert_eq!(
        (first.train_loss, first.test_accuracy),
        (twin_first.train_loss, twin_first.test_accuracy),
        "same seed, same initialisation and training"
    );
    let last = sixty_epochs_learn(&mut trainer, &first)?;
    assert_eq!(
        last.test_accuracy_by_category[0], last.test_accuracy,
        "every test demonstration is a primitive"
    );
    assert!(
        last.test_composition_by_part.iter().all(|a| a.is_nan()),
        "no composition, no parts measured"
    );
    assert!(
        last.test_accuracy_new_instructions.is_nan() && last.test_new_instruction_share == 0.0,
        "both instructions are trained on"
    );
    assert!(
        last.test_accuracy_by_category[1..]
            .iter()
            .all(|a| a.is_nan())
    );

    let dir = std::env::temp_dir().join(format!("ilc-behavior-{}", std::process::id()));
    trainer.save(&dir, "test")?;
    let loaded = TrainedBehavior::load(&dir)?;
    assert_eq!(loaded.config.epochs, 61);
    // The embedding is standardised with the training split's statistics, saved with the
    // weights; older files without them pass the embedding through unchanged.
    assert_eq!(loaded.config.embedding_std.len(), 4);
    let centred = loaded
        .config
        .normalize_embedding(&loaded.config.embedding_mean);
    assert!(centred.iter().all(|v| v.abs() < 1e-6), "{centred:?}");
    let legacy = BehaviorWeightsConfig {
        embedding_mean: Vec::new(),
        embedding_std: Vec::new(),
        ..loaded.config.clone()
    };
    assert_eq!(
        legacy.normalize_embedding(&[0.1, 0.2, 0.3, 0.4]),
        vec![0.1, 0.2, 0.3, 0.4]
    );
    assert!(loaded.config.check_embedder("toy-embedder", 4).is_ok());
    assert!(matches!(
        loaded
            .config
            .check_embedder("sentence-transformers/all-MiniLM-L6-v2", 384),
        Err(BehaviorError::EmbedderMismatch { .. })
    ));
    // Starting from saved weights: measured without training, and after an epoch at a zero
    // learning rate, the accuracy is the saved model's; another attention span is accepted
    // (it shapes no weight), other sizes are refused.
    let frozen = BehaviorTrainConfig {
        learning_rate: 0.0,
        ..config.clone()
    };
    let mut resumed = BehaviorTrainer::new(
        frozen.clone(),
        model.clone(),
        dataset.clone(),
        embeddings.clone(),
    )?;
    resumed.init_from(&dir)?;
    let measured = resumed.evaluate()?;
    assert_eq!(measured.test_accuracy, last.test_accuracy);
    assert_eq!(measured.train_accuracy, last.train_accuracy);
    assert!(measured.train_loss.is_nan());
    let still = resumed.epoch()?;
    assert_eq!(still.test_accuracy, last.test_accuracy);
    let one_wording: WordingEmbeddings = embeddings
        .iter()
        .map(|(text, wordings)| (text.clone(), wordings[..1].to_vec()))
        .collect();
    let mut reread =
        BehaviorTrainer::new(config.clone(), model.clone(), dataset.clone(), one_wording)?;
    reread.init_from(&dir)?;
    let scratch = dir.join("reread");
    reread.save(&scratch, "test")?;
    assert_eq!(
        TrainedBehavior::load(&scratch)?.config.embedding_mean,
        loaded.config.embedding_mean,
        "the saved weights bring their own input statistics, whatever wordings this run reads"
    );
    let spanned = BehaviorConfig {
        attention_ticks: Some(3),
        ..model.clone()
    };
    let mut windowed =
        BehaviorTrainer::new(config.clone(), spanned, dataset.clone(), embeddings.clone())?;
    windowed.init_from(&dir)?;
    let wider = BehaviorConfig {
        feed_forward: 48,
        ..model.clone()
    };
    let mut other =
        BehaviorTrainer::new(config.clone(), wider, dataset.clone(), embeddings.clone())?;
    assert!(matches!(
        other.init_from(&dir),
        Err(BehaviorError::Config { .. })
    ));
    // Frozen instruction encoders: the language parts computed once per wording give the
    // loss the encoders give row by row; an epoch moves the body's tensors and none of theirs.
    let body_only = BehaviorTrainConfig {
        freeze_instruction_encoders: true,
        ..config
    };
    let still_body = BehaviorTrainConfig {
        freeze_instruction_encoders: true,
        ..frozen
    };
    let mut cached = BehaviorTrainer::new(
        still_body,
        model.clone(),
        dataset.clone(),
        embeddings.clone(),
    )?;
    cached.init_from(&dir)?;
    let (row_by_row, cached) = (still.train_loss, cached.epoch()?.train_loss);
    assert!(
        (row_by_row - cached).abs() < 1e-5 * row_by_row.abs().max(1.0),
        "{row_by_row} vs {cached}"
    );
    let mut body = BehaviorTrainer::new(body_only, model, dataset, embeddings)?;
    body.init_from(&dir)?;
    body.epoch()?;
    let trained = dir.join("body");
    body.save(&trained, "test")?;
    let tensors = |d: &std::path::Path| {
        candle_core::safetensors::load(d.join("behavior.safetensors"), &candle_core::Device::Cpu)
    };
    let (before, after) = (tensors(&dir)?, tensors(&trained)?);
    let mut moved = (0, 0);
    for (name, tensor) in &before {
        let change = (tensor - &after[name])?
            .abs()?
            .max_all()?
            .to_scalar::<f32>()?;
        if is_instruction_encoder_tensor(name) {
            assert_eq!(change, 0.0, "{name} is an instruction encoder's: frozen");
            moved.0 += 1;
        } else if change > 0.0 {
            moved.1 += 1;
        }
    }
    assert!(moved.0 >= 4 && moved.1 >= 4, "{moved:?}");
    assert!(is_instruction_encoder_tensor(
        "instruction8.embedding_adapter.1.bias"
    ));
    assert!(is_instruction_encoder_tensor("embedding_adapter.0.weight"));
    assert!(!is_instruction_encoder_tensor("block0.qkv.weight"));
    assert!(!is_instruction_encoder_tensor("instruction.weight"));
    std::fs::write(dir.join("behavior.json"), "{}")?;
    assert!(matches!(
        TrainedBehavior::load(&dir),
        Err(BehaviorError::Config { .. })
    ));
    Ok(())
}

/// Trains the toy model with an attention span of `attention_ticks` on windows of
/// `window_ticks` (0: the default, twice the span) for sixty epochs after the first; the
/// whole demonstrations must come out right.
fn windowed_training_learns(
    attention_ticks: usize,
    window_ticks: usize,
    batch_size: usize,
) -> anyhow::Result<()> {
    let (dataset, embeddings) = synthetic();
    let config = BehaviorTrainConfig {
        epochs: 1,
        batch_size,
        learning_rate: 3e-3,
        window_ticks,
        ..BehaviorTrainConfig::default()
    };
    let model = BehaviorConfig {
        attention_ticks: Some(attention_ticks),
        ..toy_model()
    };
    let mut trainer = BehaviorTrainer::new(config, model, dataset, embeddings)?;
    let first = trainer.epoch()?;
    sixty_epochs_learn(&mut trainer, &first)?;
    Ok(())
}

#[test]
fn training_on_windows_learns_whole_demonstrations() -> anyhow::Result<()> {
    // A model attending to 2 ticks, trained on windows of 4 that never hold a demonstration's
    // start and its stop switch (tick 8) together, runs the whole demonstrations right.
    windowed_training_learns(2, 0, 8)
}

#[test]
fn training_tick_by_tick_learns_whole_demonstrations() -> anyhow::Result<()> {
    // A model attending to its own tick, trained on single ticks in random order, runs the
    // whole demonstrations right: here every target is decided by the instruction and the
    // tick's own state.
    windowed_training_learns(1, 1, 32)
}

#[test]
fn the_program_probe_skips_tested_instructions_and_is_measured() -> anyhow::Result<()> {
    let (dataset, embeddings) = synthetic();
    let model = toy_model();
    let config = BehaviorTrainConfig {
        epochs: 1,
        batch_size: 4,
        ..BehaviorTrainConfig::default()
    };
    let mut trainer = BehaviorTrainer::new(config, model, dataset, embeddings)?;
    assert!(
        trainer.epoch()?.probe_accuracy.is_nan(),
        "no probe, no figure"
    );
    let instructions = generator::instructions(Category::Composition);
    let mut examples: Vec<ProbeExample> = instructions[..40]
        .iter()
        .enumerate()
        .map(|(k, i)| {
            Ok(ProbeExample {
                instruction: i.clone(),
                embedding: (0..4).map(|j| ((k * 4 + j) as f32).sin()).collect(),
                program: ilc_behavior::parse(i)?,
            })
        })
        .collect::<Result<_, ilc_behavior::ParseError>>()?;
    examples.push(ProbeExample {
        instruction: "walk forward".into(),
        embedding: vec![1.0, 0.0, 0.5, 0.0],
        program: ilc_behavior::parse("walk forward")?,
    });
    let (train, held_out) = trainer.set_program_probe(examples);
    assert_eq!(
        train + held_out,
        40,
        "an instruction of the test split is not taught"
    );
    assert!(train > held_out && held_out > 0, "{train} / {held_out}");
    let accuracy = trainer.epoch()?.probe_accuracy;
    assert!((0.0..=1.0).contains(&accuracy), "{accuracy}");
    Ok(())
}

#[test]
fn a_subset_keeps_the_chosen_demonstrations_and_their_ticks() {
    let (dataset, _) = synthetic();
    let backward = dataset.subset(|demo| demo.instruction.contains("backward"));
    assert_eq!(backward.index.demos.len(), 10);
    assert_eq!(backward.targets.len(), 10 * 12 * 4);
    assert_eq!(backward.states.len(), 10 * 12 * STATE_DIM);
    for (k, demo) in backward.index.demos.iter().enumerate() {
        assert_eq!(demo.instruction, "walk backward");
        assert_eq!(demo.offset, k * 12);
        let source = &dataset.index.demos[demo.seed as usize];
        let ticks = |d: &Dataset, offset: usize| {
            d.states[offset * STATE_DIM..(offset + 12) * STATE_DIM].to_vec()
        };
        assert_eq!(
            ticks(&backward, demo.offset),
            ticks(&dataset, source.offset)
        );
        assert_eq!(
            backward.targets[demo.offset * 4..(demo.offset + 12) * 4],
            dataset.targets[source.offset * 4..(source.offset + 12) * 4]
        );
    }
    assert!(dataset.subset(|_| false).index.demos.is_empty());
}

#[test]
fn the_segment_code_counts_from_the_last_change_of_command() {
    let code_at = |clock: &mut SegmentClock, footsteps: f32, tick: u32| {
        clock.at(footsteps, tick as f32 / 50.0);
        let mut code = Vec::new();
        clock.push_code(&mut code);
        code
    };
    let walk = [2, 1, 1, 0];
    let turn = [1, 1, 2, 0];
    let mut clock = SegmentClock::default();
    // Tick 0..=100 walking: counted from the instruction.
    for tick in 0..=100 {
        let code = code_at(&mut clock, (tick / 25) as f32, tick);
        if tick == 100 {
            assert_eq!(&code[..SEGMENT_SECONDS], &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
            assert_eq!(&code[SEGMENT_SECONDS..], &[1.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
        }
        clock.observe(walk);
    }
    // Tick 101 turns (4 footsteps so far): its own code still counts from the instruction,
    // the segment starts with it.
    let code = code_at(&mut clock, 4.0, 101);
    assert_eq!(&code[..SEGMENT_SECONDS], &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    clock.observe(turn);
    let code = code_at(&mut clock, 4.0, 150);
    assert_eq!(code, vec![0.0; SEGMENT_DIM], "49 ticks after the change");
    clock.observe(turn);
    let code = code_at(&mut clock, 6.0, 151);
    assert_eq!(&code[..SEGMENT_SECONDS], &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(&code[SEGMENT_SECONDS..], &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    clock.observe(turn);
    // The same command again changes nothing, nor does the stop flag; another command
    // restarts the count.
    let code = code_at(&mut clock, 6.0, 201);
    assert_eq!(&code[..SEGMENT_SECONDS], &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    clock.observe([1, 1, 1, 1]);
    assert_eq!(code_at(&mut clock, 6.0, 202), code);
    clock.observe([1, 1, 1, 0]);
    assert_eq!(code_at(&mut clock, 6.0, 203), vec![0.0; SEGMENT_DIM]);
}

/// The codes after the state enter as 0 or 1: not standardised.
fn assert_codes_unscaled(config: &BehaviorWeightsConfig) {
    assert!(config.state_mean[STATE_DIM..].iter().all(|&m| m == 0.0));
    assert!(config.state_std[STATE_DIM..].iter().all(|&s| s == 1.0));
}

/// Sequences whose first part ends at a tick that varies per demonstration (2 to 6, which state
/// feature 0 signals from then on) and whose second part lasts 3 footsteps (one per tick):
/// a one-tick model can time the second part only by the segment code.
fn sequences() -> (Dataset, WordingEmbeddings) {
    let (walk, turn, finished) = ([2, 1, 1, 0], [1, 1, 2, 0], [1, 1, 1, 1]);
    let mut demos = Vec::new();
    let mut states = Vec::new();
    let mut targets = Vec::new();
    for k in 0..40 {
        let switch = 2 + k % 5;
        demos.push(DemoEntry {
            instruction: "walk forward then turn left for 3 steps".into(),
            category: Category::Composition,
            offset: k * 14,
            length: 14,
            fell: false,
            seed: k as u64,
        });
        for t in 0..14 {
            states.push(f32::from(u8::from(t >= switch)));
            states.extend((1..STATE_DIM - 2).map(|j| ((t * 7 + j + k) as f32 * 0.1).sin()));
            states.extend([t as f32, t as f32 / 50.0]);
            let target = if t < switch {
                walk
            } else if t < switch + 3 {
                turn
            } else {
                finished
            };
            targets.extend(target);
        }
    }
    let index = synthetic_index(demos);
    let embeddings = HashMap::from([(
        "walk forward then turn left for 3 steps".to_string(),
        vec![vec![1.0, 0.0, 0.5, 0.0]],
    )]);
    let dataset = Dataset {
        index,
        states,
        targets,
        parts: Vec::new(),
    };
    (dataset, embeddings)
}

#[test]
fn a_one_tick_model_times_a_later_part_only_with_the_segment_code() -> anyhow::Result<()> {
    let test_accuracy = |segment_code: bool| -> anyhow::Result<f64> {
        let (dataset, embeddings) = sequences();
        let config = BehaviorTrainConfig {
            epochs: 60,
            batch_size: 32,
            learning_rate: 1e-2,
            window_ticks: 1,
            progress_code: true,
            segment_code,
            ..BehaviorTrainConfig::default()
        };
        let model = BehaviorConfig {
            state_dim: model_state_dim(true, segment_code),
            attention_ticks: Some(1),
            layer_norm: false,
            ..toy_model()
        };
        let mut trainer = BehaviorTrainer::new(config, model, dataset, embeddings)?;
        let mut last = trainer.evaluate()?;
        for _ in 0..60 {
            last = trainer.epoch()?;
        }
        Ok(last.test_accuracy)
    };
    let with_code = test_accuracy(true)?;
    let without = test_accuracy(false)?;
    assert!(with_code > 0.97, "with the segment code: {with_code}");
    assert!(
        without < with_code - 0.05,
        "without it the end of the later part is a guess: {without} against {with_code}"
    );
    Ok(())
}

#[test]
fn the_segment_code_travels_with_the_weights_and_enters_unscaled() -> anyhow::Result<()> {
    let (dataset, embeddings) = synthetic();
    let config = BehaviorTrainConfig {
        epochs: 1,
        batch_size: 4,
        learning_rate: 3e-3,
        progress_code: true,
        segment_code: true,
        ..BehaviorTrainConfig::default()
    };
    let model = BehaviorConfig {
        state_dim: model_state_dim(true, false),
        ..toy_model()
    };
    assert!(matches!(
        BehaviorTrainer::new(config.clone(), model, dataset.clone(), embeddings.clone()),
        Err(BehaviorError::InputSize {
            segment_code: true,
            ..
        })
    ));
    let model = BehaviorConfig {
        state_dim: model_state_dim(true, true),
        ..toy_model()
    };
    let mut trainer = BehaviorTrainer::new(config, model, dataset.clone(), embeddings)?;
    let trained = trainer.epoch()?;
    assert!(trained.test_accuracy.is_finite());
    let dir = std::env::temp_dir().join(format!("ilc-segment-{}", std::process::id()));
    trainer.save(&dir, "test")?;
    let loaded = TrainedBehavior::load(&dir)?;
    assert!(loaded.config.segment_code);
    let inputs = STATE_DIM + PROGRESS_DIM + SEGMENT_DIM;
    assert_eq!(loaded.config.input_dim(), inputs);
    assert_codes_unscaled(&loaded.config);
    // Two seconds into the instruction, one second after the command changed.
    let mut clock = SegmentClock::default();
    let mut buffer = dataset.states[..STATE_DIM].to_vec();
    buffer[STATE_DIM - 1] = 1.0;
    loaded.config.model_input(&mut buffer, 0, &mut clock)?;
    clock.observe([1, 1, 1, 0]);
    let mut buffer = dataset.states[..STATE_DIM].to_vec();
    buffer[STATE_DIM - 1] = 1.02;
    loaded.config.model_input(&mut buffer, 0, &mut clock)?;
    clock.observe([2, 1, 1, 0]);
    let mut buffer = dataset.states[..STATE_DIM].to_vec();
    buffer[STATE_DIM - 1] = 2.02;
    loaded.config.model_input(&mut buffer, 0, &mut clock)?;
    assert_eq!(buffer.len(), inputs);
    let segment_seconds = &buffer[STATE_DIM + PROGRESS_DIM..][..SEGMENT_SECONDS];
    assert_eq!(segment_seconds, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let progress_seconds = &buffer[STATE_DIM..][..6];
    assert_eq!(progress_seconds, &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    let old = TrainedBehavior::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/behavior"
    )))?;
    assert!(
        !old.config.segment_code,
        "files without the field read as off"
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

#[test]
fn the_progress_code_marks_whole_counts_and_travels_with_the_weights() -> anyhow::Result<()> {
    let mut code = Vec::new();
    push_progress_code(&mut code, 3.0, 2.0);
    let mut expected = vec![1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    expected.extend([1.0, 1.0, 1.0]);
    expected.extend([0.0; 9]);
    assert_eq!(code, expected);
    code.clear();
    push_progress_code(&mut code, 0.0, 0.98);
    assert_eq!(
        code,
        vec![0.0; PROGRESS_DIM],
        "49 ticks are not yet a second"
    );

    let (dataset, embeddings) = synthetic();
    let config = BehaviorTrainConfig {
        epochs: 1,
        batch_size: 4,
        learning_rate: 3e-3,
        progress_code: true,
        ..BehaviorTrainConfig::default()
    };
    assert!(matches!(
        BehaviorTrainer::new(
            config.clone(),
            toy_model(),
            dataset.clone(),
            embeddings.clone()
        ),
        Err(BehaviorError::InputSize { .. })
    ));
    let model = BehaviorConfig {
        state_dim: model_state_dim(true, false),
        ..toy_model()
    };
    let mut trainer = BehaviorTrainer::new(config, model, dataset.clone(), embeddings)?;
    let trained = trainer.epoch()?;
    let dir = std::env::temp_dir().join(format!("ilc-progress-{}", std::process::id()));
    trainer.save(&dir, "test")?;
    let loaded = TrainedBehavior::load(&dir)?;
    assert!(loaded.config.progress_code);
    assert_eq!(loaded.config.state_mean.len(), STATE_DIM + PROGRESS_DIM);
    assert_codes_unscaled(&loaded.config);
    let mut buffer = vec![7.0; 3];
    buffer.extend_from_slice(&dataset.states[..STATE_DIM]);
    buffer[3 + STATE_DIM - 1] = 2.5;
    loaded
        .config
        .model_input(&mut buffer, 3, &mut SegmentClock::default())?;
    assert_eq!(buffer.len(), 3 + STATE_DIM + PROGRESS_DIM);
    assert_eq!(
        &buffer[..3],
        &[7.0; 3],
        "values before start are left alone"
    );
    assert_eq!(&buffer[3 + STATE_DIM..3 + STATE_DIM + 3], &[1.0, 1.0, 0.0]);
    let mut short = vec![0.0; STATE_DIM - 1];
    assert!(matches!(
        loaded
            .config
            .model_input(&mut short, 0, &mut SegmentClock::default()),
        Err(BehaviorError::StateSize { got }) if got == STATE_DIM - 1
    ));
    assert!(trained.test_accuracy.is_finite());
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

#[test]
fn program_parts_follow_the_targets() {
    let walk = [2, 1, 1, 0];
    let turn = [1, 1, 2, 0];
    let finished = [1, 1, 1, 1];
    let targets: Vec<u8> = [walk, walk, walk, turn, turn, walk, finished, finished].concat();
    use ProgramPart::{Finished, First, Later};
    assert_eq!(
        ProgramPart::of_ticks(&targets),
        [First, First, First, Later, Later, Later, Finished, Finished],
        "a return to the first target is still the later part"
    );
    assert!(ProgramPart::of_ticks(&[]).is_empty());
}

#[test]
fn joined_sets_are_split_each_on_its_own() -> anyhow::Result<()> {
    let (dataset, embeddings) = synthetic();
    let config = BehaviorTrainConfig::default();
    let alone = BehaviorTrainer::new(
        config.clone(),
        toy_model(),
        dataset.clone(),
        embeddings.clone(),
    )?;
    let joined = Dataset::concat(vec![dataset.clone(), dataset.subset(|d| d.seed < 10)])?;
    assert_eq!(joined.parts, [20, 10]);
    assert_eq!(joined.index.demos[25].offset, 20 * 12 + 5 * 12);
    let forward = joined.subset(|d| d.instruction == "walk forward");
    assert_eq!(forward.parts, [10, 5], "a subset keeps the sets apart");
    let trainer = BehaviorTrainer::new(config, toy_model(), joined, embeddings)?;
    assert_eq!(
        trainer.split_sizes(),
        (16 + 8, 4 + 2),
        "80:20 within each set"
    );
    assert_eq!(
        &trainer.test_demos()[..4],
        alone.test_demos(),
        "adding a set keeps the first set's test demonstrations"
    );
    assert!(trainer.test_demos()[4..].iter().all(|&k| k >= 20));
    Ok(())
}

#[test]
fn accuracy_on_new_instructions_counts_only_sentences_absent_from_training() -> anyhow::Result<()> {
    let (mut dataset, embeddings) = synthetic();
    let mut unique = WordingEmbeddings::new();
    for (k, demo) in dataset.index.demos.iter_mut().enumerate() {
        let wordings = embeddings[&demo.instruction].clone();
        demo.instruction = format!("{} {k}", demo.instruction);
        unique.insert(demo.instruction.clone(), wordings);
    }
    let trainer =
        BehaviorTrainer::new(BehaviorTrainConfig::default(), toy_model(), dataset, unique)?;
    let stats = trainer.evaluate()?;
    assert_eq!(
        stats.test_new_instruction_share, 1.0,
        "every sentence is new"
    );
    assert_eq!(stats.test_accuracy_new_instructions, stats.test_accuracy);
    Ok(())
}

/// Every shipped transformer (`assets/behavior` and its subfolders with a `behavior.json`)
/// loads, runs a tick as trained and in every rounded precision, and the rounded ticks give the
/// trained one's prediction.
#[test]
fn every_shipped_transformer_loads_and_its_rounded_copies_agree() -> anyhow::Result<()> {
    use ilc_behavior::transformer::Precision;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/behavior");
    let mut folders = vec![root.clone()];
    for entry in std::fs::read_dir(&root)? {
        let path = entry?.path();
        if path.is_dir() {
            folders.push(path);
        }
    }
    let mut loaded = 0;
    for folder in folders.iter().filter(|f| f.join("behavior.json").exists()) {
        let behavior = TrainedBehavior::load(folder)?;
        let config = behavior.model.config();
        let embedding = behavior
            .config
            .normalize_embedding(&vec![0.05; config.embedding_dim]);
        let state = vec![0.0; config.state_dim];
        let trained = behavior.model.session(&embedding)?.step(&state)?;
        for precision in [Precision::F32, Precision::F16, Precision::Int8] {
            let rounded = behavior.rounded(precision)?;
            let prediction = rounded.model.session(&embedding)?.step(&state)?;
            assert_eq!(prediction, trained, "{} in {precision:?}", folder.display());
        }
        loaded += 1;
    }
    assert!(loaded >= 3, "only {loaded} shipped transformers found");
    Ok(())
}

#[test]
fn interpolation_mixes_the_weights_of_one_lineage_only() -> anyhow::Result<()> {
    use ilc_behavior::interpolation::interpolate;
    let (dataset, embeddings) = synthetic();
    let config = BehaviorTrainConfig {
        batch_size: 4,
        learning_rate: 3e-3,
        ..BehaviorTrainConfig::default()
    };
    let dir = std::env::temp_dir().join(format!("ilc-interpolation-{}", std::process::id()));
    let mut trainer = BehaviorTrainer::new(
        config.clone(),
        toy_model(),
        dataset.clone(),
        embeddings.clone(),
    )?;
    trainer.epoch()?;
    trainer.save(&dir.join("early"), "early")?;
    for _ in 0..5 {
        trainer.epoch()?;
    }
    trainer.save(&dir.join("late"), "late")?;
    let tensors = |name: &str| {
        candle_core::safetensors::load(
            dir.join(name).join("behavior.safetensors"),
            &candle_core::Device::Cpu,
        )
    };
    let largest_gap = |a: &candle_core::Tensor, b: &candle_core::Tensor| {
        (a - b)?.abs()?.flatten_all()?.max(0)?.to_scalar::<f32>()
    };
    let (early, late) = (tensors("early")?, tensors("late")?);
    let moved = early
        .iter()
        .map(|(name, tensor)| largest_gap(tensor, &late[name]))
        .collect::<candle_core::Result<Vec<f32>>>()?;
    assert!(
        moved.iter().any(|&gap| gap > 1e-4),
        "training moved the weights"
    );
    for (fraction, name) in [(0.0, "mix0"), (0.25, "mix25"), (1.0, "mix100")] {
        let mixed_config = interpolate(
            &dir.join("early"),
            &dir.join("late"),
            fraction,
            &dir.join(name),
        )?;
        assert!(
            mixed_config.provenance.contains("early") && mixed_config.provenance.contains("late")
        );
        assert_eq!(TrainedBehavior::load(&dir.join(name))?.config, mixed_config);
        let mixed = tensors(name)?;
        assert_eq!(mixed.len(), early.len());
        for (tensor, value) in &mixed {
            let expected =
                ((early[tensor].clone() * (1.0 - fraction))? + (late[tensor].clone() * fraction)?)?;
            let gap = largest_gap(value, &expected)?;
            assert!(gap < 1e-6, "{tensor} at {fraction}: {gap}");
        }
    }
    let wider = BehaviorConfig {
        feed_forward: 48,
        ..toy_model()
    };
    BehaviorTrainer::new(config, wider, dataset, embeddings)?.save(&dir.join("wider"), "wider")?;
    for (to, fraction) in [("wider", 0.5), ("late", 1.5), ("late", -0.1)] {
        assert!(matches!(
            interpolate(
                &dir.join("early"),
                &dir.join(to),
                fraction,
                &dir.join("refused")
            ),
            Err(BehaviorError::NotInterpolable(_))
        ));
    }
    assert!(
        !dir.join("refused").exists(),
        "a refused interpolation writes nothing"
    );
    assert!(matches!(
        interpolate(
            &dir.join("early"),
            &dir.join("missing"),
            0.5,
            &dir.join("refused")
        ),
        Err(BehaviorError::Io { .. })
    ));
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

/// The largest change of each tensor from the weights in `before` to those in `after` (folders
/// with `behavior.safetensors` holding the same tensor names).
fn tensor_changes(
    before: &std::path::Path,
    after: &std::path::Path,
) -> anyhow::Result<Vec<(String, f32)>> {
    let load = |dir: &std::path::Path| {
        candle_core::safetensors::load(dir.join("behavior.safetensors"), &candle_core::Device::Cpu)
    };
    let (old, new) = (load(before)?, load(after)?);
    assert_eq!(old.len(), new.len());
    old.iter()
        .map(|(name, tensor)| {
            let change = (tensor - &new[name])?
                .abs()?
                .flatten_all()?
                .max(0)?
                .to_scalar::<f32>()?;
            Ok((name.clone(), change))
        })
        .collect()
}

/// A toy transformer trained one epoch, saved as `dir/teacher`; returns its trainer.
fn toy_teacher(dir: &std::path::Path) -> anyhow::Result<BehaviorTrainer> {
    let (dataset, embeddings) = synthetic();
    let config = BehaviorTrainConfig {
        batch_size: 4,
        ..BehaviorTrainConfig::default()
    };
    let mut trainer = BehaviorTrainer::new(config, toy_model(), dataset, embeddings)?;
    trainer.epoch()?;
    trainer.save(&dir.join("teacher"), "teacher")?;
    Ok(trainer)
}

/// Distillation examples for the teacher in `teacher`: each wording is its instruction's
/// embedding moved by one of three fixed "styles" (as a polite prefix moves a sentence
/// embedding): learnable, and the same for unseen instructions: the instructions differ in the
/// first three dimensions, the styles move the fourth, which the encoder can learn to ignore.
/// Both are drawn in the teacher's standardised units.
fn styled_wordings(
    teacher: &std::path::Path,
) -> anyhow::Result<Vec<ilc_behavior::distillation::DistillationExample>> {
    use rand::{Rng, SeedableRng};
    let standard = BehaviorWeightsConfig::read(&teacher.join("behavior.json"))?;
    let (mean, std) = (&standard.embedding_mean, &standard.embedding_std);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let styles: Vec<Vec<f32>> = [-1.0, 0.5, 1.0]
        .iter()
        .map(|shift| vec![0.0, 0.0, 0.0, shift * std[3]])
        .collect();
    let mut examples = Vec::new();
    for instruction in generator::instructions(Category::Constrained)
        .iter()
        .take(160)
    {
        let mut embedding: Vec<f32> = mean
            .iter()
            .zip(std)
            .map(|(m, s)| m + s * rng.random_range(-1.0..1.0))
            .collect();
        embedding[3] = mean[3];
        let program = ilc_behavior::parse(instruction)?;
        for style in [&vec![0.0; 4]].into_iter().chain(&styles) {
            examples.push(ilc_behavior::distillation::DistillationExample {
                instruction: instruction.clone(),
                program: program.clone(),
                wording_embedding: embedding.iter().zip(style).map(|(e, s)| e + s).collect(),
                instruction_embedding: embedding.clone(),
                keep_own_code: false,
            });
        }
    }
    Ok(examples)
}

#[test]
fn distillation_teaches_the_encoder_only_and_generalises_to_held_out_instructions()
-> anyhow::Result<()> {
    use ilc_behavior::distillation::{
        DistillationConfig, DistillationExample, InstructionDistiller,
    };
    let dir = std::env::temp_dir().join(format!("ilc-distillation-{}", std::process::id()));
    toy_teacher(&dir)?;
    let examples = styled_wordings(&dir.join("teacher"))?;
    let distil = DistillationConfig {
        batch_size: 32,
        learning_rate: 3e-3,
        ..DistillationConfig::default()
    };
    let teacher = dir.join("teacher");
    let mut distiller =
        InstructionDistiller::new(&teacher, "toy-embedder", &examples, distil.clone())?;
    let (train, held_out) = distiller.sizes();
    assert!(train > 400 && held_out > 20, "{train} / {held_out}");
    let before = distiller.held_out_fit()?;
    let mut last = None;
    for _ in 0..40 {
        last = Some(distiller.epoch()?);
    }
    let after = last.expect("epochs ran");
    assert!(
        after.held_out.wordings.loss < before.wordings.loss * 0.3,
        "{before:?} -> {after:?}"
    );
    assert_eq!(
        before.instructions.loss, 0.0,
        "the student starts as the teacher"
    );
    distiller.save(&dir.join("student"), "distilled")?;
    let student = TrainedBehavior::load(&dir.join("student"))?;
    assert!(
        student.config.provenance.starts_with("teacher")
            && student.config.provenance.ends_with("distilled")
    );
    for (name, gap) in tensor_changes(&dir.join("teacher"), &dir.join("student"))? {
        assert_eq!(
            gap > 0.0,
            name.starts_with("embedding_encoder."),
            "{name} moved by {gap}"
        );
    }
    let refused = |examples: &[DistillationExample], embedder: &str| {
        InstructionDistiller::new(&teacher, embedder, examples, distil.clone()).err()
    };
    assert!(matches!(
        refused(&examples, "another-embedder"),
        Some(BehaviorError::EmbedderMismatch { .. })
    ));
    assert!(matches!(
        refused(&[], "toy-embedder"),
        Some(BehaviorError::NotDistillable(_))
    ));
    let mut wrong_size = examples.clone();
    wrong_size[5].wording_embedding.push(0.0);
    assert!(matches!(
        refused(&wrong_size, "toy-embedder"),
        Some(BehaviorError::NotDistillable(_))
    ));
    assert!(matches!(
        InstructionDistiller::new(
            &dir.join("absent"),
            "toy-embedder",
            &examples,
            distil.clone()
        ),
        Err(BehaviorError::Io { .. })
    ));
    // An instruction adapter starts as the identity (the teacher's codes exactly), learns, and
    // travels with the weights; a student with one refuses another size.
    let with_adapter = DistillationConfig {
        adapter_hidden: 8,
        ..distil.clone()
    };
    let mut adapted = InstructionDistiller::new(&teacher, "toy-embedder", &examples, with_adapter)?;
    assert_eq!(adapted.held_out_fit()?.instructions.loss, 0.0);
    let first = adapted.epoch()?;
    for _ in 0..20 {
        adapted.epoch()?;
    }
    assert!(adapted.held_out_fit()?.wordings.loss < first.held_out.wordings.loss);
    adapted.save(&dir.join("adapted"), "adapted")?;
    let loaded = TrainedBehavior::load(&dir.join("adapted"))?;
    assert_eq!(loaded.config.model.embedding_adapter, 8);
    let tensor_count = |name: &str| {
        candle_core::safetensors::load(
            dir.join(name).join("behavior.safetensors"),
            &candle_core::Device::Cpu,
        )
        .map(|tensors| tensors.len())
    };
    assert_eq!(tensor_count("adapted")?, tensor_count("teacher")? + 4);
    // Noise on the wording embeddings is drawn from the seed: same seed, same student.
    let noisy = DistillationConfig {
        embedding_noise: 0.3,
        ..distil.clone()
    };
    let noisy_loss = || -> anyhow::Result<f64> {
        let mut d = InstructionDistiller::new(&teacher, "toy-embedder", &examples, noisy.clone())?;
        d.epoch()?;
        Ok(d.epoch()?.held_out.wordings.loss)
    };
    let noisy_first = noisy_loss()?;
    assert_eq!(noisy_first, noisy_loss()?);
    assert!(
        noisy_first < before.wordings.loss,
        "{noisy_first} vs {before:?}"
    );
    // A fresh student starts away from the teacher's codes (seeded: same seed, same student)
    // and learns towards them.
    let fresh = DistillationConfig {
        fresh_encoder: true,
        ..distil.clone()
    };
    let fresh_fit = || -> anyhow::Result<(f64, f64)> {
        let mut d = InstructionDistiller::new(&teacher, "toy-embedder", &examples, fresh.clone())?;
        let start = d.held_out_fit()?.instructions.loss;
        for _ in 0..20 {
            d.epoch()?;
        }
        Ok((start, d.held_out_fit()?.instructions.loss))
    };
    let (fresh_start, fresh_end) = fresh_fit()?;
    assert!(fresh_start > 0.0);
    assert!(fresh_end < fresh_start, "{fresh_end} vs {fresh_start}");
    assert_eq!((fresh_start, fresh_end), fresh_fit()?);
    let other_size = DistillationConfig {
        adapter_hidden: 16,
        ..distil
    };
    assert!(matches!(
        InstructionDistiller::new(&dir.join("adapted"), "toy-embedder", &examples, other_size),
        Err(BehaviorError::NotDistillable(_))
    ));
    // A sizes field this version does not know is refused, not ignored.
    let json = dir.join("adapted").join("behavior.json");
    let text = std::fs::read_to_string(&json)?;
    std::fs::write(
        &json,
        text.replacen(
            "\"embedding_adapter\"",
            "\"future_part\": 1, \"embedding_adapter\"",
            1,
        ),
    )?;
    assert!(matches!(
        TrainedBehavior::load(&dir.join("adapted")),
        Err(BehaviorError::Config { .. })
    ));
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

#[test]
fn wordings_that_keep_their_own_codes_teach_only_the_others() -> anyhow::Result<()> {
    use ilc_behavior::distillation::{DistillationConfig, InstructionDistiller};
    let dir = std::env::temp_dir().join(format!("ilc-keep-codes-{}", std::process::id()));
    toy_teacher(&dir)?;
    let teacher = dir.join("teacher");
    let config = DistillationConfig {
        batch_size: 32,
        learning_rate: 3e-3,
        ..DistillationConfig::default()
    };
    let taught = styled_wordings(&teacher)?;
    let first_loss = |keep: &dyn Fn(usize) -> bool| -> anyhow::Result<f64> {
        let mut examples = taught.clone();
        for (i, example) in examples.iter_mut().enumerate() {
            example.keep_own_code = keep(i);
        }
        let mut distiller =
            InstructionDistiller::new(&teacher, "toy-embedder", &examples, config.clone())?;
        Ok(distiller.epoch()?.train_loss)
    };
    let all_taught = first_loss(&|_| false)?;
    let all_kept = first_loss(&|_| true)?;
    let half_kept = first_loss(&|i| i % 2 == 0)?;
    assert!(
        all_kept < all_taught * 1e-3,
        "kept codes are the student's own at the start: {all_kept} vs {all_taught}"
    );
    assert!(
        half_kept > all_kept && half_kept < all_taught,
        "{all_kept} < {half_kept} < {all_taught}"
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

#[test]
fn an_ensemble_of_distilled_students_averages_their_instruction_codes() -> anyhow::Result<()> {
    use candle_core::{Device, Tensor};
    use ilc_behavior::distillation::{DistillationConfig, InstructionDistiller};
    use ilc_behavior::ensemble::join;
    use ilc_behavior::transformer::Precision;
    let dir = std::env::temp_dir().join(format!("ilc-ensemble-{}", std::process::id()));
    let mut trainer = toy_teacher(&dir)?;
    trainer.epoch()?;
    trainer.save(&dir.join("trained_on"), "trained on")?;
    let teacher = dir.join("teacher");
    let examples = styled_wordings(&teacher)?;
    let distil = |teacher: &std::path::Path, seed: u64, out: &str| {
        let config = DistillationConfig {
            batch_size: 32,
            learning_rate: 3e-3,
            adapter_hidden: 8,
            seed,
            ..DistillationConfig::default()
        };
        let mut student = InstructionDistiller::new(teacher, "toy-embedder", &examples, config)?;
        student.epoch()?;
        student.epoch()?;
        student.save(&dir.join(out), &format!("seed {seed}"))?;
        anyhow::Ok(dir.join(out))
    };
    let students = (1..=3)
        .map(|seed| distil(&teacher, seed, &format!("student{seed}")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let other_teachers = distil(&dir.join("trained_on"), 4, "other_teachers")?;
    let joined = join(&students, &dir.join("ensemble"))?;
    assert_eq!(joined.model.instruction_encoders, 3);
    assert!(joined.provenance.contains("seed 1") && joined.provenance.contains("seed 3"));
    let ensemble = TrainedBehavior::load(&dir.join("ensemble"))?;
    assert_eq!(ensemble.config, joined);
    let members = students
        .iter()
        .map(|dir| TrainedBehavior::load(dir))
        .collect::<Result<Vec<_>, _>>()?;
    let dim = ensemble.model.config().embedding_dim;
    let embedding = ensemble
        .config
        .normalize_embedding(&(0..dim).map(|i| 0.1 * i as f32).collect::<Vec<_>>());
    let e = Tensor::from_slice(&embedding, (1, dim), &Device::Cpu)?;
    let codes = members
        .iter()
        .map(|member| member.model.encode_instruction(&e))
        .collect::<candle_core::Result<Vec<_>>>()?;
    let mean = (Tensor::stack(&codes, 0)?.sum(0)? / 3.0)?;
    let gap = (ensemble.model.encode_instruction(&e)? - &mean)?
        .abs()?
        .flatten_all()?
        .max(0)?
        .to_scalar::<f32>()?;
    assert!(
        gap < 1e-5,
        "the ensemble's code is the members' mean: {gap}"
    );
    let spread = (&codes[0] - &codes[1])?
        .abs()?
        .flatten_all()?
        .max(0)?
        .to_scalar::<f32>()?;
    assert!(spread > 1e-4, "the seeds gave different students: {spread}");
    let state = vec![0.0; ensemble.model.config().state_dim];
    let step = ensemble.model.session(&embedding)?.step(&state)?;
    let rounded = ensemble.rounded(Precision::F32)?;
    assert_eq!(rounded.model.session(&embedding)?.step(&state)?, step);
    // Only students of one teacher join, at least two, none an ensemble; a refusal writes
    // nothing.
    for refused in [
        vec![students[0].clone()],
        vec![students[0].clone(), other_teachers],
        vec![students[0].clone(), dir.join("ensemble")],
        vec![students[0].clone(), teacher.clone()],
    ] {
        assert!(
            matches!(
                join(&refused, &dir.join("refused")),
                Err(BehaviorError::NotJoinable(_))
            ),
            "{refused:?}"
        );
    }
    assert!(!dir.join("refused").exists());
    assert!(matches!(
        join(
            &[students[0].clone(), dir.join("absent")],
            &dir.join("refused")
        ),
        Err(BehaviorError::Io { .. })
    ));
    // An ensemble distils as one encoder: its own mean codes are the targets (the teacher fits
    // itself exactly at the start), every member learns through the mean, and the body stays.
    let config = DistillationConfig {
        batch_size: 32,
        learning_rate: 3e-3,
        ..DistillationConfig::default()
    };
    let mut further =
        InstructionDistiller::new(&dir.join("ensemble"), "toy-embedder", &examples, config)?;
    let start = further.held_out_fit()?;
    assert!(start.instructions.loss < 1e-10, "{start:?}");
    let stats = further.epoch()?;
    assert!(
        stats.held_out.wordings.loss < start.wordings.loss,
        "{start:?} then {stats:?}"
    );
    further.save(&dir.join("ensemble_further"), "distilled as one")?;
    let mut moved_members = std::collections::BTreeSet::new();
    for (name, change) in tensor_changes(&dir.join("ensemble"), &dir.join("ensemble_further"))? {
        if ilc_behavior::transformer::is_instruction_encoder_tensor(&name) {
            if change > 0.0 {
                moved_members.insert(name.split('.').next().unwrap_or_default().to_string());
            }
        } else {
            assert_eq!(change, 0.0, "{name} is the body's and must not move");
        }
    }
    assert!(
        ["embedding_encoder", "instruction1", "instruction2"]
            .iter()
            .all(|m| moved_members.contains(*m)),
        "{moved_members:?}"
    );
    assert_eq!(
        TrainedBehavior::load(&dir.join("ensemble_further"))?
            .config
            .model
            .instruction_encoders,
        3
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
