//! The main job (interim, until the language stack lands): the shipped locomotion policy drives
//! the simulated Cassie closed-loop through a scripted sequence of velocity commands, and the run
//! is printed and plotted (commanded vs measured velocities, pelvis height), and the robot itself
//! is recorded headless (no OpenGL) from a tracking camera into `robot.gif`.
//!
//! `cargo run --release --example demo [-- --policy assets/policy --out runs/demo --seed 7]`

use std::path::PathBuf;

use clap::Parser;
use ilc::plot::{Panel, Series, stacked_panels};
use ilc::render::write_gif;
use ilc_policy::evaluation::run_schedule;
use ilc_policy::{GruPolicy, VelocityCommand};
use ilc_sim::{CassieModel, CassieSim, RobotSim};

#[derive(Parser)]
struct Args {
    /// Folder with policy.safetensors and policy.json.
    #[arg(long, default_value = "assets/policy")]
    policy: PathBuf,
    /// Output folder (timeline.json, plot.png).
    #[arg(long, default_value = "runs/demo")]
    out: PathBuf,
    /// Seed of the randomised start and dynamics.
    #[arg(long, default_value_t = 7)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut policy = GruPolicy::load(&args.policy)?;
    let mut sim_config = policy.config().sim.clone();
    sim_config.physics_rate_hz = 2000.0;
    let model = CassieModel::embedded()?;
    let mut sim = CassieSim::new(&model, sim_config)?;
    let schedule = [
        (0.0, "stop", VelocityCommand::new(0.0, 0.0, 0.0)),
        (2.0, "walk_forward", VelocityCommand::new(0.8, 0.0, 0.0)),
        (5.0, "turn_left", VelocityCommand::new(0.0, 0.0, 0.2)),
        (8.0, "step_right", VelocityCommand::new(0.0, -0.25, 0.0)),
        (11.0, "walk_backward", VelocityCommand::new(-0.8, 0.0, 0.0)),
        (14.0, "stop", VelocityCommand::new(0.0, 0.0, 0.0)),
    ];
    let seconds = 16.0;
    let commands: Vec<(f64, VelocityCommand)> = schedule.iter().map(|(t, _, c)| (*t, *c)).collect();
    let mut frames = Vec::new();
    let mut record_frame = |sim: &CassieSim| {
        let state = sim.state();
        if state.tick.is_multiple_of(2) {
            let caption = format!(
                "t = {:.1} s  vx = {:+.2} m/s",
                state.time, state.pelvis_linear_velocity_heading_frame[0]
            );
            frames.push((sim.shapes(), state.pelvis_position_world, caption));
        }
    };
    let (fall_time, _, trajectory) = run_schedule(
        &mut sim,
        &mut policy,
        args.seed,
        &commands,
        seconds,
        true,
        Some(&mut record_frame),
    )?;

    std::fs::create_dir_all(&args.out)?;
    let timeline = serde_json::json!({
        "policy": args.policy.display().to_string(),
        "provenance": policy.config().provenance,
        "seed": args.seed,
        "fell": fall_time.is_some(),
        "fall_time": fall_time,
        "commands": schedule.iter().map(|(t, name, c)| serde_json::json!({"time": t, "primitive": name, "command": c})).collect::<Vec<_>>(),
        "ticks": trajectory,
    });
    let timeline_path = args.out.join("timeline.json");
    std::fs::write(&timeline_path, serde_json::to_string_pretty(&timeline)?)?;
    let pts = |f: fn(&ilc_policy::evaluation::TrajectoryRow) -> f64| {
        trajectory.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>()
    };
    let plot_path = args.out.join("plot.png");
    stacked_panels(
        &plot_path,
        "Cassie closed loop: commanded vs measured",
        "time (s)",
        &[
            Panel {
                y_label: "x-velocity (m/s)",
                series: vec![
                    Series {
                        label: "commanded",
                        points: pts(|r| r.cmd_vx),
                    },
                    Series {
                        label: "measured",
                        points: pts(|r| r.vx),
                    },
                ],
            },
            Panel {
                y_label: "y-velocity (m/s)",
                series: vec![
                    Series {
                        label: "commanded",
                        points: pts(|r| r.cmd_vy),
                    },
                    Series {
                        label: "measured",
                        points: pts(|r| r.vy),
                    },
                ],
            },
            Panel {
                y_label: "turn-rate (rad/s)",
                series: vec![
                    Series {
                        label: "commanded",
                        points: pts(|r| r.cmd_yaw),
                    },
                    Series {
                        label: "measured",
                        points: pts(|r| r.yaw_rate),
                    },
                ],
            },
            Panel {
                y_label: "pelvis height (m)",
                series: vec![Series {
                    label: "z",
                    points: pts(|r| r.z),
                }],
            },
        ],
    )?;
    let gif_path = args.out.join("robot.gif");
    write_gif(&gif_path, &frames, 40)?;
    for (t, name, _) in &schedule {
        println!("{t:>5.1} s  {name}");
    }
    match fall_time {
        Some(t) => println!(
            "the robot fell at {t:.2} s (policy: {})",
            policy.config().provenance
        ),
        None => println!("the robot stayed up for {seconds} s"),
    }
    println!(
        "timeline: {}\nplot:     {}\nrobot:    {} (25 frames/s, tracking camera)",
        timeline_path.display(),
        plot_path.display(),
        gif_path.display()
    );
    Ok(())
}
