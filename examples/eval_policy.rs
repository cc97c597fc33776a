//! Acceptance evaluation of a locomotion policy at the paper's rates (50 Hz policy, 2 kHz PD),
//! under dynamics randomisation, from randomised starts.
//!
//! `cargo run --release --example eval_policy -- --json eval.json [--episodes 100] [--trajectories DIR]`

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use clap::Parser;
use ilc::stack::DEFAULT_POLICY;
use ilc_policy::LocomotionPolicy;
use ilc_policy::PolicyConfig;
use ilc_policy::command::PRIMITIVES;
use ilc_policy::evaluation::{
    EpisodeKind, EpisodeSpec, load_gru, run_episodes, summarize_primitive,
};
use ilc_policy::footstep::{FootstepConfig, FootstepController};
use ilc_policy::odometry::{OdometryErrorSums, WithLegOdometry};
use ilc_sim::CassieModel;
use indicatif::{ProgressBar, ProgressStyle};

/// Acceptance evaluation of a locomotion policy (or the footstep teacher) on the eight primitives
/// and random switching.
#[derive(Parser)]
struct Args {
    /// Folder with policy.safetensors and policy.json.
    #[arg(long, default_value = DEFAULT_POLICY)]
    policy: PathBuf,
    /// Where to write the figures (JSON).
    #[arg(long)]
    json: PathBuf,
    /// Episodes per primitive and of switching.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Write one CSV per episode into this folder.
    #[arg(long)]
    trajectories: Option<PathBuf>,
    /// Seed of every episode.
    #[arg(long, default_value_t = 2024)]
    seed: u64,
    /// Threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Physics rate (Hz): the paper's 2 kHz by default; the policy's training rate (e.g. 1000)
    /// separates its own quality from the effect of the deployment rate.
    #[arg(long, default_value_t = 2000.0)]
    physics_hz: f64,
    /// Evaluate the model-based footstep controller (the distillation teacher) instead of a
    /// policy; the simulator configuration is still read from `--policy`'s policy.json.
    #[arg(long)]
    teacher: bool,
    /// JSON file with the teacher's gains (`FootstepConfig`; absent fields keep their defaults).
    #[arg(long, requires = "teacher")]
    teacher_config: Option<PathBuf>,
    /// Evaluate only these episode kinds (primitive ids and `switch`, comma-separated); the
    /// others are left out of the run and of the report. Default: all.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// The policy observes the pelvis velocity estimated by leg odometry (stance-leg kinematics,
    /// gyro and orientation; `ilc_policy::odometry`) instead of the simulator's true value; the
    /// JSON then reports the estimate's error (`odometry`).
    #[arg(long, conflicts_with = "teacher")]
    leg_odometry: bool,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(args.episodes > 0, "--episodes must be at least 1");
    let policy_config = PolicyConfig::load(&args.policy.join("policy.json"))?;
    let mut sim_config = policy_config.sim.clone();
    sim_config.physics_rate_hz = args.physics_hz;
    sim_config.control_rate_hz = 50.0;
    let model = CassieModel::embedded()?;
    let teacher_config: FootstepConfig = ilc::config_or_default(
        args.teacher_config.as_deref(),
        "a footstep controller config",
    )?;
    for name in &args.only {
        anyhow::ensure!(
            name == "switch" || PRIMITIVES.iter().any(|(id, _)| id == name),
            "--only names an unknown episode kind {name:?}: use primitive ids ({}) or switch",
            PRIMITIVES.map(|(id, _)| id).join(", ")
        );
    }
    let selected = |name: &str| args.only.is_empty() || args.only.iter().any(|n| n == name);
    let mut specs = Vec::new();
    for (p, (name, _)) in PRIMITIVES.iter().enumerate() {
        if !selected(name) {
            continue;
        }
        for k in 0..args.episodes {
            specs.push(EpisodeSpec {
                kind: EpisodeKind::Primitive(p),
                seed: args.seed.wrapping_add((p as u64) << 32 | k as u64),
                seconds: 10.0,
            });
        }
    }
    for k in 0..if selected("switch") { args.episodes } else { 0 } {
        specs.push(EpisodeSpec {
            kind: EpisodeKind::Switching,
            seed: args.seed.wrapping_add(99 << 32 | k as u64),
            seconds: 20.0,
        });
    }
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let bar = ProgressBar::new(specs.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} episodes ({eta})",
    )?);
    let started = std::time::Instant::now();
    let odometry_errors = Arc::new(OdometryErrorSums::default());
    let results = run_episodes(
        &model,
        &sim_config,
        &|| -> Result<Box<dyn LocomotionPolicy>, ilc_policy::PolicyError> {
            if args.teacher {
                Ok(Box::new(FootstepController::new(
                    teacher_config.clone(),
                    model.neutral_motor_positions(),
                )))
            } else if args.leg_odometry {
                Ok(Box::new(WithLegOdometry::new(
                    load_gru(&args.policy)?,
                    &model,
                    odometry_errors.clone(),
                )))
            } else {
                load_gru(&args.policy)
            }
        },
        &specs,
        threads,
        args.trajectories.is_some(),
        &|| bar.inc(1),
    )?;
    bar.finish();

    let primitives: Vec<_> = (0..PRIMITIVES.len())
        .filter(|&p| selected(PRIMITIVES[p].0))
        .map(|p| {
            let mine: Vec<_> = results
                .iter()
                .filter(|r| r.spec.kind == EpisodeKind::Primitive(p))
                .collect();
            summarize_primitive(p, &mine)
        })
        .collect();
    let switching: Vec<_> = results
        .iter()
        .filter(|r| r.spec.kind == EpisodeKind::Switching)
        .collect();
    let switching_survival = (!switching.is_empty()).then(|| {
        switching.iter().filter(|r| r.fall_time.is_none()).count() as f64 / switching.len() as f64
    });
    if let Some(dir) = &args.trajectories {
        std::fs::create_dir_all(dir)?;
        let mut counters = vec![0usize; PRIMITIVES.len() + 1];
        for r in &results {
            let (name, slot) = match r.spec.kind {
                EpisodeKind::Primitive(p) => (PRIMITIVES[p].0, p),
                EpisodeKind::Switching => ("switch", PRIMITIVES.len()),
            };
            let path = dir.join(format!("{name}_{}.csv", counters[slot]));
            counters[slot] += 1;
            let mut w = String::from("t,cmd_vx,cmd_vy,cmd_yaw,x,y,z,heading,vx,vy,yaw_rate,fell\n");
            for row in &r.trajectory {
                w.push_str(&format!(
                    "{:.3},{},{},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{}\n",
                    row.t,
                    row.cmd_vx,
                    row.cmd_vy,
                    row.cmd_yaw,
                    row.x,
                    row.y,
                    row.z,
                    row.heading,
                    row.vx,
                    row.vy,
                    row.yaw_rate,
                    row.fell
                ));
            }
            std::fs::write(&path, w).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let report = serde_json::json!({
        "policy": args.policy.display().to_string(),
        "provenance": policy_config.provenance,
        "episodes_per_primitive": args.episodes,
        "seed": args.seed,
        "physics_rate_hz": sim_config.physics_rate_hz,
        "control_rate_hz": sim_config.control_rate_hz,
        "dynamics_randomization": sim_config.randomization.is_some(),
        "primitives": primitives,
        "switching": { "episodes": switching.len(), "survival_rate": switching_survival },
        "wall_seconds": started.elapsed().as_secs_f64(),
        "odometry": args.leg_odometry.then(|| odometry_errors.error()),
    });
    std::fs::write(&args.json, serde_json::to_string_pretty(&report)?)?;
    println!(
        "{:<14} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "primitive", "survival", "err_vx", "err_vy", "err_yaw", "mean_vx", "mean_vy", "mean_yaw"
    );
    for p in &primitives {
        println!(
            "{:<14} {:>8.1}% {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}",
            p.primitive,
            100.0 * p.survival_rate,
            p.x_velocity_error,
            p.y_velocity_error,
            p.turn_rate_error,
            p.mean_velocity[0],
            p.mean_velocity[1],
            p.mean_velocity[2]
        );
    }
    if let Some(survival) = switching_survival {
        println!(
            "switching survival {:.1}% over {} episodes",
            100.0 * survival,
            switching.len()
        );
    }
    if args.leg_odometry {
        let error = odometry_errors.error();
        println!(
            "leg odometry over {} ticks: rms error x {:.3} y {:.3} z {:.3} m/s, mean error x {:.3} y {:.3} z {:.3} m/s",
            error.ticks,
            error.rms[0],
            error.rms[1],
            error.rms[2],
            error.mean[0],
            error.mean[1],
            error.mean[2]
        );
    }
    println!("figures in {}", args.json.display());
    Ok(())
}
