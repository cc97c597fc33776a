//! Generates the two detector datasets (random and adversarial interruptions), trains one
//! classifier on each, and evaluates both on both test sets (the paper's 2 x 2 AUROC table).
//!
//! `cargo run --release --example train_detector -- --episodes 200 --out runs/detector`
//!
//! Dataset generation is resumable: episodes are saved in chunks under `<out>/dataset/`, and a
//! rerun with the same `--out` (and the same stack and seed) continues where it stopped.
//!
//! Episodes are split 80:20 by episode into training and test sides, and `--validation-fraction`
//! of the training episodes is held out for validation: each classifier keeps the epoch with the
//! best validation AUROC, and its threshold is the highest that gives TPR > 99% on the
//! validation examples, so that the test figures are measured on episodes nothing was chosen on.
//!
//! Writes per classifier `<out>/<random|adversarial>/detector.{safetensors,json}` (with that
//! threshold), `scores_<classifier>_on_<dataset>.csv`
//! (`label,score`), `roc_<classifier>.png` and `summary.json`. The summary also measures each
//! classifier where the gate uses it: on the state at the tick each test interruption took
//! effect (`at_switch`: AUROC, and the shares of unstable and stable switches its threshold
//! defers).

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use ilc::plot::{Panel, Series, stacked_panels};
use ilc::stack::StackArgs;
use ilc_behavior::demonstrations::ROBOT_STATE_DIM;
use ilc_eval::Distribution;
use ilc_interrupt::classifier::{DetectorConfig, save, train};
use ilc_interrupt::dataset::{Example, balance, generate_resumable, split_by_episode};
use ilc_interrupt::roc::{auroc, rates_at, roc_curve, threshold_for_tpr};
use ilc_language::Embedder;
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;

/// Generates the detector's datasets from recorded protocol episodes and trains the
/// unstable-interruption classifiers (resumable).
#[derive(Parser)]
struct Args {
    /// Recorded protocol episodes per distribution.
    #[arg(long, default_value_t = 200)]
    episodes: usize,
    /// Episodes per saved dataset chunk (`<out>/dataset/`): a rerun with the same `--out`
    /// loads the chunks already made and generates only the rest.
    #[arg(long, default_value_t = 25)]
    chunk: usize,
    /// Output folder.
    #[arg(long, default_value = "runs/detector")]
    out: PathBuf,
    /// Training epochs.
    #[arg(long, default_value_t = 20)]
    epochs: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    /// Share of the training episodes held out for validation: the kept epoch is the one with
    /// the best validation AUROC, and the decision threshold is chosen on the validation ROC
    /// (0: keep the last epoch and choose the threshold on the test ROC).
    #[arg(long, default_value_t = 0.1)]
    validation_fraction: f64,
    /// Seed.
    #[arg(long, default_value_t = 4)]
    seed: u64,
    #[command(flatten)]
    stack: StackArgs,
}

/// One distribution's examples: the balanced train, validation and test sides, and the test side's
/// examples at the tick each instruction took effect (unbalanced: every interruption of the
/// test episodes), the decisions a gate actually makes.
struct Split {
    distribution: Distribution,
    train: Vec<Example>,
    validation: Vec<Example>,
    test: Vec<Example>,
    at_switch: Vec<Example>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        (0.0..1.0).contains(&args.validation_fraction),
        "--validation-fraction must be in [0, 1), got {}",
        args.validation_fraction
    );
    let loaded = args.stack.load()?;
    let stack = loaded.stack(args.stack.lanes);
    let (policy_config, behavior, embedder) = (&loaded.policy, &loaded.behavior, &loaded.embedder);
    let threads = args.stack.threads();
    std::fs::create_dir_all(&args.out)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let run_id = format!(
        "policy: {} | behavior: {} | embedder: {} | seed {} | lanes {}",
        policy_config.provenance,
        behavior.config.provenance,
        embedder.model_id(),
        args.seed,
        stack.lanes
    );
    let mut splits: Vec<Split> = Vec::new();
    let mut sizes = serde_json::Map::new();
    for distribution in [Distribution::Random, Distribution::Adversarial] {
        let bar = ProgressBar::new(args.episodes as u64);
        bar.set_style(ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {} episodes ({{eta}})",
            distribution.name()
        ))?);
        let started = std::time::Instant::now();
        let all = generate_resumable(
            &stack,
            distribution,
            args.episodes,
            args.seed,
            threads,
            &args.out.join("dataset"),
            args.chunk,
            &run_id,
            &|| bar.inc(1),
        )?;
        bar.finish();
        let raw = all.len();
        let unstable = all.iter().filter(|e| e.unstable).count();
        let (raw_train, raw_test) = split_by_episode(all, 0.2, &mut rng);
        let (raw_train, raw_validation) =
            split_by_episode(raw_train, args.validation_fraction, &mut rng);
        let at_switch: Vec<Example> = raw_test.iter().filter(|e| e.at_switch).cloned().collect();
        let train_set = balance(raw_train, &mut rng);
        let validation_set = balance(raw_validation, &mut rng);
        let test_set = balance(raw_test, &mut rng);
        sizes.insert(
            distribution.name().into(),
            serde_json::json!({
                "episodes": args.episodes,
                "raw_examples": raw,
                "unstable_examples": unstable,
                "train": train_set.len(),
                "validation": validation_set.len(),
                "test": test_set.len(),
                "test_at_switch": at_switch.len(),
                "test_at_switch_unstable": at_switch.iter().filter(|e| e.unstable).count(),
                "seconds": started.elapsed().as_secs_f64()
            }),
        );
        splits.push(Split {
            distribution,
            train: train_set,
            validation: validation_set,
            test: test_set,
            at_switch,
        });
    }
    let mut texts: Vec<&str> = splits
        .iter()
        .flat_map(|split| {
            split
                .train
                .iter()
                .chain(&split.validation)
                .chain(&split.test)
                .chain(&split.at_switch)
        })
        .map(|e| e.instruction.as_str())
        .collect();
    texts.sort_unstable();
    texts.dedup();
    let embeddings: HashMap<String, Vec<f32>> = texts
        .iter()
        .map(|t| t.to_string())
        .zip(embedder.embed_batch(&texts)?)
        .collect();

    let mut table = serde_json::Map::new();
    for Split {
        distribution: classifier,
        train: train_set,
        validation,
        test: own_test,
        ..
    } in &splits
    {
        anyhow::ensure!(
            train_set.iter().any(|e| e.unstable),
            "no unstable {} examples: run more episodes",
            classifier.name()
        );
        let config = DetectorConfig {
            embedding_dim: embedder.dim(),
            embedder_id: embedder.model_id().to_string(),
            state_dim: ROBOT_STATE_DIM,
            state_mean: vec![],
            state_std: vec![],
            threshold: 0.5,
            provenance: String::new(),
        };
        let (detector, varmap, curve) = train(
            config,
            train_set,
            validation,
            &embeddings,
            args.epochs,
            args.learning_rate,
            args.seed,
        )?;
        // The threshold comes from the validation ROC when there is one, so that the test
        // figures at it are measured on episodes nothing was chosen on.
        let threshold_set = if validation.is_empty() {
            own_test
        } else {
            validation
        };
        let threshold_labels: Vec<bool> = threshold_set.iter().map(|e| e.unstable).collect();
        let threshold = threshold_for_tpr(
            &threshold_labels,
            &detector.score(threshold_set, &embeddings)?,
            0.99,
        )
        .context("no threshold reaches TPR > 99%")?;
        let own_scores = detector.score(own_test, &embeddings)?;
        let own_labels: Vec<bool> = own_test.iter().map(|e| e.unstable).collect();
        let mut final_config = detector.config().clone();
        final_config.threshold = threshold.threshold;
        let kept = if validation.is_empty() {
            format!("{} epochs", args.epochs)
        } else {
            format!(
                "epoch {} of {} kept (best validation AUROC on {} examples of {} of the training episodes)",
                curve.kept_epoch,
                args.epochs,
                validation.len(),
                args.validation_fraction
            )
        };
        final_config.provenance = format!(
            "train_detector: {} episodes per distribution, {} training examples ({} interruptions), {kept}, lr {}, seed {}; policy: {}; behavior: {}",
            args.episodes,
            train_set.len(),
            classifier.name(),
            args.learning_rate,
            args.seed,
            policy_config.provenance,
            behavior.config.provenance
        );
        save(&varmap, &final_config, &args.out.join(classifier.name()))?;
        let mut row = serde_json::Map::new();
        let mut at_switch_row = serde_json::Map::new();
        let mut roc_series = Vec::new();
        for Split {
            distribution: dataset,
            test: test_set,
            at_switch,
            ..
        } in &splits
        {
            let scores = detector.score(at_switch, &embeddings)?;
            let labels: Vec<bool> = at_switch.iter().map(|e| e.unstable).collect();
            at_switch_row.insert(
                dataset.name().into(),
                serde_json::json!({
                    "auroc": auroc(&labels, &scores),
                    "tpr_at_threshold": rates_at(&labels, &scores, threshold.threshold).tpr,
                    "fpr_at_threshold": rates_at(&labels, &scores, threshold.threshold).fpr,
                }),
            );
            let scores = detector.score(test_set, &embeddings)?;
            let labels: Vec<bool> = test_set.iter().map(|e| e.unstable).collect();
            let mut csv = String::from("label,score\n");
            for (l, s) in labels.iter().zip(&scores) {
                csv.push_str(&format!("{},{s}\n", u8::from(*l)));
            }
            std::fs::write(
                args.out.join(format!(
                    "scores_{}_on_{}.csv",
                    classifier.name(),
                    dataset.name()
                )),
                csv,
            )?;
            row.insert(
                dataset.name().into(),
                serde_json::json!(auroc(&labels, &scores)),
            );
            roc_series.push(Series {
                label: dataset.name(),
                points: roc_curve(&labels, &scores)
                    .iter()
                    .map(|p| (p.fpr, p.tpr))
                    .collect(),
            });
        }
        stacked_panels(
            &args.out.join(format!("roc_{}.png", classifier.name())),
            &format!("ROC of the {} classifier", classifier.name()),
            "false-positive rate",
            &[Panel {
                y_label: "true-positive rate",
                series: roc_series,
            }],
        )?;
        table.insert(
            classifier.name().into(),
            serde_json::json!({
                "auroc": row,
                "at_switch": at_switch_row,
                "threshold": threshold.threshold,
                "threshold_chosen_on": if validation.is_empty() { "test" } else { "validation" },
                "tpr": rates_at(&own_labels, &own_scores, threshold.threshold).tpr,
                "fpr": rates_at(&own_labels, &own_scores, threshold.threshold).fpr,
                "losses": curve.losses,
                "validation_auroc": curve.validation_auroc,
                "kept_epoch": curve.kept_epoch
            }),
        );
    }
    let summary = serde_json::json!({ "datasets": sizes, "classifiers": table });
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
