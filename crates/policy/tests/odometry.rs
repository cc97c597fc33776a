//! Leg odometry against the simulator's true pelvis velocity, on the shipped policy's walk.

use ilc_policy::odometry::LegOdometry;
use ilc_policy::{GruPolicy, LocomotionPolicy, VelocityCommand};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

/// Walking forward at 0.8 m/s under the full randomisation and sensor noise: from the second
/// second on, the estimate is within 0.2 m/s (root mean square) of the true forward and
/// sideways velocity, and its mean is within 0.05 m/s of the true mean; an estimate that
/// ignored the legs (zero, or the last value held) would miss by about the speed itself.
#[test]
fn leg_odometry_tracks_the_true_pelvis_velocity() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut policy = GruPolicy::load(&root.join("assets/policy"))?;
    let mut sim = CassieSim::new(&model, SimConfig::default())?;
    sim.reset(3)?;
    policy.reset();
    let mut odometry = LegOdometry::new(&model);
    let command = VelocityCommand::new(0.8, 0.0, 0.0);
    let (mut squared, mut estimate_sum, mut truth_sum, mut ticks) =
        ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2], 0.0);
    for tick in 0..150 {
        let phase = (sim.state().time / policy.clock_period()).rem_euclid(1.0);
        let estimate = odometry.estimate(sim.measured_state());
        let truth = sim.state().pelvis_linear_velocity_heading_frame;
        if tick >= 50 {
            for k in 0..2 {
                squared[k] += (estimate[k] - truth[k]).powi(2);
                estimate_sum[k] += estimate[k];
                truth_sum[k] += truth[k];
            }
            ticks += 1.0;
        }
        let targets = policy.act(sim.measured_state(), phase, &command)?;
        anyhow::ensure!(!sim.step(&targets)?.fallen(), "fell at tick {tick}");
    }
    for k in 0..2 {
        let rms = (squared[k] / ticks).sqrt();
        let bias = (estimate_sum[k] - truth_sum[k]) / ticks;
        assert!(rms < 0.2, "axis {k}: rms error {rms:.3} m/s");
        assert!(bias.abs() < 0.05, "axis {k}: mean error {bias:.3} m/s");
    }
    assert!(
        truth_sum[0] / ticks > 0.4,
        "the robot walked: mean {:.2} m/s",
        truth_sum[0] / ticks
    );
    Ok(())
}
