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
        first_made_gentle_at_tick: None,
        first_gentle_ticks: 0,
        interruptions: vec![
            InterruptionRecord {
                time: 0.04,
                text: "walk forward".into(),
                delay_ticks: Some(0),
                gentle: false,
                gentle_ticks: 0,
                made_gentle_after_ticks: None,
            },
            InterruptionRecord {
                time: 0.08,
                text: "run forward".into(),
                delay_ticks: Some(0),
                gentle: false,
                gentle_ticks: 0,
                made_gentle_after_ticks: None,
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

/// A detector of 4-value toy embeddings and the 42 robot-state features, untrained.
fn toy_config() -> DetectorConfig {
    DetectorConfig {
        embedding_dim: 4,
        embedder_id: "toy".into(),
        state_dim: 42,
        state_mean: vec![],
        state_std: vec![],
        threshold: 0.5,
        provenance: "test".into(),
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
    let config = toy_config();
    let wrong_size = DetectorConfig {
        state_dim: 44,
        ..config.clone()
    };
    assert!(
        matches!(
            train(wrong_size, &examples, &[], &embeddings, 1, 1e-3, 2),
            Err(ilc_interrupt::classifier::DetectorError::Size { .. })
        ),
        "states of another size are an error, not a panic"
    );
    let only_stable: Vec<Example> = examples.iter().filter(|e| !e.unstable).cloned().collect();
    assert!(
        matches!(
            train(
                config.clone(),
                &examples,
                &only_stable,
                &embeddings,
                1,
                1e-3,
                2
            ),
            Err(ilc_interrupt::classifier::DetectorError::OneClassValidation("stable"))
        ),
        "validation examples of one class are an error: their AUROC is undefined"
    );
    let (detector, varmap, curve) =
        train(config.clone(), &examples, &[], &embeddings, 30, 1e-3, 2)?;
    let losses = &curve.losses;
    assert!(
        losses.last().expect("epochs") < &(losses[0] * 0.5),
        "{losses:?}"
    );
    assert_eq!(
        curve.kept_epoch, 30,
        "without validation the last epoch is kept"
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
    let code = loaded.instruction_code(&[1.0, 0.0, 0.0, 0.0])?;
    for example in examples.iter().take(20) {
        assert_eq!(
            loaded.probability_of_code(&code, &example.state)?.to_bits(),
            loaded
                .probability(&[1.0, 0.0, 0.0, 0.0], &example.state)?
                .to_bits(),
            "the code once computed gives the same probability, to the last bit"
        );
    }
    assert!(loaded.instruction_code(&[1.0]).is_err());
    assert!(loaded.probability_of_code(&code, &[0.0]).is_err());
    Ok(())
}

#[test]
fn early_stopping_keeps_the_epoch_with_the_best_validation_auroc() -> anyhow::Result<()> {
    // Training labels follow state[0] > 0 but are flipped on a third of the examples, which a
    // wide network memorises through the other (pseudo-random) features; the validation
    // labels are the clean rule.
    let embeddings = HashMap::from([("walk forward".to_string(), vec![1.0, 0.0, 0.0, 0.0])]);
    let example = |k: usize, noisy: bool| {
        let x = ((k * 37 % 200) as f32 - 100.0) / 50.0;
        let mut state = vec![0.0; 42];
        state[0] = x;
        for (j, value) in state.iter_mut().enumerate().skip(1) {
            *value = ((k * 7919 + j * 104_729) % 1000) as f32 / 500.0 - 1.0;
        }
        Example {
            state,
            instruction: "walk forward".into(),
            unstable: (x > 0.0) != (noisy && k.is_multiple_of(3)),
            episode: k,
            at_switch: false,
        }
    };
    let training: Vec<Example> = (0..200).map(|k| example(k, true)).collect();
    let validation: Vec<Example> = (400..600).map(|k| example(k, false)).collect();
    let config = toy_config();
    let (detector, _, curve) = train(config, &training, &validation, &embeddings, 40, 3e-3, 3)?;
    assert_eq!(curve.losses.len(), 40);
    assert_eq!(curve.validation_auroc.len(), 40);
    let best = curve
        .validation_auroc
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(curve.validation_auroc[curve.kept_epoch - 1], best);
    assert!(
        curve.kept_epoch < 40,
        "memorising the flipped labels costs validation AUROC: {:?}",
        curve.validation_auroc
    );
    let labels: Vec<bool> = validation.iter().map(|e| e.unstable).collect();
    let kept = auroc(&labels, &detector.score(&validation, &embeddings)?);
    assert!(
        (kept - best).abs() < 1e-9,
        "the returned detector is the kept epoch's: {kept} against {best}"
    );
    Ok(())
}

#[test]
fn the_gate_defers_risky_switches_and_releases_after_its_streak() -> anyhow::Result<()> {
    use ilc_behavior::demonstrations::push_robot_state;
    use ilc_eval::{Gate, GateDecision};
    use ilc_interrupt::gate::DetectorGate;
    use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

    // A real robot state; the detector learns "unstable in the first half of the gait cycle"
    // from the state's phase features, so the gait phase alone decides.
    let model = CassieModel::embedded()?;
    let sim = CassieSim::new(&model, SimConfig::nominal())?;
    let state = sim.measured_state().clone();
    let embeddings = HashMap::from([("turn left".to_string(), vec![1.0, 0.0, 0.0, 0.0])]);
    let examples: Vec<Example> = (0..400)
        .map(|k| {
            let phase = (k as f64 + 0.5) / 400.0;
            let mut features = Vec::new();
            push_robot_state(&mut features, &state, phase);
            Example {
                state: features,
                instruction: "turn left".into(),
                unstable: phase < 0.5,
                episode: k,
                at_switch: false,
            }
        })
        .collect();
    let config = toy_config();
    let (trained, varmap, _) = train(config, &examples, &[], &embeddings, 15, 1e-3, 2)?;
    let dir = std::env::temp_dir().join(format!("ilc-gate-{}", std::process::id()));
    save(&varmap, trained.config(), &dir)?;
    let (risky, safe) = (0.25, 0.75);
    let embedding = [1.0, 0.0, 0.0, 0.0];
    let score = |phase: f64| -> anyhow::Result<f32> {
        let mut features = Vec::new();
        push_robot_state(&mut features, &state, phase);
        Ok(trained.probability(&embedding, &features)?)
    };
    assert!(
        score(risky)? > 0.9 && score(safe)? < 0.1,
        "the toy rule is learnt"
    );

    // The paper's rule: stable on arrival switches at once; a deferred one at its first stable
    // tick.
    let mut paper = DetectorGate::new(Detector::load(&dir)?, 0.5);
    assert_eq!(
        paper.decide(&state, safe, &embedding, 0),
        GateDecision::Switch
    );
    assert_eq!(
        paper.decide(&state, risky, &embedding, 0),
        GateDecision::Wait
    );
    assert_eq!(
        paper.decide(&state, safe, &embedding, 1),
        GateDecision::Switch
    );

    // Three stable ticks in a row release a deferred instruction; a risky tick restarts the
    // count, and a new instruction starts afresh.
    let mut streak = DetectorGate::new(Detector::load(&dir)?, 0.5).with_release_ticks(3);
    assert_eq!(
        streak.decide(&state, safe, &embedding, 0),
        GateDecision::Switch
    );
    let decisions: Vec<GateDecision> = [risky, safe, safe, risky, safe, safe, safe]
        .iter()
        .enumerate()
        .map(|(waited, &phase)| streak.decide(&state, phase, &embedding, waited as u32))
        .collect();
    use GateDecision::{Switch, Wait};
    assert_eq!(decisions, [Wait, Wait, Wait, Wait, Wait, Wait, Switch]);
    assert_eq!(streak.decide(&state, risky, &embedding, 0), Wait);
    assert_eq!(streak.decide(&state, safe, &embedding, 1), Wait);
    Ok(())
}

#[test]
fn the_detour_and_gentle_gates_step_aside_or_switch_slowly() -> anyhow::Result<()> {
    use ilc_behavior::controller::{GentleBounds, Transition};
    use ilc_behavior::demonstrations::push_robot_state;
    use ilc_eval::{Gate, GateDecision, Interrupter, Resolution};
    use ilc_interrupt::gate::DetectorGate;
    use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

    // The toy detector learns that switching to "turn left" is unstable in the first half of
    // the gait cycle and that switching to "stop" never is.
    let model = CassieModel::embedded()?;
    let sim = CassieSim::new(&model, SimConfig::nominal())?;
    let state = sim.measured_state().clone();
    let (turn, stop) = (vec![1.0, 0.0, 0.0, 0.0], vec![0.0, 1.0, 0.0, 0.0]);
    let embeddings = HashMap::from([
        ("turn left".to_string(), turn.clone()),
        ("stop".to_string(), stop.clone()),
    ]);
    let examples: Vec<Example> = (0..800)
        .map(|k| {
            let phase = ((k / 2) as f64 + 0.5) / 400.0;
            let mut features = Vec::new();
            push_robot_state(&mut features, &state, phase);
            let turning = k % 2 == 0;
            Example {
                state: features,
                instruction: if turning { "turn left" } else { "stop" }.into(),
                unstable: turning && phase < 0.5,
                episode: k,
                at_switch: false,
            }
        })
        .collect();
    let (trained, varmap, _) = train(toy_config(), &examples, &[], &embeddings, 15, 1e-3, 2)?;
    let dir = std::env::temp_dir().join(format!("ilc-detour-{}", std::process::id()));
    save(&varmap, trained.config(), &dir)?;
    let (risky, safe) = (0.25, 0.75);

    // Without a detour a risky instruction waits on the previous command (the paper); with one
    // it waits on the detour, which a stable instruction never takes.
    let mut paper = DetectorGate::new(Detector::load(&dir)?, 0.5);
    assert_eq!(paper.decide(&state, risky, &turn, 0), GateDecision::Wait);
    let mut gate = DetectorGate::new(Detector::load(&dir)?, 0.5).with_detour(stop.clone());
    assert_eq!(
        gate.decide(&state, risky, &turn, 0),
        GateDecision::Detour(stop.clone())
    );
    assert_eq!(
        gate.decide(&state, risky, &turn, 1),
        GateDecision::Wait,
        "the robot runs the detour: it is not proposed again while the instruction waits"
    );
    assert_eq!(gate.decide(&state, safe, &turn, 2), GateDecision::Switch);

    // The interrupter switches the robot to the detour once, keeps the instruction pending,
    // and switches to it when the gate allows.
    let mut interrupter = Interrupter::default();
    let mut switched_to: Vec<Vec<f32>> = Vec::new();
    interrupter.offer(0, turn.clone());
    let mut resolutions = Vec::new();
    for phase in [risky, risky, safe] {
        let resolution = interrupter.resolve(Some(&mut gate), &state, phase, |e, _| {
            switched_to.push(e.to_vec());
            Ok(())
        })?;
        resolutions.push(resolution);
    }
    assert_eq!(
        resolutions,
        [
            Some(Resolution::Deferred {
                index: 0,
                waited: 1
            }),
            Some(Resolution::Deferred {
                index: 0,
                waited: 2
            }),
            Some(Resolution::Switched {
                index: 0,
                waited: 2,
                gentle: false,
            }),
        ]
    );
    assert_eq!(switched_to, [stop.clone(), turn.clone()]);

    // Gently: a risky instruction switches at once, slowly; a stable one at once, at full rate.
    let bounds = GentleBounds {
        speeding_up: [0.5; 3],
        slowing_down: [f64::INFINITY; 3],
    };
    let mut gentle = DetectorGate::new(Detector::load(&dir)?, 0.5).with_gentle_switch(bounds);
    assert_eq!(
        gentle.decide(&state, risky, &turn, 0),
        GateDecision::SwitchGently(bounds)
    );
    assert_eq!(gentle.decide(&state, safe, &turn, 0), GateDecision::Switch);
    let mut transitions = Vec::new();
    for phase in [risky, safe] {
        interrupter.offer(1, turn.clone());
        let resolution = interrupter.resolve(Some(&mut gentle), &state, phase, |_, t| {
            transitions.push(t);
            Ok(())
        })?;
        assert_eq!(
            resolution,
            Some(Resolution::Switched {
                index: 1,
                waited: 0,
                gentle: phase == risky,
            })
        );
    }
    assert_eq!(
        transitions,
        [Transition::Gentle(bounds), Transition::Immediate]
    );

    // Watching: a switch judged stable goes at once; at the first tick after it the running
    // instruction is judged risky, its later commands are made gentle, once per instruction.
    assert_eq!(
        gentle.monitor(&state, risky, &turn, 1),
        None,
        "no monitor asked for"
    );
    let mut watching = DetectorGate::new(Detector::load(&dir)?, 0.5)
        .with_gentle_switch(bounds)
        .with_monitor(0.5, bounds);
    assert_eq!(watching.monitor(&state, safe, &turn, 1), None);
    assert_eq!(watching.monitor(&state, risky, &turn, 1), Some(bounds));
    assert_eq!(
        watching.monitor(&state, risky, &stop, 1),
        None,
        "stop is never risky"
    );
    let switched = |index| {
        Some(Resolution::Switched {
            index,
            waited: 0,
            gentle: false,
        })
    };
    let made_gentle = |index, after_ticks| {
        Some(Resolution::MadeGentle {
            index,
            after_ticks,
            bounds,
        })
    };
    let mut resolutions = Vec::new();
    for (index, phases) in [
        (2, [safe, safe, safe, risky, risky]),
        (3, [safe, risky, safe, risky, risky]),
    ] {
        interrupter.offer(index, turn.clone());
        for phase in phases {
            resolutions.push(
                interrupter.resolve(Some(&mut watching), &state, phase, |_, t| {
                    assert_eq!(t, Transition::Immediate);
                    Ok(())
                })?,
            );
        }
    }
    assert_eq!(
        resolutions,
        [
            switched(2),
            None,
            None,
            made_gentle(2, 3),
            None,
            switched(3),
            made_gentle(3, 1),
            None,
            None,
            None,
        ]
    );
    assert_eq!(
        interrupter.resolve(None, &state, risky, |_, _| Ok(()))?,
        None,
        "no gate, no monitor"
    );

    // An instruction started without the gate (a protocol episode's first) is watched once
    // the interrupter is told, and only when the gate asks for it.
    assert!(!watching.watches_first_instruction());
    let mut watching_first = DetectorGate::new(Detector::load(&dir)?, 0.5)
        .with_gentle_switch(bounds)
        .with_monitor(0.5, bounds)
        .monitoring_first_instructions();
    assert!(watching_first.watches_first_instruction());
    assert!(
        !DetectorGate::new(Detector::load(&dir)?, 0.5)
            .monitoring_first_instructions()
            .watches_first_instruction(),
        "nothing to watch with, without a monitor"
    );
    let mut first = Interrupter::default();
    first.watch(0, turn.clone());
    let mut resolutions = Vec::new();
    for phase in [safe, risky, risky] {
        resolutions.push(
            first.resolve(Some(&mut watching_first), &state, phase, |_, _| {
                panic!("nothing pending to switch to")
            })?,
        );
    }
    assert_eq!(resolutions, [None, made_gentle(0, 2), None]);
    Ok(())
}
