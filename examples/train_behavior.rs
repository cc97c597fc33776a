//! Trains the behavior transformer on demonstrations from `generate_demos`.
//!
//! `cargo run --release --example train_behavior -- --demos runs/demos --out runs/behavior [--epochs 20]`
//!
//! Writes `accuracy.csv` and `accuracy.png` (per-epoch train and test accuracy, the paper's
//! Fig. 2b, and test accuracy per category and per head) and, after every epoch, `behavior.safetensors` +
//! `behavior.json` (atomically).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Parser;
use ilc::embed_with_bar;
use ilc::plot::{Panel, Series, read_numeric_csv, stacked_panels};
use ilc::stack::load_embedder;
use ilc_behavior::demonstrations::Dataset;
use ilc_behavior::grammar::Category;
use ilc_behavior::training::{
    BehaviorTrainConfig, BehaviorTrainer, BehaviorWeightsConfig, ProbeExample, WordingEmbeddings,
    model_state_dim,
};
use ilc_behavior::transformer::BehaviorConfig;
use ilc_behavior::{augment, generator};
use ilc_language::{CachedEmbedder, Embedder, Pooling};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Trains the behavior transformer on demonstrations (per-epoch accuracy CSV and plot, atomic
/// checkpoints).
#[derive(Parser)]
struct Args {
    /// Demonstrations folder; repeat it to train on several sets of one policy (joined in the
    /// order given, then split 80:20).
    #[arg(long, default_value = "runs/demos")]
    demos: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "runs/behavior")]
    out: PathBuf,
    /// Epochs.
    #[arg(long, default_value_t = 20)]
    epochs: usize,
    /// Demonstrations (or, with `--attention-ticks`, windows) per mini-batch.
    #[arg(long, default_value_t = 16)]
    batch_size: usize,
    /// Attend to the last this many ticks only, at 50 Hz as in training, and train on random
    /// windows of that length (0: every tick since the command, the paper's; accuracy is
    /// measured on whole demonstrations either way).
    #[arg(long, default_value_t = 0)]
    attention_ticks: usize,
    /// Train on windows of this many ticks in random order (0: whole demonstrations, or
    /// windows of twice the attention span). 1 trains the network per tick (its attention
    /// untrained): use it with `--attention-ticks 1`, or continue with `--init` on longer
    /// windows for what needs the history.
    #[arg(long, default_value_t = 0)]
    window_ticks: usize,
    /// Adam learning rate at the start.
    #[arg(long, default_value_t = 1e-4)]
    learning_rate: f64,
    /// Share of the learning rate left at the last epoch (it falls linearly; 1 = constant).
    #[arg(long, default_value_t = 1.0)]
    final_learning_rate_fraction: f64,
    /// Embedder: a local model folder or a hub id (default: the installed all-MiniLM-L6-v2).
    #[arg(long)]
    model: Option<String>,
    /// Embed with order-aware pooling (`ilc_language::Pooling::MeanAndHalfDifference`: the mean
    /// over all tokens beside the difference of the means over each half, twice the model's
    /// width) instead of the model's own; the weights record it, and the stack's examples pick
    /// it from them.
    #[arg(long)]
    order_aware_pooling: bool,
    /// Wordings per instruction (its own and surface variants of the same meaning: politeness,
    /// number words, connectives); training draws one per demonstration and batch. 1 = none.
    #[arg(long, default_value_t = 8)]
    wordings: usize,
    /// Let the wordings (and the probe's) also swap a primitive's grammar phrasing for one the
    /// grammar does not have (`ilc_behavior::augment::extra_phrasings`).
    #[arg(long)]
    extra_phrasings: bool,
    /// Let the wordings (and the probe's) also use more connectives for "then" and say "T while
    /// G" as a conjunction ("... and turn left simultaneously"; `ilc_behavior::augment::Extras`).
    #[arg(long)]
    extra_connectives: bool,
    /// Grammar instructions (each in one random wording) for the program probe on the
    /// instruction encoder: every primitive and constrained command, compositions drawn for
    /// the rest. 0 = no probe.
    #[arg(long, default_value_t = 20000)]
    probe_instructions: usize,
    /// Weight of the probe's loss.
    #[arg(long, default_value_t = 1.0)]
    probe_weight: f64,
    /// Probe examples per optimiser step.
    #[arg(long, default_value_t = 64)]
    probe_batch: usize,
    /// Loss weight of the ticks after a demonstration's first change of target (1 = plain
    /// cross-entropy).
    #[arg(long, default_value_t = 1.0)]
    switch_weight: f64,
    /// Start from the weights of an earlier run (a folder with behavior.{safetensors,json} of
    /// the same sizes and embedder) instead of a fresh initialisation. The model keeps that
    /// run's instruction adapter, if it has one (a `distill_instructions` student), and its
    /// ensemble of instruction encoders, if it is one (`ensemble_behavior`).
    #[arg(long)]
    init: Option<PathBuf>,
    /// Only measure the weights given by `--init` on this run's split (train and test
    /// accuracy as the robot runs them, with this run's `--attention-ticks`) and print them
    /// as JSON; nothing is trained or written.
    #[arg(long, requires = "init")]
    evaluate: bool,
    /// Only redraw `OUT/accuracy.png` from `OUT/accuracy.csv` (e.g. of a run that was stopped).
    #[arg(long)]
    replot: bool,
    /// Train on the demonstrations of this category only (primitive, constrained or
    /// composition; default: all).
    #[arg(long)]
    category: Option<Category>,
    /// Train on the demonstrations whose instruction contains this text only (e.g. "second":
    /// with `--category constrained`, the "for N seconds" commands).
    #[arg(long)]
    containing: Option<String>,
    /// Zero the position part of the tokens (an ablation: the state's clock is then the only
    /// time the network reads).
    #[arg(long)]
    no_position_code: bool,
    /// Give the transformer the progress code beside the state: whether the seconds and the
    /// footsteps since the instruction have reached each whole count.
    #[arg(long)]
    progress_code: bool,
    /// Give the transformer the segment code too: whether the seconds and the footsteps since
    /// its own command last changed have reached each whole count (the clock of a sequence's
    /// later part; `ilc_behavior::demonstrations::SegmentClock`). Experimental: it raised the
    /// test split but lowered closed-loop accuracy in session 19 (README).
    #[arg(long)]
    segment_code: bool,
    /// No layer norm anywhere in the transformer.
    #[arg(long)]
    no_layer_norm: bool,
    /// Keep `--init`'s instruction encoders (and adapters) as they are and train only the body
    /// after them: e.g. more demonstrations for an ensemble of distilled students, whose
    /// encoders keep what they learnt of paraphrases.
    #[arg(long, requires = "init")]
    freeze_instruction_encoders: bool,
    /// Seed of the split, batch order and wordings.
    #[arg(long, default_value_t = 3)]
    seed: u64,
    /// Threads that embed the wordings and the probe's instructions (default: every core).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.replot {
        return plot_accuracy(&args.out);
    }
    let parts = args
        .demos
        .iter()
        .map(|dir| Dataset::load(dir).with_context(|| format!("reading {}", dir.display())))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let demos_display = args
        .demos
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(" + ");
    let dataset = Dataset::concat(parts)?.subset(|demo| {
        args.category.is_none_or(|c| demo.category == c)
            && args
                .containing
                .as_deref()
                .is_none_or(|text| demo.instruction.contains(text))
    });
    anyhow::ensure!(
        !dataset.index.demos.is_empty(),
        "no demonstration in {} matches --category / --containing",
        demos_display
    );
    let embedder = CachedEmbedder::in_memory(load_embedder(
        args.model.as_deref(),
        args.order_aware_pooling
            .then_some(Pooling::MeanAndHalfDifference),
    )?);
    let mut texts: Vec<&str> = dataset
        .index
        .demos
        .iter()
        .map(|d| d.instruction.as_str())
        .collect();
    texts.sort_unstable();
    texts.dedup();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed ^ 0x3bd5);
    let extras = augment::Extras {
        phrasings: args.extra_phrasings,
        connectives: args.extra_connectives,
    };
    let wordings: Vec<Vec<String>> = texts
        .iter()
        .map(|t| augment::wordings(t, args.wordings.max(1), extras, &mut rng))
        .collect();
    let flat: Vec<&str> = wordings.iter().flatten().map(String::as_str).collect();
    eprintln!(
        "embedding {} wordings of {} instructions",
        flat.len(),
        texts.len()
    );
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let mut vectors = embed_with_bar(&embedder, &flat, threads, "wordings")?.into_iter();
    let embeddings: WordingEmbeddings = texts
        .iter()
        .zip(&wordings)
        .map(|(t, w)| (t.to_string(), vectors.by_ref().take(w.len()).collect()))
        .collect();
    let demos = dataset.index.demos.len();
    let policy = dataset.index.policy.clone();
    let (embedding_adapter, instruction_encoders) = match &args.init {
        Some(init) => {
            let init = BehaviorWeightsConfig::read(&init.join("behavior.json"))?.model;
            (init.embedding_adapter, init.instruction_encoders)
        }
        None => (0, 1),
    };
    let model = BehaviorConfig {
        embedding_adapter,
        instruction_encoders,
        attention_ticks: (args.attention_ticks > 0).then_some(args.attention_ticks),
        position_code: !args.no_position_code,
        layer_norm: !args.no_layer_norm,
        ..BehaviorConfig::paper(
            embedder.dim(),
            embedder.model_id(),
            model_state_dim(args.progress_code, args.segment_code),
        )
    };
    let config = BehaviorTrainConfig {
        seed: args.seed,
        epochs: args.epochs,
        batch_size: args.batch_size,
        learning_rate: args.learning_rate,
        final_learning_rate_fraction: args.final_learning_rate_fraction,
        probe_weight: args.probe_weight,
        probe_batch: args.probe_batch,
        switch_weight: args.switch_weight,
        window_ticks: args.window_ticks,
        progress_code: args.progress_code,
        segment_code: args.segment_code,
        freeze_instruction_encoders: args.freeze_instruction_encoders,
        ..BehaviorTrainConfig::default()
    };
    let mut trainer = BehaviorTrainer::new(config, model, dataset, embeddings)?;
    if let Some(init) = &args.init {
        trainer
            .init_from(init)
            .with_context(|| format!("starting from the weights in {}", init.display()))?;
    }
    if args.probe_instructions > 0 {
        let probe = probe_examples(
            &embedder,
            args.probe_instructions,
            extras,
            threads,
            &mut rng,
        )?;
        let (kept, held_out) = trainer.set_program_probe(probe);
        eprintln!("program probe: {kept} training and {held_out} held-out instructions");
    }
    if args.evaluate {
        println!("{}", serde_json::to_string_pretty(&trainer.evaluate()?)?);
        return Ok(());
    }
    let (train, test) = trainer.split_sizes();
    std::fs::create_dir_all(&args.out)?;
    let csv_path = args.out.join("accuracy.csv");
    let mut csv = std::fs::File::create(&csv_path)?;
    writeln!(
        csv,
        "epoch,train_loss,train_accuracy,test_accuracy,test_primitive,test_constrained,test_composition,probe_accuracy,seconds,test_x,test_y,test_turn,test_stop,test_composition_first,test_composition_later,test_composition_finished,test_new_instructions,test_new_instruction_share"
    )?;
    let bar = ProgressBar::new(args.epochs as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] epoch {pos}/{len} ({eta}) {msg}",
    )?);
    for _ in 0..args.epochs {
        let stats = trainer.epoch()?;
        writeln!(
            csv,
            "{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.1},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}",
            stats.epoch,
            stats.train_loss,
            stats.train_accuracy,
            stats.test_accuracy,
            stats.test_accuracy_by_category[0],
            stats.test_accuracy_by_category[1],
            stats.test_accuracy_by_category[2],
            stats.probe_accuracy,
            stats.seconds,
            stats.test_accuracy_by_head[0],
            stats.test_accuracy_by_head[1],
            stats.test_accuracy_by_head[2],
            stats.test_accuracy_by_head[3],
            stats.test_composition_by_part[0],
            stats.test_composition_by_part[1],
            stats.test_composition_by_part[2],
            stats.test_accuracy_new_instructions,
            stats.test_new_instruction_share
        )?;
        csv.flush()?;
        bar.inc(1);
        bar.set_message(format!(
            "loss {:.4} train {:.3} test {:.3}",
            stats.train_loss, stats.train_accuracy, stats.test_accuracy
        ));
        let provenance = format!(
            "train_behavior on {} (category {}, containing {:?}: {demos} demonstrations, {train} train / {test} test, policy: {policy}), embedder {}, progress code {}, segment code {}, position code {}, layer norms {}, epoch {}, lr {} falling linearly to {} of it, batch {}, attention span {} ticks (0: every tick since the command), windows of {} ticks (0: the default), {} wordings per instruction (extra phrasings {}, extra connectives {}), program probe on {} instructions at weight {}, switch weight {}, started from {} (instruction encoders frozen: {}), seed {}",
            demos_display,
            args.category
                .map_or("any".to_string(), |c| format!("{c:?}")),
            args.containing.as_deref().unwrap_or(""),
            embedder.model_id(),
            if args.progress_code { "on" } else { "off" },
            if args.segment_code { "on" } else { "off" },
            if args.no_position_code {
                "zeroed"
            } else {
                "sinusoidal"
            },
            if args.no_layer_norm { "off" } else { "on" },
            stats.epoch,
            args.learning_rate,
            args.final_learning_rate_fraction,
            args.batch_size,
            args.attention_ticks,
            args.window_ticks,
            args.wordings,
            if args.extra_phrasings { "on" } else { "off" },
            if args.extra_connectives { "on" } else { "off" },
            args.probe_instructions,
            args.probe_weight,
            args.switch_weight,
            args.init
                .as_ref()
                .map_or("a fresh initialisation".to_string(), |p| p
                    .display()
                    .to_string()),
            args.freeze_instruction_encoders,
            args.seed
        );
        trainer.save(&args.out, &provenance)?;
        plot_accuracy(&args.out)?;
    }
    bar.finish();
    println!("weights and curves in {}", args.out.display());
    Ok(())
}

/// `count` grammar instructions for the program probe, each in one random wording, embedded.
fn probe_examples(
    embedder: &impl Embedder,
    count: usize,
    extras: augment::Extras,
    threads: usize,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<Vec<ProbeExample>> {
    let mut instructions: Vec<&str> = [Category::Primitive, Category::Constrained]
        .iter()
        .flat_map(|&c| generator::instructions(c).iter().map(String::as_str))
        .collect();
    while instructions.len() < count {
        instructions.push(generator::sample(Category::Composition, rng));
    }
    let wordings: Vec<String> = instructions
        .iter()
        .map(|i| augment::variant(i, extras, rng))
        .collect();
    let texts: Vec<&str> = wordings.iter().map(String::as_str).collect();
    let embeddings = embed_with_bar(embedder, &texts, threads, "probe instructions")?;
    instructions
        .iter()
        .zip(embeddings)
        .map(|(i, embedding)| {
            Ok(ProbeExample {
                instruction: i.to_string(),
                embedding,
                program: ilc_behavior::parse(i)?,
            })
        })
        .collect()
}

/// Draws `dir/accuracy.png` from `dir/accuracy.csv`: train and test accuracy per epoch, and the
/// test accuracy per category.
fn plot_accuracy(dir: &Path) -> anyhow::Result<()> {
    let rows = read_numeric_csv(&dir.join("accuracy.csv"))?;
    let column = |c: usize| -> Vec<(f64, f64)> {
        rows.iter()
            .filter(|r| r.len() > c && r[c].is_finite())
            .map(|r| (r[0], r[c]))
            .collect()
    };
    stacked_panels(
        &dir.join("accuracy.png"),
        "Behavior transformer: accuracy (all four heads right)",
        "epoch",
        &[Panel {
            y_label: "accuracy",
            series: vec![
                Series {
                    label: "train",
                    points: column(2),
                },
                Series {
                    label: "test",
                    points: column(3),
                },
                Series {
                    label: "test: primitives",
                    points: column(4),
                },
                Series {
                    label: "test: constrained",
                    points: column(5),
                },
                Series {
                    label: "test: compositions",
                    points: column(6),
                },
                Series {
                    label: "program probe (held-out instructions)",
                    points: column(7),
                },
            ],
        }],
    )
}
