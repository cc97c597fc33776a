//! Generalisation of the behavior transformer to new phrasings.
//!
//! `cargo run --release --example eval_generalization -- --commands assets/language/paraphrases.jsonl --json gen.json [--trials 8] [--behavior DIR]...`
//!
//! Each line of `--commands` is `{"text": ..., "canonical": ...}`; `canonical` must parse in our
//! grammar. Accuracy is the share of ticks where all four heads equal the oracle's target for the
//! canonical program on the same rollout. Several `--behavior` folders are averaged (the paper
//! averages 5 seeds).
//!
//! `--grammar-sample N [--grammar-category composition]` scores N instructions drawn from the
//! grammar instead of a file: the grammar's accuracy in closed loop.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Parser;
use ilc::stack::{DEFAULT_BEHAVIOR, DEFAULT_POLICY, LoadedStack, WeightPrecision};
use ilc_behavior::controller::LanguageController;
use ilc_behavior::generalization::{JudgedTick, run_trial};
use ilc_behavior::{Category, generator, parse};
use ilc_policy::GruPolicy;
use ilc_sim::CassieSim;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Accuracy of behavior transformers on paraphrased commands, run by the whole stack.
#[derive(Parser)]
struct Args {
    /// JSON Lines of {"text", "canonical"}.
    #[arg(long, required_unless_present = "grammar_sample")]
    commands: Option<PathBuf>,
    /// Instead of `--commands`: this many instructions of `--grammar-category` drawn from the
    /// grammar with `--seed` (text and canonical the same), which measures the grammar's own
    /// accuracy in closed loop: the transformer's commands drive the robot, whose footsteps
    /// time the program.
    #[arg(long, conflicts_with = "commands")]
    grammar_sample: Option<usize>,
    /// The category of `--grammar-sample`'s instructions (primitive, constrained or
    /// composition).
    #[arg(long, default_value = "composition")]
    grammar_category: Category,
    /// Where to write the results.
    #[arg(long)]
    json: PathBuf,
    /// Trials per line (per behavior model).
    #[arg(long, default_value_t = 8)]
    trials: u32,
    /// Behavior transformer folder(s).
    #[arg(long, default_value = DEFAULT_BEHAVIOR)]
    behavior: Vec<PathBuf>,
    /// Locomotion policy folder.
    #[arg(long, default_value = DEFAULT_POLICY)]
    policy: PathBuf,
    /// Embedder (default: the installed all-MiniLM-L6-v2).
    #[arg(long)]
    model: Option<String>,
    /// Seed.
    #[arg(long, default_value_t = 12)]
    seed: u64,
    /// Also write every judged tick to this CSV (line, trial, tick, footsteps since the
    /// instruction, then the oracle's and the transformer's x, y, turn class and stop flag):
    /// where a trial goes wrong.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Run the transformers on the few-row kernel with their weights in this precision
    /// (`BehaviorTransformer::rounded`). Default: as trained, in candle.
    #[arg(long, value_enum)]
    transformer_weights: Option<WeightPrecision>,
    /// Prompt ensembling: also embed each text in this framing (a template with one `{}`, e.g.
    /// "robot, {}"; repeat it for several) and drive the transformer with the average
    /// (`ilc_language::embed_in_framings`). Default: the text alone.
    #[arg(long)]
    framing: Vec<String>,
    /// Read a composition outside the grammar clause by clause (`ilc_behavior::clauses`): split
    /// at its connective, each clause read by the transformer's instruction encoder as the
    /// nearest single instruction, and the grammar's canonical composition of the two embedded
    /// instead; and every other text embedded tidy (`ilc_behavior::clauses::tidy`: lower case,
    /// no end punctuation), as the demo reads commands. Each line's reading goes in the JSON
    /// (`read_as`).
    #[arg(long)]
    read_clauses: bool,
    /// Run only these lines of `--commands` (numbered from 1 among its non-empty lines, comma
    /// separated), each with the seeds it has in a run of the whole file, so that their results
    /// can stand in for the same lines of such a run (after a change that touches only them).
    /// Each line's report gives its number (`line`).
    #[arg(long, value_delimiter = ',')]
    lines: Vec<usize>,
}

fn mean_and_spread(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    (
        mean,
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

/// `count` instructions of `category` drawn from the grammar with `seed`, as JSON Lines whose
/// text is their canonical instruction.
fn grammar_lines(category: Category, count: usize, seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6772_616d);
    (0..count)
        .map(|_| {
            let instruction = generator::sample(category, &mut rng);
            format!(
                "{}\n",
                serde_json::json!({ "text": instruction, "canonical": instruction })
            )
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let text = match (&args.commands, args.grammar_sample) {
        (Some(path), _) => {
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?
        }
        (None, Some(count)) => grammar_lines(args.grammar_category, count, args.seed),
        (None, None) => bail!("give --commands FILE or --grammar-sample N"),
    };
    let mut lines = Vec::new();
    for (k, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let value: serde_json::Value =
            serde_json::from_str(line).with_context(|| format!("line {}: not JSON", k + 1))?;
        let (Some(t), Some(c)) = (value["text"].as_str(), value["canonical"].as_str()) else {
            bail!(
                "line {}: needs string fields \"text\" and \"canonical\"",
                k + 1
            );
        };
        let program = parse(c).map_err(|e| {
            anyhow::anyhow!("line {}: canonical '{c}' is not in the grammar: {e}", k + 1)
        })?;
        lines.push((t.to_string(), c.to_string(), program));
    }
    if let Some(bad) = args.lines.iter().find(|&&n| n == 0 || n > lines.len()) {
        bail!(
            "--lines {bad}: the commands have {} lines, numbered from 1",
            lines.len()
        );
    }
    let mut per_line: Vec<Vec<f64>> = vec![Vec::new(); lines.len()];
    let mut read_as: Vec<Option<String>> = vec![None; lines.len()];
    let mut trace_csv = String::from(
        "model,line,trial,tick,footsteps,target_x,target_y,target_turn,target_stop,predicted_x,predicted_y,predicted_turn,predicted_stop\n",
    );
    let mut judged: Vec<JudgedTick> = Vec::new();
    let mut per_model = Vec::new();
    for (model_index, behavior_dir) in args.behavior.iter().enumerate() {
        let mut loaded = LoadedStack::load(&args.policy, behavior_dir, args.model.as_deref())?;
        if let Some(precision) = args.transformer_weights {
            loaded = loaded.with_transformer_weights(precision.into())?;
        }
        let mut sim = CassieSim::new(&loaded.model, loaded.sim.clone())?;
        let mut controller =
            LanguageController::new(&loaded.behavior, GruPolicy::load(&args.policy)?);
        let reader = args
            .read_clauses
            .then(|| loaded.clause_reader())
            .transpose()?;
        let mut model_scores = Vec::new();
        for (k, (text, _, program)) in lines.iter().enumerate() {
            if !args.lines.is_empty() && !args.lines.contains(&(k + 1)) {
                continue;
            }
            let (embedding, reading) =
                loaded.instruction_embedding(text, reader.as_ref(), &args.framing)?;
            read_as[k] = reading.and_then(|r| r.canonical);
            for trial in 0..args.trials {
                let seed = args
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add((k as u64) << 16 | trial as u64);
                judged.clear();
                let trace = args.trace.is_some().then_some(&mut judged);
                let score = run_trial(&mut controller, &mut sim, &embedding, program, seed, trace)?;
                for j in &judged {
                    let [tx, ty, tt, ts] = j.target;
                    let [px, py, pt, ps] = j.predicted;
                    trace_csv.push_str(&format!(
                        "{model_index},{k},{trial},{},{},{tx},{ty},{tt},{ts},{px},{py},{pt},{ps}\n",
                        j.tick, j.footsteps
                    ));
                }
                per_line[k].push(score.accuracy());
                model_scores.push(score.accuracy());
            }
        }
        per_model.push(mean_and_spread(&model_scores).0);
    }
    let mut categories: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut line_reports = Vec::new();
    for (k, (((text, canonical, program), scores), read_as)) in
        lines.iter().zip(&per_line).zip(&read_as).enumerate()
    {
        if scores.is_empty() {
            continue;
        }
        let (mean, spread) = mean_and_spread(scores);
        categories
            .entry(format!("{:?}", program.category))
            .or_default()
            .extend(scores);
        line_reports.push(serde_json::json!({ "text": text, "canonical": canonical, "category": format!("{:?}", program.category), "accuracy": mean, "spread": spread, "read_as": read_as, "line": k + 1 }));
    }
    let all: Vec<f64> = per_line.iter().flatten().copied().collect();
    let (overall, spread) = mean_and_spread(&all);
    let report = serde_json::json!({
        "overall_accuracy": overall,
        "overall_spread_over_trials": spread,
        "per_model_accuracy": per_model,
        "categories": categories.iter().map(|(c, v)| (c.clone(), serde_json::json!(mean_and_spread(v).0))).collect::<serde_json::Map<_, _>>(),
        "trials": args.trials,
        "transformer_weights": args.transformer_weights,
        "framings": args.framing,
        "read_clauses": args.read_clauses,
        "behavior": args.behavior,
        "commands": args.commands,
        "grammar_sample": args.grammar_sample.map(|n| serde_json::json!({ "count": n, "category": format!("{:?}", args.grammar_category), "seed": args.seed })),
        "lines": line_reports,
    });
    std::fs::write(&args.json, serde_json::to_string_pretty(&report)?)?;
    if let Some(path) = &args.trace {
        std::fs::write(path, trace_csv).with_context(|| format!("writing {}", path.display()))?;
    }
    println!(
        "overall accuracy {:.2} % over {} lines x {} trials x {} models",
        100.0 * overall,
        line_reports.len(),
        args.trials,
        args.behavior.len()
    );
    Ok(())
}
