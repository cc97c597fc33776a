//! Trains the behavior transformer on demonstrations from `generate_demos`.
//!
//! `cargo run --release --example train_behavior -- --demos runs/demos --out runs/behavior [--epochs 20]`
//!
//! Writes `accuracy.csv` and `accuracy.png` (per-epoch train and test accuracy, the paper's
//! Fig. 2b) and, after every epoch, `behavior.safetensors` + `behavior.json` (atomically).

use std::collections::HashMap;
use std::io::Write;
use std::path::PathBuf;

use clap::Parser;
use ilc::plot::{Panel, Series, stacked_panels};
use ilc_behavior::demonstrations::{Dataset, STATE_DIM};
use ilc_behavior::training::{BehaviorTrainConfig, BehaviorTrainer};
use ilc_behavior::transformer::BehaviorConfig;
use ilc_language::{CachedEmbedder, Device, Embedder, ModelSource};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
struct Args {
    /// Demonstrations folder.
    #[arg(long, default_value = "runs/demos")]
    demos: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "runs/behavior")]
    out: PathBuf,
    /// Epochs.
    #[arg(long, default_value_t = 20)]
    epochs: usize,
    /// Demonstrations per mini-batch.
    #[arg(long, default_value_t = 16)]
    batch_size: usize,
    /// Adam learning rate at the start.
    #[arg(long, default_value_t = 1e-4)]
    learning_rate: f64,
    /// Share of the learning rate left at the last epoch (it falls linearly; 1 = constant).
    #[arg(long, default_value_t = 1.0)]
    final_learning_rate_fraction: f64,
    /// Embedder: a local model folder or a hub id (default: the installed all-MiniLM-L6-v2).
    #[arg(long)]
    model: Option<String>,
    /// Seed of the split and batch order.
    #[arg(long, default_value_t = 3)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let dataset = Dataset::load(&args.demos)?;
    let source = match &args.model {
        Some(m) => ModelSource::parse(m)?,
        None => ModelSource::default_model()?,
    };
    let embedder = CachedEmbedder::in_memory(ilc_language::load(&source, &Device::Cpu)?);
    let mut texts: Vec<&str> = dataset
        .index
        .demos
        .iter()
        .map(|d| d.instruction.as_str())
        .collect();
    texts.sort_unstable();
    texts.dedup();
    let vectors = embedder.embed_batch(&texts)?;
    let embeddings: HashMap<String, Vec<f32>> =
        texts.iter().map(|t| t.to_string()).zip(vectors).collect();
    let demos = dataset.index.demos.len();
    let policy = dataset.index.policy.clone();
    let model = BehaviorConfig::paper(embedder.dim(), embedder.model_id(), STATE_DIM);
    let config = BehaviorTrainConfig {
        seed: args.seed,
        epochs: args.epochs,
        batch_size: args.batch_size,
        learning_rate: args.learning_rate,
        final_learning_rate_fraction: args.final_learning_rate_fraction,
        ..BehaviorTrainConfig::default()
    };
    let mut trainer = BehaviorTrainer::new(config, model, dataset, embeddings)?;
    let (train, test) = trainer.split_sizes();
    std::fs::create_dir_all(&args.out)?;
    let csv_path = args.out.join("accuracy.csv");
    let mut csv = std::fs::File::create(&csv_path)?;
    writeln!(csv, "epoch,train_loss,train_accuracy,test_accuracy,seconds")?;
    let bar = ProgressBar::new(args.epochs as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] epoch {pos}/{len} ({eta}) {msg}",
    )?);
    let mut curve = Vec::new();
    for _ in 0..args.epochs {
        let stats = trainer.epoch()?;
        writeln!(
            csv,
            "{},{:.5},{:.5},{:.5},{:.1}",
            stats.epoch, stats.train_loss, stats.train_accuracy, stats.test_accuracy, stats.seconds
        )?;
        csv.flush()?;
        bar.inc(1);
        bar.set_message(format!(
            "loss {:.4} train {:.3} test {:.3}",
            stats.train_loss, stats.train_accuracy, stats.test_accuracy
        ));
        let provenance = format!(
            "train_behavior on {} ({demos} demonstrations: {train} train / {test} test, policy: {policy}), embedder {}, epoch {}, lr {} falling linearly to {} of it, batch {}, seed {}",
            args.demos.display(),
            embedder.model_id(),
            stats.epoch,
            args.learning_rate,
            args.final_learning_rate_fraction,
            args.batch_size,
            args.seed
        );
        trainer.save(&args.out, &provenance)?;
        curve.push(stats);
    }
    bar.finish();
    let points = |f: fn(&ilc_behavior::training::EpochStats) -> f64| {
        curve
            .iter()
            .map(|s| (s.epoch as f64, f(s)))
            .collect::<Vec<_>>()
    };
    stacked_panels(
        &args.out.join("accuracy.png"),
        "Behavior transformer: accuracy (all four heads right)",
        "epoch",
        &[Panel {
            y_label: "accuracy",
            series: vec![
                Series {
                    label: "train",
                    points: points(|s| s.train_accuracy),
                },
                Series {
                    label: "test",
                    points: points(|s| s.test_accuracy),
                },
            ],
        }],
    )?;
    println!("weights and curves in {}", args.out.display());
    Ok(())
}
