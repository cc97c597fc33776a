//! The demo's live session on the shipped stack: a short scripted run (timeline events, refusals,
//! the plot file), lines fed to the live mode as if typed on stdin, the detector gate, and the
//! instruction check on the dev paraphrases and off-topic sentences.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use ilc::live::{
    Decision, EventKind, InstructionCheck, LiveOptions, LiveSession, Refusal, ScriptLine,
    parse_script, plot_timeline, run_live, run_script,
};
use ilc::stack::{DEFAULT_BEHAVIOR, DEFAULT_POLICY, GateArgs, LoadedStack};
use ilc_interrupt::classifier::Detector;
use ilc_language::{Embedder, Pooling};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn stack() -> anyhow::Result<LoadedStack> {
    LoadedStack::load(
        &root().join(DEFAULT_POLICY),
        &root().join(DEFAULT_BEHAVIOR),
        None,
    )
}

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("ilc-live-{name}-{}", std::process::id()))
}

#[test]
fn scripts_parse_and_bad_lines_are_named() {
    let script =
        parse_script("# comment\n0 walk forward\n\n1.5   turn left for 3 steps \n").unwrap();
    assert_eq!(
        script,
        vec![
            ScriptLine {
                time: 0.0,
                text: "walk forward".into()
            },
            ScriptLine {
                time: 1.5,
                text: "turn left for 3 steps".into()
            },
        ]
    );
    let error = parse_script("0 stop\nsoon walk forward\n").unwrap_err();
    assert_eq!(error.line, 2);
    assert!(error.to_string().contains("not a time"), "{error}");
    assert_eq!(parse_script("2 stop\n1 walk forward").unwrap_err().line, 2);
    assert_eq!(parse_script("-1 stop").unwrap_err().line, 1);
}

#[test]
fn the_check_accepts_paraphrases_and_refuses_other_requests() -> anyhow::Result<()> {
    let stack = stack()?;
    let check = InstructionCheck::new(&stack.embedder)?;
    let paraphrases = std::fs::read_to_string(root().join("assets/language/paraphrases.jsonl"))?;
    for line in paraphrases.lines() {
        let text = serde_json::from_str::<serde_json::Value>(line)?["text"]
            .as_str()
            .unwrap()
            .to_string();
        let embedding = stack.embedder.embed(&text)?;
        assert!(
            check.check_embedding(&embedding).is_ok(),
            "{text:?}: {:?}",
            check.nearest(&embedding)
        );
    }
    for text in [
        "what is the capital of France",
        "please make me a cup of coffee",
        "the stock market fell sharply today",
        "sing a song about the ocean",
    ] {
        let embedding = stack.embedder.embed(text)?;
        assert!(
            matches!(
                check.check_embedding(&embedding),
                Err(Refusal::NotLocomotion { .. })
            ),
            "{text:?}: {:?}",
            check.nearest(&embedding)
        );
    }
    assert_eq!(InstructionCheck::check_text("   "), Err(Refusal::Empty));
    assert!(matches!(
        InstructionCheck::check_text(&"walk ".repeat(60)),
        Err(Refusal::TooLong { chars: 299 })
    ));
    Ok(())
}

#[test]
fn a_scripted_run_records_switches_refusals_and_plots() -> anyhow::Result<()> {
    let stack = stack()?;
    let check = InstructionCheck::new(&stack.embedder)?;
    let script = parse_script(
        "0.0 walk forward\n0.4 \n0.6 please make me a cup of coffee\n0.8 turn left\n0.8 walk backward\n",
    )?;
    let run = |seed| -> anyhow::Result<_> {
        let mut session = LiveSession::new(&stack, &check, None, seed)?;
        let mut refusals = Vec::new();
        let mut ticks = 0;
        run_script(
            &mut session,
            &stack.embedder,
            &script,
            1.2,
            |_| ticks += 1,
            |m| refusals.push(m.to_string()),
        )?;
        assert_eq!(ticks, 60, "1.2 s at 50 Hz");
        Ok((session.finish(), refusals))
    };
    let (timeline, refusals) = run(3)?;
    assert_eq!(refusals.len(), 2, "{refusals:?}");
    let decisions: Vec<Decision> = timeline.interruptions.iter().map(|r| r.decision).collect();
    assert_eq!(
        decisions,
        [
            Decision::Switched,
            Decision::Rejected,
            Decision::Rejected,
            Decision::Ignored,
            Decision::Switched
        ],
        "{:#?}",
        timeline.interruptions
    );
    let first = &timeline.interruptions[0];
    assert_eq!((first.switch_time, first.deferred_ticks), (Some(0.0), 0));
    assert!(first.embedding_ms.is_some_and(|ms| ms > 0.0));
    assert!(
        timeline.interruptions[3]
            .message
            .as_deref()
            .unwrap()
            .contains("replaced")
    );
    assert_eq!(timeline.ticks.len(), 60);
    assert_eq!(timeline.ticks[10].instruction, Some(0));
    assert_eq!(timeline.ticks[59].instruction, Some(4));
    let kinds = |k: EventKind| timeline.events.iter().filter(|e| e.kind == k).count();
    assert_eq!(kinds(EventKind::Received), 5);
    assert_eq!(kinds(EventKind::Rejected), 2);
    assert_eq!(kinds(EventKind::Switched), 2);
    assert_eq!(timeline.fell, kinds(EventKind::Fell) > 0);
    let json = serde_json::to_value(&timeline)?;
    assert!(json["fell"].is_boolean());
    assert_eq!(json["interruptions"][1]["decision"], "rejected");
    assert!(json["interruptions"][0]["time"].is_number());

    let (again, _) = run(3)?;
    assert_eq!(
        serde_json::to_value(&again.ticks)?,
        serde_json::to_value(&timeline.ticks)?,
        "same seed, same run"
    );

    let dir = out_dir("script");
    std::fs::create_dir_all(&dir)?;
    let plot = dir.join("plot.png");
    plot_timeline(&timeline, "test", &plot)?;
    assert!(std::fs::metadata(&plot)?.len() > 10_000);
    Ok(())
}

#[test]
fn lines_on_stdin_are_taken_in_by_the_live_mode() -> anyhow::Result<()> {
    let stack = stack()?;
    let check = InstructionCheck::new(&stack.embedder)?;
    let mut session = LiveSession::new(&stack, &check, None, 5)?;
    let typed = std::io::Cursor::new(b"walk forward\n\nturn right\n".to_vec());
    let mut said = Vec::new();
    run_live(
        &mut session,
        &stack.embedder,
        typed,
        LiveOptions {
            realtime: false,
            max_seconds: Some(10.0),
        },
        &AtomicBool::new(false),
        |_| {},
        |m| said.push(m.to_string()),
    )?;
    let timeline = session.finish();
    let texts: Vec<&str> = timeline
        .interruptions
        .iter()
        .map(|r| r.text.as_str())
        .collect();
    assert_eq!(texts, ["walk forward", "", "turn right"]);
    assert_eq!(said.len(), 1, "the empty line is refused: {said:?}");
    let last = &timeline.interruptions[2];
    assert!(
        matches!(last.decision, Decision::Switched | Decision::Ignored),
        "{last:?}"
    );
    assert!(last.embedding_ms.is_some());
    assert!(
        timeline.ticks.len() < 500,
        "the end of the input ends the run once the lines are in"
    );
    Ok(())
}

#[test]
fn the_detector_gate_decides_every_interruption() -> anyhow::Result<()> {
    let stack = stack()?;
    let check = InstructionCheck::new(&stack.embedder)?;
    let gate_args = GateArgs {
        detector: root().join("assets/detector/adversarial"),
        threshold: Some(0.0),
        release_ticks: 1,
        detour: None,
        gentle_acceleration: None,
        gentle_deceleration: None,
        monitor_threshold: None,
        monitor_first_instruction: false,
    };
    // Threshold 0: every instruction looks unstable, so the gate defers it for good.
    let gate = gate_args.gate(&stack.embedder)?;
    let mut session =
        LiveSession::new(&stack, &check, Some(("detector".into(), Box::new(gate))), 1)?;
    let script = parse_script("0.0 walk forward\n")?;
    run_script(&mut session, &stack.embedder, &script, 0.5, |_| {}, |_| {})?;
    let timeline = session.finish();
    let record = &timeline.interruptions[0];
    assert_eq!(record.decision, Decision::Pending);
    assert_eq!(record.deferred_ticks, 25);
    assert_eq!(timeline.ticks[24].instruction, None);
    assert!(
        timeline
            .events
            .iter()
            .any(|e| e.kind == EventKind::Deferred)
    );

    // Live: the end of the input still ends a run whose last instruction the gate defers.
    let gate = gate_args.gate(&stack.embedder)?;
    let mut session =
        LiveSession::new(&stack, &check, Some(("detector".into(), Box::new(gate))), 1)?;
    run_live(
        &mut session,
        &stack.embedder,
        std::io::Cursor::new(b"walk forward\n".to_vec()),
        LiveOptions {
            realtime: false,
            max_seconds: Some(20.0),
        },
        &AtomicBool::new(false),
        |_| {},
        |_| {},
    )?;
    let timeline = session.finish();
    assert_eq!(timeline.interruptions[0].decision, Decision::Pending);
    assert!(
        timeline.ticks.len() <= ilc::live::EOF_GRACE_TICKS as usize + 10,
        "{} ticks",
        timeline.ticks.len()
    );

    // Gently: every instruction looks unstable, so it switches at once and its command is
    // approached at the bound.
    let gentle = GateArgs {
        gentle_acceleration: Some(0.5),
        ..gate_args.clone()
    };
    let mut session = LiveSession::new(
        &stack,
        &check,
        Some(("detector".into(), Box::new(gentle.gate(&stack.embedder)?))),
        1,
    )?;
    run_script(&mut session, &stack.embedder, &script, 1.0, |_| {}, |_| {})?;
    let timeline = session.finish();
    let record = &timeline.interruptions[0];
    assert_eq!(record.decision, Decision::Switched);
    assert!(record.gentle);
    assert_eq!(record.deferred_ticks, 0);
    let forward: Vec<f64> = timeline.ticks.iter().map(|t| t.command[0]).collect();
    assert!(
        forward
            .windows(2)
            .all(|w| (w[1] - w[0]).abs() <= 0.5 * 0.02 + 1e-9),
        "{forward:?}"
    );
    assert!(
        forward[forward.len() - 1] > 0.3,
        "the command moves towards walking: {forward:?}"
    );
    let slowing_at_once = GateArgs {
        gentle_deceleration: Some(f64::INFINITY),
        ..gentle.clone()
    };
    slowing_at_once.gate(&stack.embedder)?;
    let bad_bounds = [
        (Some(0.0), None, "--gentle-acceleration"),
        (Some(0.5), Some(-1.0), "--gentle-deceleration"),
    ];
    for (gentle_acceleration, gentle_deceleration, flag) in bad_bounds {
        let bad = GateArgs {
            gentle_acceleration,
            gentle_deceleration,
            ..gate_args.clone()
        };
        let Err(error) = bad.gate(&stack.embedder) else {
            anyhow::bail!("{gentle_acceleration:?} / {gentle_deceleration:?} must be an error");
        };
        assert!(format!("{error:#}").contains(flag), "{error:#}");
    }

    // Watched: every switch looks stable (threshold 1), then the running instruction looks
    // risky at once (monitor threshold 0): it switches at once and is made gentle a tick later.
    let watched = GateArgs {
        threshold: Some(1.0),
        monitor_threshold: Some(0.0),
        monitor_first_instruction: false,
        ..gentle.clone()
    };
    let mut session = LiveSession::new(
        &stack,
        &check,
        Some(("detector".into(), Box::new(watched.gate(&stack.embedder)?))),
        1,
    )?;
    let program_changes = parse_script("0.0 walk forward for 1 second then walk backward\n")?;
    run_script(
        &mut session,
        &stack.embedder,
        &program_changes,
        2.0,
        |_| {},
        |_| {},
    )?;
    let timeline = session.finish();
    let record = &timeline.interruptions[0];
    assert_eq!(record.decision, Decision::Switched);
    assert!(!record.gentle);
    let (switched, made_gentle) = (record.switch_time, record.made_gentle_time);
    assert!(
        switched
            .zip(made_gentle)
            .is_some_and(|(s, g)| (g - s - 0.02).abs() < 1e-9),
        "{switched:?} {made_gentle:?}"
    );
    let made_gentle_events = timeline
        .events
        .iter()
        .filter(|e| e.kind == EventKind::MadeGentle)
        .count();
    assert_eq!(made_gentle_events, 1);
    let after: Vec<f64> = timeline
        .ticks
        .iter()
        .filter(|t| made_gentle.is_some_and(|g| t.time >= g - 1e-9))
        .flat_map(|t| t.command)
        .collect();
    assert!(
        after.chunks(3).zip(after.chunks(3).skip(1)).all(|(a, b)| a
            .iter()
            .zip(b)
            .all(|(a, b)| (b - a).abs() <= 0.5 * 0.02 + 1e-9)),
        "every change after it is bounded: {after:?}"
    );
    assert!(
        after[0] - after[after.len() - 3] > 0.3,
        "the program's change to walking backward came, slowly: {after:?}"
    );
    for monitor_threshold in [-0.1, 1.5, f32::NAN] {
        let bad = GateArgs {
            monitor_threshold: Some(monitor_threshold),
            monitor_first_instruction: false,
            ..gentle.clone()
        };
        let Err(error) = bad.gate(&stack.embedder) else {
            anyhow::bail!("monitor threshold {monitor_threshold} must be an error");
        };
        assert!(
            format!("{error:#}").contains("--monitor-threshold"),
            "{error:#}"
        );
    }

    // A detour must be an instruction of the grammar.
    let detour = |text: &str| GateArgs {
        detour: Some(text.into()),
        ..gate_args.clone()
    };
    detour("stop").gate(&stack.embedder)?;
    let Err(error) = detour("do a backflip").gate(&stack.embedder) else {
        anyhow::bail!("a detour outside the grammar must be an error");
    };
    assert!(format!("{error:#}").contains("--detour"), "{error:#}");

    let missing = GateArgs {
        detector: root().join("assets/no-such-detector"),
        threshold: None,
        release_ticks: 1,
        detour: None,
        gentle_acceleration: None,
        gentle_deceleration: None,
        monitor_threshold: None,
        monitor_first_instruction: false,
    };
    let Err(error) = missing.gate(&stack.embedder) else {
        anyhow::bail!("a missing detector must be an error");
    };
    assert!(format!("{error:#}").contains("train_detector"), "{error:#}");
    Ok(())
}

#[test]
fn a_mean_pooled_detector_gates_an_order_aware_transformer() -> anyhow::Result<()> {
    let order_aware = LoadedStack::load(
        &root().join(DEFAULT_POLICY),
        &root().join("assets/behavior/distilled31_dagger"),
        None,
    )?;
    let mean_pooled = ilc::stack::load_embedder(None, None)?;
    assert_ne!(order_aware.embedder.model_id(), mean_pooled.model_id());
    let gate_args = GateArgs {
        detector: root().join("assets/detector/adversarial"),
        threshold: Some(0.0),
        release_ticks: 1,
        detour: None,
        gentle_acceleration: None,
        gentle_deceleration: None,
        monitor_threshold: None,
        monitor_first_instruction: false,
    };
    let (config, _) = gate_args.config(&order_aware.embedder)?;
    assert_eq!(config.embedder_id, mean_pooled.model_id());

    // The detector reads the order-aware embedding's mean block as the mean-pooled embedding.
    let detector = Detector::load(&gate_args.detector)?;
    let state: Vec<f32> = (0..config.state_dim).map(|i| i as f32 * 0.01).collect();
    for text in [
        "walk forward then turn left",
        "run forward",
        "stop for 2 seconds",
    ] {
        let block = Pooling::mean_block(&order_aware.embedder.embed(text)?);
        let from_block = detector.probability(&block, &state)?;
        let from_mean = detector.probability(&mean_pooled.embed(text)?, &state)?;
        assert!(
            (from_block - from_mean).abs() < 1e-4,
            "{text}: {from_block} {from_mean}"
        );
    }

    // Threshold 0: a detector that judges defers the instruction for good (one that failed to
    // read the embedding would let it through).
    let check = InstructionCheck::new(&order_aware.embedder)?;
    let gate = gate_args.gate(&order_aware.embedder)?;
    let mut session = LiveSession::new(
        &order_aware,
        &check,
        Some(("detector".into(), Box::new(gate))),
        1,
    )?;
    let script = parse_script("0.0 walk forward\n")?;
    run_script(
        &mut session,
        &order_aware.embedder,
        &script,
        0.5,
        |_| {},
        |_| {},
    )?;
    assert_eq!(
        session.finish().interruptions[0].decision,
        Decision::Pending
    );

    // A detector of another model is refused, naming both.
    let Err(error) = gate_args.gate(&OtherModel) else {
        anyhow::bail!("a detector of another embedder must be an error");
    };
    assert!(
        format!("{error:#}").contains("other-model@0")
            && format!("{error:#}").contains(&config.embedder_id),
        "{error:#}"
    );
    Ok(())
}

/// An embedder of another model, for the refusal.
struct OtherModel;

impl Embedder for OtherModel {
    fn dim(&self) -> usize {
        384
    }

    fn model_id(&self) -> &str {
        "other-model@0"
    }

    fn embed(&self, _: &str) -> Result<Vec<f32>, ilc_language::LanguageError> {
        Ok(vec![0.0; 384])
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, ilc_language::LanguageError> {
        Ok(vec![vec![0.0; 384]; texts.len()])
    }
}
