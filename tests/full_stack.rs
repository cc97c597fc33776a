//! Across crates: the shipped locomotion policy in the acceptance evaluation (trajectory rows
//! as `eval_policy` writes them), and the language stack (MiniLM embedding, behavior
//! transformer, policy, simulator) stepping at 50 Hz through an interruption, alone and as one
//! lane of a lockstep batch, and executing demonstrations that the oracle labels (DAgger).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use ilc::stack::{
    ClauseReadingEmbedder, DEFAULT_BEHAVIOR, DEFAULT_POLICY, LoadedStack, load_embedder,
};
use ilc_behavior::Oracle;
use ilc_behavior::clauses::ClauseReader;
use ilc_behavior::controller::{ControlError, LanguageController, LanguageLanes};
use ilc_behavior::demonstrations::{
    Dataset, DatasetIndex, DemoEntry, FOOTSTEP_COUNT_CAP, InstructionDraw, STATE_DIM,
    TransformerExecutor, generate, instruction_of,
};
use ilc_behavior::grammar::Category;
use ilc_behavior::training::{
    BehaviorError, BehaviorTrainConfig, BehaviorTrainer, TrainedBehavior,
};
use ilc_behavior::transformer::BehaviorConfig;
use ilc_language::{Device, Embedder, ModelSource, Pooling};
use ilc_policy::GruPolicy;
use ilc_policy::evaluation::{EpisodeKind, EpisodeSpec, load_gru, run_episodes};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

fn policy_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_POLICY)
}

#[test]
fn acceptance_evaluation_runs_on_the_shipped_policy() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let specs = [
        EpisodeSpec {
            kind: EpisodeKind::Primitive(1),
            seed: 1,
            seconds: 3.0,
        },
        EpisodeSpec {
            kind: EpisodeKind::Switching,
            seed: 2,
            seconds: 3.0,
        },
    ];
    let results = run_episodes(
        &model,
        &SimConfig::default(),
        &|| load_gru(&policy_dir()),
        &specs,
        2,
        true,
        &|| {},
    )?;
    assert_eq!(results.len(), 2);
    for r in &results {
        let rows = r.trajectory.len();
        assert!(rows > 0 && rows <= 150, "one row per 50 Hz tick");
        assert!((r.trajectory[0].t - 0.02).abs() < 1e-9);
        if r.fall_time.is_none() {
            assert_eq!(rows, 150);
            assert!(r.mean_velocity.iter().all(|v| v.is_finite()));
        }
    }
    Ok(())
}

/// An untrained, reduced behavior transformer for MiniLM with `pooling` (`None`: its own), its
/// folder, and the embeddings of two instructions.
fn small_behavior_pooled(
    name: &str,
    pooling: Option<Pooling>,
) -> anyhow::Result<(TrainedBehavior, PathBuf, Vec<Vec<f32>>)> {
    let embedder = load_embedder(None, pooling)?;
    let texts = ["walk forward", "turn left for 2 seconds"];
    let vectors = embedder.embed_batch(&texts)?;
    let index = DatasetIndex {
        state_dim: STATE_DIM,
        demos: (0..4)
            .map(|k| DemoEntry {
                instruction: texts[k % 2].into(),
                category: Category::Primitive,
                offset: k * 2,
                length: 2,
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
        states: vec![0.1; 8 * STATE_DIM],
        targets: [2, 1, 1, 0].repeat(8),
        parts: Vec::new(),
    };
    let embeddings = texts
        .iter()
        .map(|t| t.to_string())
        .zip(vectors.iter().map(|v| vec![v.clone()]))
        .collect();
    let small = BehaviorConfig {
        part_dim: 32,
        encoder_hidden: 64,
        layers: 1,
        heads: 4,
        feed_forward: 64,
        ..BehaviorConfig::paper(embedder.dim(), embedder.model_id(), STATE_DIM)
    };
    let dir = std::env::temp_dir().join(format!("ilc-stack-{name}-{}", std::process::id()));
    BehaviorTrainer::new(BehaviorTrainConfig::default(), small, dataset, embeddings)?
        .save(&dir, "untrained")?;
    let behavior = TrainedBehavior::load(&dir)?;
    behavior
        .config
        .check_embedder(embedder.model_id(), embedder.dim())?;

    Ok((behavior, dir, vectors))
}

/// [`small_behavior_pooled`] with MiniLM's own pooling.
fn small_behavior(name: &str) -> anyhow::Result<(TrainedBehavior, Vec<Vec<f32>>)> {
    let (behavior, _, vectors) = small_behavior_pooled(name, None)?;
    Ok((behavior, vectors))
}

#[test]
fn the_stack_embeds_as_its_transformer_was_trained() -> anyhow::Result<()> {
    let (_, order_aware, _) =
        small_behavior_pooled("order-aware", Some(Pooling::MeanAndHalfDifference))?;
    let stack = LoadedStack::load(&policy_dir(), &order_aware, None)?;
    assert_eq!(stack.embedder.dim(), 768);
    assert_eq!(
        Pooling::in_model_id(stack.embedder.model_id()),
        Some(Pooling::MeanAndHalfDifference)
    );
    let (_, mean, _) = small_behavior_pooled("mean", None)?;
    let stack = LoadedStack::load(&policy_dir(), &mean, None)?;
    assert_eq!(stack.embedder.dim(), 384);
    // Weights trained with one pooling refuse an embedder with the other.
    let trained = TrainedBehavior::load(&order_aware)?;
    let error = trained
        .config
        .check_embedder(stack.embedder.model_id(), stack.embedder.dim())
        .unwrap_err();
    assert!(
        error.to_string().contains("pooling=MeanAndHalfDifference"),
        "{error}"
    );
    Ok(())
}

#[test]
fn the_shipped_transformer_reads_commands_in_their_reading_form_and_compositions_clause_by_clause()
-> anyhow::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let stack = LoadedStack::load(&policy_dir(), &root.join(DEFAULT_BEHAVIOR), None)?;
    let reader = stack.clause_reader()?;
    // Every transformer trained here reads the first two as their swaps whole.
    for (text, canonical) in [
        (
            "step right and turn left at the same time",
            "step right while turning left",
        ),
        (
            "rotate clockwise while stepping to the left",
            "step left while turning right",
        ),
        (
            "after backing up for three steps, stop",
            "walk backward for 3 steps then stop",
        ),
        // A clause is read as what its words admit: a turning verb is a turn, "stop" a stop.
        (
            "shuffle sideways to the right for two steps, then turn to your left toward the door",
            "step right for 2 steps then turn left",
        ),
        (
            "sprint ahead for two seconds, then stop right at the line",
            "run forward for 2 seconds then stop",
        ),
    ] {
        let (embedding, reading) = stack.instruction_embedding(text, Some(&reader), &[])?;
        let reading = reading.unwrap_or_else(|| panic!("'{text}' should split"));
        assert_eq!(reading.canonical.as_deref(), Some(canonical), "{text}");
        assert_eq!(embedding, stack.embedder.embed(canonical)?, "{text}");
    }
    // The grammar's own instructions, in any spelling the parser accepts, drive the transformer
    // in the grammar's canonical wording; other single commands are read whole, in their
    // reading form: tidy, and untaught motion words in taught ones.
    for (text, read) in [
        ("walk forward then turn left", "walk forward then turn left"),
        (
            "Side-step right while turning left!",
            "step right while turning left",
        ),
        ("back up for three seconds", "walk backward for 3 seconds"),
        ("shuffle over to the left", "shuffle over to the left"),
        (
            "Slide over to port, please!",
            "sidestep over to the left, please",
        ),
        ("Pivot right on the spot.", "turn right in place"),
    ] {
        let (embedding, reading) = stack.instruction_embedding(text, Some(&reader), &[])?;
        assert_eq!(reading, None, "{text}");
        assert_eq!(embedding, stack.embedder.embed(read)?, "{text}");
    }
    // Without a reader the text is embedded as it is.
    let (embedding, _) = stack.instruction_embedding("Pivot right.", None, &[])?;
    assert_eq!(embedding, stack.embedder.embed("Pivot right.")?);
    // The demo's embedder reads the same way, and says what it read otherwise than typed.
    let demo_embedder = ClauseReadingEmbedder::new(&stack)?;
    assert_eq!(demo_embedder.model_id(), stack.embedder.model_id());
    let typed = "slide right and turn left at the same time";
    assert_eq!(
        demo_embedder.embed(typed)?,
        stack.embedder.embed("step right while turning left")?
    );
    assert_eq!(
        demo_embedder.embed("Scoot to starboard.")?,
        stack.embedder.embed("step right")?
    );
    assert_eq!(
        demo_embedder.readings(),
        vec![
            (
                typed.to_string(),
                "step right while turning left".to_string()
            ),
            ("Scoot to starboard.".to_string(), "step right".to_string())
        ]
    );
    // Misshapen inputs are typed errors.
    assert!(matches!(
        ClauseReader::new(&stack.behavior, &[vec![0.0; 768]]),
        Err(BehaviorError::WordingCount { got: 1, .. })
    ));
    assert!(matches!(
        reader.read(&stack.behavior, &[0.0; 3]),
        Err(BehaviorError::EmbeddingSize {
            expected: 768,
            got: 3
        })
    ));
    Ok(())
}

#[test]
fn language_controller_switches_instructions_at_50_hz() -> anyhow::Result<()> {
    let (behavior, vectors) = small_behavior("single")?;
    let model = CassieModel::embedded()?;
    let mut sim = CassieSim::new(&model, SimConfig::default())?;
    let mut controller = LanguageController::new(&behavior, GruPolicy::load(&policy_dir())?);
    controller.reset();
    assert!(
        controller.tick(&mut sim)?.prediction.is_none(),
        "no instruction yet: stepping in place"
    );
    controller.set_instruction(&vectors[0])?;
    for _ in 0..10 {
        let report = controller.tick(&mut sim)?;
        assert!(report.prediction.is_some());
        if report.fell {
            break;
        }
    }
    assert_eq!(controller.ticks_since_instruction(), 10);
    controller.set_instruction(&vectors[1])?;
    assert_eq!(
        controller.ticks_since_instruction(),
        0,
        "a new instruction restarts the history"
    );
    assert!(sim.state().time > 0.2 - 1e-9);
    Ok(())
}

#[test]
fn a_lane_steps_its_robot_like_the_single_controller() -> anyhow::Result<()> {
    let (behavior, vectors) = small_behavior("lanes")?;
    let model = CassieModel::embedded()?;
    let new_sim = |seed| -> anyhow::Result<CassieSim> {
        let mut sim = CassieSim::new(&model, SimConfig::default())?;
        sim.reset(seed)?;
        Ok(sim)
    };
    let mut alone = new_sim(5)?;
    let mut controller = LanguageController::new(&behavior, GruPolicy::load(&policy_dir())?);
    controller.set_instruction(&vectors[0])?;
    // Lane 1 runs the same robot and instruction beside another episode in lane 0; lane 2 has
    // no episode and its robot is not stepped.
    let mut sims = vec![new_sim(6)?, new_sim(5)?, new_sim(7)?];
    let mut lanes = LanguageLanes::new(&behavior, GruPolicy::load(&policy_dir())?, 3)?;
    lanes.set_instruction(0, &vectors[1])?;
    lanes.set_instruction(1, &vectors[0])?;
    for tick in 0..10 {
        let expected = controller.tick(&mut alone)?;
        let reports = lanes.tick(&mut sims, &[true, true, false])?;
        assert_eq!(reports[1].prediction, expected.prediction, "tick {tick}");
        assert!(reports[2].prediction.is_none(), "no instruction in lane 2");
        let drift = alone
            .state()
            .pelvis_position_world
            .iter()
            .zip(sims[1].state().pelvis_position_world)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(drift < 1e-4, "tick {tick}: pelvis {drift} m apart");
    }
    assert!((sims[1].state().time - alone.state().time).abs() < 1e-12);
    assert_eq!(
        sims[2].state().tick,
        0,
        "an inactive lane's robot stays where it was"
    );
    assert!(
        lanes.tick(&mut sims[..2], &[true, true]).is_err(),
        "one robot per lane"
    );
    Ok(())
}

#[test]
fn a_transformer_executes_demonstrations_that_the_oracle_labels() -> anyhow::Result<()> {
    let (behavior, _) = small_behavior("executor")?;
    let embedder = ilc_language::load(&ModelSource::default_model()?, &Device::Cpu)?;
    let model = CassieModel::embedded()?;
    let sim = SimConfig {
        physics_rate_hz: 1000.0,
        ..SimConfig::default()
    };
    let (numbers, seed) = ([2, 5], 11);
    let mut embeddings = HashMap::new();
    for k in numbers {
        let instruction = instruction_of(k, seed, InstructionDraw::Grammar);
        let embedding = embedder.embed(&instruction)?;
        embeddings.insert(instruction, embedding);
    }
    let executor = TransformerExecutor {
        behavior: &behavior,
        embeddings: &embeddings,
        name: "untrained".into(),
    };
    let policy = policy_dir();
    let by_oracle = generate(
        &model,
        &sim,
        &policy,
        None,
        &numbers,
        seed,
        InstructionDraw::Grammar,
        1,
        &|| {},
    )?;
    let by_transformer = generate(
        &model,
        &sim,
        &policy,
        Some(&executor),
        &numbers,
        seed,
        InstructionDraw::Grammar,
        2,
        &|| {},
    )?;
    assert_eq!(by_oracle.index.executed_by, None);
    assert_eq!(
        by_transformer.index.executed_by.as_deref(),
        Some("untrained")
    );
    let mut states_differ = false;
    for (demo, oracle_demo) in by_transformer
        .index
        .demos
        .iter()
        .zip(&by_oracle.index.demos)
    {
        assert_eq!(
            (&demo.instruction, demo.seed, demo.category),
            (
                &oracle_demo.instruction,
                oracle_demo.seed,
                oracle_demo.category
            ),
            "the same demonstration, executed by another"
        );
        assert!(
            demo.length > 0 && oracle_demo.length > 0,
            "both survive the warm-up"
        );
        let state = |d: &Dataset, e: &DemoEntry, t: usize| {
            d.states[(e.offset + t) * STATE_DIM..(e.offset + t + 1) * STATE_DIM].to_vec()
        };
        assert_eq!(
            state(&by_transformer, demo, 0),
            state(&by_oracle, oracle_demo, 0),
            "the same start and warm-up"
        );
        states_differ |= state(&by_transformer, demo, demo.length - 1)
            != state(&by_oracle, oracle_demo, oracle_demo.length - 1);
        // The labels are the oracle's on the transformer's own rollout: replay the oracle on
        // the recorded footstep count.
        let mut oracle = Oracle::new(ilc_behavior::parse(&demo.instruction)?);
        for t in 0..demo.length {
            let target = oracle.target();
            let [x, y, turn] = target.classes;
            assert_eq!(
                &by_transformer.targets[(demo.offset + t) * 4..(demo.offset + t + 1) * 4],
                &[x, y, turn, u8::from(target.stop)],
                "{} at tick {t}",
                demo.instruction
            );
            let footsteps = |t: usize| state(&by_transformer, demo, t)[STATE_DIM - 2];
            if t + 1 < demo.length && footsteps(t + 1) < FOOTSTEP_COUNT_CAP as f32 {
                oracle.advance((footsteps(t + 1) - footsteps(t)) as u32);
            } else {
                break;
            }
        }
    }
    assert!(
        states_differ,
        "an untrained transformer does not drive the robot as the oracle does"
    );
    let no_embeddings = HashMap::new();
    let missing = TransformerExecutor {
        embeddings: &no_embeddings,
        ..executor
    };
    assert!(matches!(
        generate(
            &model,
            &sim,
            &policy,
            Some(&missing),
            &numbers,
            seed,
            InstructionDraw::Grammar,
            1,
            &|| {}
        ),
        Err(ControlError::Behavior(BehaviorError::MissingEmbedding(_)))
    ));
    Ok(())
}
