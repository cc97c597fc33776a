//! The mirror maps against the physics, their normalised form, and the mirror-symmetry loss in
//! training.

mod common;

use candle_core::{Device, Tensor};
use ilc_policy::PolicyError;
use ilc_policy::env::LocomotionEnv;
use ilc_policy::mirror::{TensorMirror, action_mirror, apply, observation_mirror};
use ilc_policy::observation::{ACTOR_OBS_DIM, ObsNormalizer, STATE_DIM, push_state};
use ilc_policy::train::{EnvDims, LocomotionTrainConfig, PpoConfig, Trainer, locomotion_trainer};
use ilc_sim::constants::NUM_MOTORS;
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

#[test]
fn the_maps_are_signed_permutations_that_undo_themselves() {
    let observation = observation_mirror();
    let action = action_mirror();
    for map in [&observation[..], &action[..]] {
        let mut sources: Vec<usize> = map.iter().map(|&(s, _)| s).collect();
        sources.sort_unstable();
        assert_eq!(sources, (0..map.len()).collect::<Vec<_>>());
        let row: Vec<f32> = (0..map.len()).map(|i| i as f32 + 1.0).collect();
        assert_eq!(apply(map, &apply(map, &row)), row);
    }
    // Left hip roll comes from the right one, negated; a command to the left becomes one to the
    // right; the clock moves half a cycle.
    assert_eq!(action[0], (5, -1.0));
    assert_eq!(action[7], (2, 1.0));
    assert_eq!(observation[10], (15, -1.0));
    assert_eq!(observation[31], (33, 1.0));
    assert_eq!(
        &observation[38..],
        &[(38, -1.0), (39, -1.0), (40, 1.0), (41, -1.0), (42, -1.0)]
    );
}

/// Holding `neutral + offsets` in one simulation and `neutral + mirror(offsets)` in another,
/// both from the (symmetric) standing pose, gives states that are each other's mirror: the maps
/// match the model's joint conventions.
#[test]
fn mirrored_setpoints_give_the_mirrored_state() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let neutral = model.neutral_motor_positions();
    let offsets = [
        0.08, -0.05, 0.15, -0.1, 0.05, -0.02, 0.04, -0.05, 0.1, -0.08,
    ];
    let mirrored_offsets: Vec<f32> = apply(&action_mirror(), &offsets.map(|v: f64| v as f32));
    let targets =
        |offsets: &[f64]| -> [f64; NUM_MOTORS] { std::array::from_fn(|i| neutral[i] + offsets[i]) };
    let mut sim = CassieSim::new(&model, SimConfig::nominal())?;
    let mut mirrored_sim = CassieSim::new(&model, SimConfig::nominal())?;
    sim.reset(0)?;
    mirrored_sim.reset(0)?;
    let plain_targets = targets(&offsets);
    let mirrored_targets = targets(
        &mirrored_offsets
            .iter()
            .map(|&v| v as f64)
            .collect::<Vec<_>>(),
    );
    for _ in 0..10 {
        sim.step(&plain_targets)?;
        mirrored_sim.step(&mirrored_targets)?;
    }
    let (mut state, mut mirrored_state) = (Vec::new(), Vec::new());
    push_state(&mut state, sim.state());
    push_state(&mut mirrored_state, mirrored_sim.state());
    // The observation map restricted to the state part (it never reaches past STATE_DIM there).
    let state_map = &observation_mirror()[..STATE_DIM];
    let expected = apply(state_map, &state);
    let moved = state.iter().map(|v| v.abs()).fold(0.0f32, f32::max);
    assert!(
        moved > 0.5,
        "the setpoints moved the robot: largest value {moved}"
    );
    for (k, (got, want)) in mirrored_state.iter().zip(&expected).enumerate() {
        assert!(
            (got - want).abs() < 0.02 + 0.02 * want.abs(),
            "entry {k} ({}): mirrored simulation {got}, mirror of the plain one {want}",
            ilc_policy::observation::actor_field_name(k)
        );
    }
    Ok(())
}

#[test]
fn the_normalised_mirror_is_the_mirror_normalised() -> candle_core::Result<()> {
    let mut normalizer = ObsNormalizer::new(ACTOR_OBS_DIM);
    let rows: Vec<f32> = (0..ACTOR_OBS_DIM * 50)
        .map(|k| ((k * 37 % 101) as f32 / 50.0 - 1.0) * (1.0 + (k % ACTOR_OBS_DIM) as f32 / 9.0))
        .collect();
    normalizer.update(&rows);
    let map = observation_mirror();
    let mut expected: Vec<f32> = rows
        .chunks(ACTOR_OBS_DIM)
        .flat_map(|row| apply(&map, row))
        .collect();
    normalizer.normalize(&mut expected);
    let mut normalized = rows.clone();
    normalizer.normalize(&mut normalized);
    let mirror = TensorMirror::new(&normalizer, &Device::Cpu)?;
    let input = Tensor::from_slice(&normalized, (5, 10, ACTOR_OBS_DIM), &Device::Cpu)?;
    let got = mirror
        .observations(&input)?
        .flatten_all()?
        .to_vec1::<f32>()?;
    for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert!((g - e).abs() < 1e-4, "entry {k}: {g} against {e}");
    }
    let actions = Tensor::from_slice(
        &[1.0f32, 2., 3., 4., 5., 6., 7., 8., 9., 10.],
        (1, 10),
        &Device::Cpu,
    )?;
    assert_eq!(
        mirror.actions(&actions)?.to_vec2::<f32>()?[0],
        [-6.0, -7.0, 8.0, 9.0, 10.0, -1.0, -2.0, 3.0, 4.0, 5.0]
    );
    Ok(())
}

fn small_config(mirror_coef: f64) -> LocomotionTrainConfig {
    let mut config = common::small_config();
    config.ppo = PpoConfig {
        rollout_steps: 16,
        chunk_len: 8,
        epochs: 4,
        gru_layers: 1,
        learning_rate: 3e-3,
        desired_kl: 1.0,
        mirror_coef,
        ..config.ppo
    };
    config
}

#[test]
fn the_mirror_loss_is_logged_and_training_lowers_it() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let mut off = locomotion_trainer(&model, &small_config(0.0))?;
    assert_eq!(off.iterate()?.mirror_loss, 0.0);

    let mut trainer = locomotion_trainer(&model, &small_config(1e4))?;
    let first = trainer.iterate()?.mirror_loss;
    let mut last = first;
    for _ in 0..5 {
        last = trainer.iterate()?.mirror_loss;
    }
    assert!(
        first.is_finite() && first > 0.0,
        "first mirror loss {first}"
    );
    assert!(last < 0.5 * first, "mirror loss {first:.5} -> {last:.5}");
    Ok(())
}

#[test]
fn a_mirror_loss_needs_the_locomotion_layout() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let config = small_config(1.0);
    let envs = (0..2)
        .map(|k| LocomotionEnv::new(&model, config.env.clone(), k))
        .collect::<Result<Vec<_>, _>>()?;
    let dims = EnvDims {
        actor: 12,
        critic: 48,
        action: 10,
    };
    match Trainer::new(config.ppo.clone(), dims, envs) {
        Err(PolicyError::InvalidTrainConfig(message)) => {
            assert!(message.contains("mirror_coef"), "{message}")
        }
        Err(other) => panic!("expected InvalidTrainConfig, got {other}"),
        Ok(_) => panic!("a 12-value observation has no mirror"),
    }
    let negative = LocomotionTrainConfig {
        ppo: PpoConfig {
            mirror_coef: -1.0,
            ..config.ppo
        },
        ..config
    };
    assert!(matches!(
        locomotion_trainer(&model, &negative),
        Err(PolicyError::InvalidTrainConfig(_))
    ));
    Ok(())
}

/// `mirror_averaged` in `policy.json`: the action is `(pi(o) + mirror pi(mirror o)) / 2`, so a
/// robot and its mirror image, driven step by step from mirrored observations, get mirrored
/// setpoints; the plain policy does not.
#[test]
fn a_mirror_averaged_policy_acts_symmetrically() -> anyhow::Result<()> {
    use ilc_policy::{GruPolicy, LocomotionPolicy, VelocityCommand};
    let model = CassieModel::embedded()?;
    let config = common::small_config();
    let mut trainer = locomotion_trainer(&model, &config)?;
    trainer.iterate()?;
    let dir = std::env::temp_dir().join(format!("ilc_mirror_averaged_{}", std::process::id()));
    let mut policy_config = ilc_policy::train::locomotion_policy_config(
        &model,
        &config,
        trainer.actor_normalizer(),
        "test".into(),
    );
    trainer.export_policy(&dir, &policy_config)?;
    let plain = GruPolicy::load(&dir)?;
    policy_config.mirror_averaged = true;
    let averaged = GruPolicy::from_tensors(
        policy_config,
        candle_core::safetensors::load(dir.join("policy.safetensors"), &Device::Cpu)?,
        "test",
    )?;
    let neutral = model.neutral_motor_positions();
    let offsets = |targets: &[f64; NUM_MOTORS]| -> Vec<f32> {
        targets
            .iter()
            .zip(&neutral)
            .map(|(t, n)| (t - n) as f32)
            .collect()
    };
    let mut asymmetry = Vec::new();
    for mut policy in [plain, averaged] {
        let mut sim = CassieSim::new(&model, SimConfig::nominal())?;
        let mut mirrored_sim = CassieSim::new(&model, SimConfig::nominal())?;
        sim.reset(0)?;
        mirrored_sim.reset(0)?;
        let command = VelocityCommand::new(0.3, 0.1, 0.1);
        let mirrored_command = VelocityCommand::new(0.3, -0.1, -0.1);
        let mut mirrored_policy = GruPolicy::from_tensors(
            policy.config().clone(),
            candle_core::safetensors::load(dir.join("policy.safetensors"), &Device::Cpu)?,
            "test",
        )?;
        policy.reset();
        let mut worst = 0.0f32;
        for tick in 0..5 {
            let phase = (tick as f64 * 0.02 / policy.clock_period()).rem_euclid(1.0);
            let targets = policy.act(sim.measured_state(), phase, &command)?;
            let mirrored_targets = mirrored_policy.act(
                mirrored_sim.measured_state(),
                (phase + 0.5).rem_euclid(1.0),
                &mirrored_command,
            )?;
            let expected = apply(&action_mirror(), &offsets(&targets));
            for (got, want) in offsets(&mirrored_targets).iter().zip(&expected) {
                worst = worst.max((got - want).abs());
            }
            sim.step(&targets)?;
            mirrored_sim.step(&mirrored_targets)?;
        }
        asymmetry.push(worst);
    }
    assert!(asymmetry[1] < 2e-3, "mirror-averaged: {asymmetry:?}");
    assert!(
        asymmetry[0] > 10.0 * asymmetry[1],
        "plain against averaged: {asymmetry:?}"
    );
    Ok(())
}

/// Training the mirror-averaged policy: the rollout samples around the averaged mean and the
/// update scores the actions under the same average (with a zero learning rate every ratio is 1,
/// which an update scoring them under the network's own mean would break), and the exported
/// `policy.json` acts with the average.
#[test]
fn training_the_mirror_averaged_policy_scores_what_it_sampled() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let mut config = small_config(0.0);
    config.ppo.mirror_averaged = true;
    config.ppo.learning_rate = 0.0;
    config.ppo.min_learning_rate = 0.0;
    config.ppo.max_learning_rate = 0.0;
    let mut trainer = locomotion_trainer(&model, &config)?;
    let stats = trainer.iterate()?;
    assert!(
        stats.approx_kl.abs() < 1e-6 && stats.clip_fraction == 0.0,
        "approx-KL {} and clip fraction {} at a zero learning rate",
        stats.approx_kl,
        stats.clip_fraction
    );
    let policy_config = ilc_policy::train::locomotion_policy_config(
        &model,
        &config,
        trainer.actor_normalizer(),
        "test".into(),
    );
    assert!(policy_config.mirror_averaged);
    Ok(())
}
