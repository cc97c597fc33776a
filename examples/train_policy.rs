//! Trains the GRU locomotion policy with recurrent PPO.
//!
//! `cargo run --release --example train_policy -- --config configs/policy.json --out runs/policy [--resume]`
//!
//! Writes into `--out`: `learning_curve.csv` (one row per iteration, every reward term and the
//! PPO health numbers), `learning_curve.png`, `checkpoint.{safetensors,json}` (atomic, every
//! `checkpoint_minutes`), and the deployable `policy/` (policy.safetensors + policy.json).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use ilc::plot::{Panel, Series, stacked_panels};
use ilc_policy::train::{
    IterationStats, LocomotionTrainConfig, locomotion_policy_config, locomotion_trainer,
};
use ilc_sim::CassieModel;
use indicatif::{ProgressBar, ProgressStyle};

/// Trains the GRU locomotion policy by recurrent PPO (resumable).
#[derive(Parser)]
struct Args {
    /// Training configuration (JSON, `LocomotionTrainConfig`); defaults when absent.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "runs/policy")]
    out: PathBuf,
    /// Continue from `--out`'s checkpoint.
    #[arg(long)]
    resume: bool,
    /// Stop after this many iterations of this run (for short experiments).
    #[arg(long)]
    max_iterations: Option<u64>,
}

fn plot_curve(csv: &std::path::Path, png: &std::path::Path) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(csv)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    // Episode figures exist only for iterations in which an episode ended.
    let episodes = col("episodes");
    let series = |name: &'static str| Series {
        label: name,
        points: col(name).map_or_else(Vec::new, |c| {
            rows.iter()
                .filter(|r| {
                    !name.starts_with("mean_episode") || episodes.is_some_and(|e| r[e] > 0.0)
                })
                .filter_map(|r| Some((r[1] / 1e6, *r.get(c)?)))
                .filter(|(_, v)| v.is_finite())
                .collect()
        }),
    };
    let mut panels = vec![
        Panel {
            y_label: "reward per tick",
            series: vec![series("mean_reward")],
        },
        Panel {
            y_label: "episode length (ticks)",
            series: vec![series("mean_episode_length")],
        },
        Panel {
            y_label: "reward terms, forward-velocity slope",
            series: vec![
                series("velocity_tracking"),
                series("turn_rate_tracking"),
                series("swing_foot_velocity"),
                series("forward_velocity_slope"),
                series("orientation"),
                series("swing_foot_force"),
                series("stance_foot_speed"),
                series("stride_velocity_tracking"),
                series("stride_turn_rate_tracking"),
            ],
        },
    ];
    let mirror = series("mirror_loss");
    if mirror.points.iter().any(|&(_, v)| v > 0.0) {
        panels.push(Panel {
            y_label: "mirror-symmetry loss (rad^2)",
            series: vec![mirror],
        });
    }
    stacked_panels(
        png,
        "GRU locomotion policy: PPO learning curve",
        "samples (millions)",
        &panels,
    )
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config: LocomotionTrainConfig =
        ilc::config_or_default(args.config.as_deref(), "a locomotion training config")?;
    std::fs::create_dir_all(&args.out)?;
    let model = CassieModel::embedded()?;
    let mut trainer = locomotion_trainer(&model, &config)?;
    let csv_path = args.out.join("learning_curve.csv");
    let mut resumed_at = None;
    if args.resume {
        trainer
            .load_checkpoint(&args.out)
            .context("resuming: no usable checkpoint in --out")?;
        resumed_at = Some(trainer.progress().iteration);
        // Rows written after the checkpoint by the interrupted run are redone: drop them.
        // Rows of an earlier configuration are re-laid under the current header by column name
        // (a term that did not exist then is left empty).
        let done = trainer.progress().iteration;
        let text = std::fs::read_to_string(&csv_path).unwrap_or_default();
        let mut lines = text.lines();
        let old_header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let header = IterationStats::csv_header();
        let mut kept = vec![header.clone()];
        for line in lines {
            let fields: Vec<&str> = line.split(',').collect();
            if fields[0].parse::<u64>().is_ok_and(|i| i <= done) {
                let by_name = |name: &str| {
                    old_header
                        .iter()
                        .position(|h| *h == name)
                        .and_then(|c| fields.get(c).copied())
                        .unwrap_or("")
                };
                kept.push(header.split(',').map(by_name).collect::<Vec<_>>().join(","));
            }
        }
        std::fs::write(&csv_path, kept.join("\n") + "\n")?;
    } else {
        std::fs::write(&csv_path, format!("{}\n", IterationStats::csv_header()))?;
    }
    // The configuration in effect from this (re)start on.
    std::fs::write(
        args.out.join("config.json"),
        serde_json::to_string_pretty(&config)?,
    )?;
    let mut csv = std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(&csv_path)?;
    let bar = ProgressBar::new(config.total_samples);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {human_pos}/{human_len} samples ({eta}) {msg}",
    )?);
    bar.set_position(trainer.progress().samples);
    let mut last_checkpoint = std::time::Instant::now();
    let mut iterations = 0;
    while trainer.progress().samples < config.total_samples
        && args.max_iterations.is_none_or(|m| iterations < m)
    {
        let stats = trainer.iterate()?;
        iterations += 1;
        writeln!(csv, "{}", stats.csv_row(trainer.progress()))?;
        csv.flush()?;
        bar.set_position(trainer.progress().samples);
        bar.set_message(format!(
            "{:.0} samples/s reward {:.3} ep_len {:.0} kl {:.4} ev {:.2}",
            stats.samples as f64 / (stats.rollout_seconds + stats.update_seconds),
            stats.mean_reward,
            stats.mean_episode_length,
            stats.approx_kl,
            stats.explained_variance
        ));
        let done = trainer.progress().samples >= config.total_samples
            || args.max_iterations.is_some_and(|m| iterations >= m);
        if done || last_checkpoint.elapsed().as_secs_f64() > 60.0 * config.checkpoint_minutes {
            trainer.save_checkpoint(&args.out)?;
            let p = trainer.progress();
            let provenance = format!(
                "train_policy, config {}, iteration {}, {} samples, {:.0} s wall, seed {}{}{}",
                args.config
                    .as_ref()
                    .map_or("default".into(), |c| c.display().to_string()),
                p.iteration,
                p.samples,
                p.wall_seconds,
                config.ppo.seed,
                config
                    .init_policy
                    .as_ref()
                    .map_or(String::new(), |dir| format!(
                        ", actor initialised from {}",
                        dir.display()
                    )),
                resumed_at.map_or(String::new(), |iteration| format!(
                    ", this configuration from the checkpoint of iteration {iteration}"
                ))
            );
            let policy_config =
                locomotion_policy_config(&model, &config, trainer.actor_normalizer(), provenance);
            trainer.export_policy(&args.out.join("policy"), &policy_config)?;
            plot_curve(&csv_path, &args.out.join("learning_curve.png"))?;
            bar.println(format!(
                "checkpoint at {} samples -> {}",
                p.samples,
                args.out.display()
            ));
            last_checkpoint = std::time::Instant::now();
        }
    }
    bar.finish();
    Ok(())
}
