//! Checkpoint and policy round trips, and clear errors for corrupt or misshapen weights.

use ilc_policy::command::CommandRamp;
use ilc_policy::env::LocomotionEnv;
use ilc_policy::train::{
    LocomotionTrainConfig, PpoConfig, locomotion_policy_config, locomotion_trainer,
};
use ilc_policy::{GruPolicy, LocomotionPolicy, PolicyError, VelocityCommand};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

mod common;
use common::small_config;

#[test]
fn exported_policy_reloads_and_acts_identically() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let config = small_config();
    let mut trainer = locomotion_trainer(&model, &config)?;
    let stats = trainer.iterate()?;
    assert!(
        stats.forward_velocity_slope.is_finite(),
        "the robots were given different forward commands: {}",
        stats.forward_velocity_slope
    );
    let dir = tempdir("policy_roundtrip");
    let policy_config =
        locomotion_policy_config(&model, &config, trainer.actor_normalizer(), "test".into());
    trainer.export_policy(&dir, &policy_config)?;
    trainer.save_checkpoint(&dir)?;

    let mut a = GruPolicy::load(&dir)?;
    let mut b = GruPolicy::load(&dir)?;
    let mut sim = CassieSim::new(&model, SimConfig::nominal())?;
    let command = VelocityCommand::new(0.8, 0.0, 0.0);
    for _ in 0..5 {
        let phase = a.config().phase_at(sim.state().time);
        let ta = a.act(sim.measured_state(), phase, &command)?;
        let tb = b.act(sim.measured_state(), phase, &command)?;
        assert_eq!(ta, tb);
        sim.step(&ta)?;
    }
    // A resumed trainer restores progress and weights.
    let mut resumed = locomotion_trainer(&model, &config)?;
    resumed.load_checkpoint(&dir)?;
    assert_eq!(resumed.progress(), trainer.progress());
    assert_eq!(
        resumed.actor_tensors()?.len(),
        trainer.actor_tensors()?.len()
    );
    Ok(())
}

#[test]
fn a_run_initialised_from_a_policy_starts_from_its_actor_and_keeps_its_normaliser()
-> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let mut config = small_config();
    config.env.command_ramp = Some(CommandRamp {
        limits: ((-1.0, 1.5), 0.35, 0.4),
        max_acceleration: [0.5, 0.5, 0.5],
    });
    let mut source = locomotion_trainer(&model, &config)?;
    source.iterate()?;
    let dir = tempdir("policy_init");
    let policy_config =
        locomotion_policy_config(&model, &config, source.actor_normalizer(), "test".into());
    assert_eq!(policy_config.command_ramp, config.env.command_ramp);
    source.export_policy(&dir, &policy_config)?;

    let mut fine_tune = config.clone();
    fine_tune.init_policy = Some(dir.clone());
    fine_tune.ppo.seed = 7;
    fine_tune.ppo.critic_warmup_iterations = 1;
    fine_tune.ppo.critic_learning_rate = Some(1e-3);
    let mut trainer = locomotion_trainer(&model, &fine_tune)?;
    let expected = source.actor_tensors()?;
    // As stored (a JSON round trip may change the last bit of a float).
    let stored = ilc_policy::PolicyConfig::load(&dir.join("policy.json"))?.normalizer;
    let same_actor = |trainer: &ilc_policy::train::Trainer<_>| -> anyhow::Result<bool> {
        let got = trainer.actor_tensors()?;
        for (name, tensor) in &expected {
            let diff = (got[name].clone() - tensor)?
                .abs()?
                .max_all()?
                .to_scalar::<f32>()?;
            if diff != 0.0 {
                return Ok(false);
            }
        }
        Ok(true)
    };
    assert!(same_actor(&trainer)?, "the actor starts as the policy's");
    assert_eq!(trainer.actor_normalizer(), &stored);
    trainer.iterate()?;
    assert!(same_actor(&trainer)?, "the critic warm-up leaves the actor");
    assert_eq!(trainer.actor_normalizer(), &stored);
    trainer.iterate()?;
    assert!(!same_actor(&trainer)?, "after the warm-up the actor learns");
    assert_eq!(
        trainer.actor_normalizer(),
        &stored,
        "the normaliser stays frozen"
    );

    let mut widened = fine_tune.clone();
    widened.env.command_ramp = Some(CommandRamp {
        limits: ((-1.0, 2.0), 0.35, 0.4),
        max_acceleration: [0.5, 0.5, 0.5],
    });
    assert!(
        locomotion_trainer(&model, &widened).is_ok(),
        "the ramp's limits may be widened"
    );
    let mut faster = fine_tune.clone();
    faster.env.command_ramp = Some(CommandRamp {
        limits: ((-1.0, 1.5), 0.35, 0.4),
        max_acceleration: [1.0, 0.5, 0.5],
    });
    let mut absent = fine_tune.clone();
    absent.env.command_ramp = None;
    for mismatched in [faster, absent] {
        match locomotion_trainer(&model, &mismatched) {
            Err(PolicyError::InvalidTrainConfig(message)) => {
                assert!(message.contains("command_ramp"), "{message}");
            }
            other => panic!("expected a config error, got {:?}", other.err()),
        }
    }
    Ok(())
}

#[test]
fn the_environment_tracks_its_command_through_the_ramp() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let mut config = small_config().env;
    config.command_interval = [0.2, 0.2];
    config.command_ramp = Some(CommandRamp {
        limits: ((-1.0, 1.5), 0.35, 0.4),
        max_acceleration: [0.5, 0.5, 0.5],
    });
    let mut env = LocomotionEnv::new(&model, config, 3)?;
    let bound = 0.5 / 50.0 + 1e-12;
    let mut previous = VelocityCommand::STOP;
    let mut lagged = false;
    for _ in 0..50 {
        let reference = env.tracked_command();
        for (now, before) in [
            (reference.x_velocity, previous.x_velocity),
            (reference.y_velocity, previous.y_velocity),
            (reference.turn_rate, previous.turn_rate),
        ] {
            assert!(
                (now - before).abs() <= bound,
                "{previous:?} -> {reference:?}"
            );
        }
        lagged |= reference != env.command();
        previous = reference;
        let outcome = env.step(&[0.0; 10])?;
        if outcome.done {
            previous = VelocityCommand::STOP;
        }
    }
    assert!(lagged, "the reference never differed from the command");
    Ok(())
}

#[test]
fn corrupt_missing_and_misshapen_weights_are_typed_errors() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let config = small_config();
    let trainer = locomotion_trainer(&model, &config)?;
    let dir = tempdir("policy_errors");
    let policy_config =
        locomotion_policy_config(&model, &config, trainer.actor_normalizer(), "test".into());
    trainer.export_policy(&dir, &policy_config)?;

    assert!(matches!(
        GruPolicy::load(&dir.join("nowhere")),
        Err(PolicyError::Io { .. })
    ));

    let mut wrong = policy_config.clone();
    wrong.hidden_dim = 9;
    std::fs::write(dir.join("policy.json"), serde_json::to_string(&wrong)?)?;
    match GruPolicy::load(&dir) {
        Err(PolicyError::Shape { name, expected, .. }) => {
            assert_eq!(name, "actor.gru0.weight_ih_l0");
            assert_eq!(expected, vec![27, 43]);
        }
        other => panic!("expected a shape error, got {:?}", other.err()),
    }
    std::fs::write(
        dir.join("policy.json"),
        serde_json::to_string(&policy_config)?,
    )?;
    std::fs::write(dir.join("policy.safetensors"), b"not safetensors")?;
    assert!(matches!(
        GruPolicy::load(&dir),
        Err(PolicyError::Weights { .. })
    ));
    std::fs::write(dir.join("policy.json"), b"{ not json")?;
    assert!(matches!(
        GruPolicy::load(&dir),
        Err(PolicyError::Config { .. })
    ));
    Ok(())
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("ilc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Every training configuration, policy and checkpoint the repository ships loads with its
/// fields checked, and a misspelt field is an error that names it (not a silently ignored
/// setting).
#[test]
fn shipped_configs_load_and_a_misspelt_field_is_named() -> anyhow::Result<()> {
    use anyhow::Context;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let read = |path: &std::path::Path| {
        std::fs::read_to_string(path).with_context(|| path.display().to_string())
    };
    let mut train_configs: Vec<std::path::PathBuf> = std::fs::read_dir(root.join("configs"))?
        .map(|entry| entry.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    train_configs.retain(|p| {
        p.extension().is_some_and(|e| e == "json")
            && p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("policy"))
    });
    // Every shipped policy folder (`assets/policy` and its subfolders with a `policy.json`) and
    // every checkpoint folder beside them (`training/`).
    let policy_root = root.join("assets/policy");
    let mut folders = vec![policy_root.clone()];
    for entry in std::fs::read_dir(&policy_root)? {
        let path = entry?.path();
        if path.is_dir() {
            folders.push(path);
        }
    }
    let (mut policies, mut checkpoints) = (0, 0);
    for folder in &folders {
        if folder.join("policy.json").exists() {
            GruPolicy::load(folder).with_context(|| folder.display().to_string())?;
            policies += 1;
        }
        let training = folder.join("training");
        if training.join("checkpoint.json").exists() {
            train_configs.push(training.join("config.json"));
            let checkpoint: serde_json::Value =
                serde_json::from_str(&read(&training.join("checkpoint.json"))?)?;
            serde_json::from_value::<PpoConfig>(checkpoint["config"].clone())
                .with_context(|| format!("{}/checkpoint.json", training.display()))?;
            checkpoints += 1;
        }
    }
    assert!(
        policies >= 4 && checkpoints >= 4,
        "{policies} policies, {checkpoints} checkpoints"
    );
    assert!(train_configs.len() >= 8, "{train_configs:?}");
    for path in &train_configs {
        serde_json::from_str::<LocomotionTrainConfig>(&read(path)?)
            .with_context(|| path.display().to_string())?;
    }
    let misspelt = r#"{"env": {"reward": {"stride_velocity_trackin": 0.3}}}"#;
    let message = serde_json::from_str::<LocomotionTrainConfig>(misspelt)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(message.contains("stride_velocity_trackin"), "{message:?}");
    Ok(())
}
