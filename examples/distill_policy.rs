//! Distils the footstep teacher into the GRU locomotion policy by DAgger.
//!
//! `cargo run --release --example distill_policy -- --config configs/distill.json --out runs/distill [--resume]`
//!
//! Writes into `--out`, after every iteration and each file atomically: the deployable policy
//! (`policy.safetensors` + `policy.json`), `distill.json` (progress, for `--resume`),
//! `learning_curve.csv` (one row per iteration) and `learning_curve.png`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Parser;
use ilc::plot::{Panel, Series, read_numeric_csv, stacked_panels};
use ilc_policy::distill::{DistillConfig, DistillStats, Distiller};
use ilc_sim::CassieModel;
use indicatif::{ProgressBar, ProgressStyle};

/// Distils the footstep teacher into the GRU locomotion policy by DAgger (resumable).
#[derive(Parser)]
struct Args {
    /// Run configuration (JSON, `DistillConfig`; absent fields keep their defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "runs/distill")]
    out: PathBuf,
    /// Continue from `--out`'s saved student.
    #[arg(long)]
    resume: bool,
}

const HEADER: &str = "iteration,samples,teacher_probability,chunks,loss,student_ticks,student_falls,teacher_ticks,teacher_falls,wall_seconds";

fn row(s: &DistillStats) -> String {
    format!(
        "{},{},{:.4},{},{:.6},{},{},{},{},{:.2}",
        s.iteration,
        s.samples,
        s.teacher_probability,
        s.chunks,
        s.loss,
        s.student_ticks,
        s.student_falls,
        s.teacher_ticks,
        s.teacher_falls,
        s.wall_seconds
    )
}

fn plot_curve(csv: &Path, png: &Path) -> anyhow::Result<()> {
    let rows = read_numeric_csv(csv)?;
    let points = |f: &dyn Fn(&[f64]) -> f64| -> Vec<(f64, f64)> {
        rows.iter()
            .map(|r| (r[1] / 1e3, f(r)))
            .filter(|(_, v)| v.is_finite())
            .collect()
    };
    let falls_per_minute = |ticks: usize, falls: usize| {
        move |r: &[f64]| {
            if r[ticks] > 0.0 {
                r[falls] / (r[ticks] * 0.02 / 60.0)
            } else {
                f64::NAN
            }
        }
    };
    stacked_panels(
        png,
        "GRU policy distilled from the footstep teacher (DAgger)",
        "samples (thousands)",
        &[
            Panel {
                y_label: "imitation MSE (rad²)",
                series: vec![Series {
                    label: "loss",
                    points: points(&|r| r[4]),
                }],
            },
            Panel {
                y_label: "falls per robot-minute",
                series: vec![
                    Series {
                        label: "student driving",
                        points: points(&falls_per_minute(5, 6)),
                    },
                    Series {
                        label: "teacher driving",
                        points: points(&falls_per_minute(7, 8)),
                    },
                ],
            },
        ],
    )
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config: DistillConfig =
        ilc::config_or_default(args.config.as_deref(), "a distillation config")?;
    let model = CassieModel::embedded()?;
    let mut distiller = Distiller::new(&model, config)?;
    let csv = args.out.join("learning_curve.csv");
    if args.resume {
        distiller
            .resume(&args.out)
            .with_context(|| format!("resuming from {}", args.out.display()))?;
    } else {
        std::fs::create_dir_all(&args.out)?;
        std::fs::write(&csv, format!("{HEADER}\n"))?;
    }
    let total = distiller.config().iterations;
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] iteration {pos}/{len} ({eta}) {msg}",
    )?);
    bar.set_position(distiller.iteration() as u64);
    let started = std::time::Instant::now();
    while distiller.iteration() < total {
        let stats = distiller.iterate()?;
        let mut file = std::fs::OpenOptions::new().append(true).open(&csv)?;
        writeln!(file, "{}", row(&stats))?;
        let provenance = format!(
            "DAgger distillation of the footstep teacher: `cargo run --release --example distill_policy -- {}`; iteration {}, {} samples, loss {:.5}",
            std::env::args().skip(1).collect::<Vec<_>>().join(" "),
            stats.iteration + 1,
            stats.samples,
            stats.loss
        );
        distiller.save(&args.out, provenance)?;
        bar.set_message(format!(
            "loss {:.5}, student falls {}/{} ticks, teacher p {:.2}",
            stats.loss, stats.student_falls, stats.student_ticks, stats.teacher_probability
        ));
        bar.inc(1);
    }
    bar.finish();
    plot_curve(&csv, &args.out.join("learning_curve.png"))?;
    println!(
        "distilled {} iterations in {:.0} s; policy in {}",
        distiller.iteration(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
