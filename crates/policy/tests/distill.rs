//! A small DAgger run: the imitation loss falls, the same seed gives the same run, the saved
//! student loads as a deployable `GruPolicy` that sees the teacher's ramped command and acts,
//! and resuming restores it exactly.

use ilc_policy::distill::{DistillConfig, Distiller};
use ilc_policy::{GruPolicy, LocomotionPolicy, PolicyConfig, VelocityCommand};
use ilc_sim::{CassieModel, CassieSim, RobotSim};

fn small() -> DistillConfig {
    DistillConfig {
        num_envs: 4,
        iterations: 3,
        ticks_per_iteration: 40,
        chunk_len: 20,
        batch_chunks: 4,
        updates_per_iteration: 15,
        hidden_dim: 32,
        ..DistillConfig::default()
    }
}

#[test]
fn dagger_learns_is_reproducible_and_round_trips() {
    let model = CassieModel::embedded().unwrap();
    let run = || {
        let mut distiller = Distiller::new(&model, small()).unwrap();
        let losses: Vec<f64> = (0..3).map(|_| distiller.iterate().unwrap().loss).collect();
        (distiller, losses)
    };
    let (distiller, losses) = run();
    let (_, twin) = run();
    assert_eq!(losses, twin, "same seed, same run");
    assert!(
        losses[2] < 0.7 * losses[0],
        "the imitation loss should fall: {losses:?}"
    );

    let dir = std::env::temp_dir().join(format!("ilc-distill-{}", std::process::id()));
    distiller.save(&dir, "test".into()).unwrap();
    let mut policy = GruPolicy::load(&dir).unwrap();
    let mut sim = CassieSim::new(&model, distiller.config().sim.clone()).unwrap();
    let state = sim.reset(3).unwrap().clone();
    let setpoints = policy
        .act(&state, 0.25, &VelocityCommand::new(0.5, 0.0, 0.0))
        .unwrap();
    assert!(setpoints.iter().all(|v| v.is_finite()));

    // The student's command input is the teacher's ramped reference: one tick after a step
    // command it acts as a ramp-less twin does on the first increment of the ramp.
    let ramp = distiller.config().teacher.command_ramp;
    assert_eq!(policy.config().command_ramp, Some(ramp));
    let tensors =
        candle_core::safetensors::load(dir.join("policy.safetensors"), &candle_core::Device::Cpu)
            .unwrap();
    let raw_config = PolicyConfig {
        command_ramp: None,
        ..policy.config().clone()
    };
    let mut raw = GruPolicy::from_tensors(raw_config, tensors, "test").unwrap();
    policy.reset();
    let increment = ramp.max_acceleration[0] / distiller.config().sim.control_rate_hz;
    assert_eq!(
        policy
            .act(&state, 0.25, &VelocityCommand::new(2.0, 0.0, 0.0))
            .unwrap(),
        raw.act(&state, 0.25, &VelocityCommand::new(increment, 0.0, 0.0))
            .unwrap()
    );

    let mut resumed = Distiller::new(&model, small()).unwrap();
    resumed.resume(&dir).unwrap();
    assert_eq!(resumed.iteration(), 3);
    let again = dir.join("again");
    resumed.save(&again, "test".into()).unwrap();
    let load = |d: &std::path::Path| {
        candle_core::safetensors::load(d.join("policy.safetensors"), &candle_core::Device::Cpu)
            .unwrap()
    };
    let (first, second) = (load(&dir), load(&again));
    assert_eq!(first.len(), second.len());
    for (name, tensor) in &first {
        let a = tensor.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let b = second[name]
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        assert_eq!(a, b, "resuming restores {name} exactly");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
