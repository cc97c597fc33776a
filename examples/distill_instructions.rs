//! Teaches a trained behavior transformer's instruction encoder wide paraphrases of the grammar,
//! without physics (`ilc_behavior::distillation`).
//!
//! `cargo run --release --example distill_instructions -- --behavior assets/behavior/dagger23 --out runs/distilled [--compositions 6000 --wordings 12 --epochs 20]`
//!
//! Every primitive and constrained grammar instruction, `--compositions` sampled compositions
//! and `--parallel-compositions` sampled parallel ones, each in `--wordings` wordings from
//! `ilc_behavior::paraphrase` (the instruction itself first), are embedded, with `--anchors`
//! more sampled compositions (with `--canonical-anchors`, every composition said canonically too)
//! in their own wording only, and `--broad-wordings` more per taught
//! instruction in verbs the wide banks lack; the encoder learns to give each wording its
//! instruction's code (with `--keep-wide-codes`, only the broad and written wordings do: every other keeps the
//! teacher's code of it; with `--keep-single-codes`, only the compositions' wordings do). `--behavior` may be an ensemble: its members' mean code is then both the
//! target and the student. With `--fresh-encoder` the student starts from freshly drawn weights
//! (seeded) instead of the teacher's: the teacher only gives the codes. `--written-wordings`
//! adds paraphrases written by people (or anyone but the generator) as more wordings of their
//! single instructions.
//!
//! Writes `taught.txt` and `anchors.txt` (the instructions, one per line), `distillation.csv`
//! (per epoch: training loss; held-out loss and program-probe accuracy, over all wordings and
//! over the instructions' own; epoch 0 is the student before its first step: the teacher, or
//! the fresh draw) and, after every epoch,
//! `behavior.safetensors` + `behavior.json` (atomically).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use ilc::embed_with_bar;
use ilc::stack::load_embedder;
use ilc_behavior::clauses::{labelled_clauses, split};
use ilc_behavior::distillation::{
    DistillationConfig, DistillationExample, HeldOutFit, InstructionDistiller,
};
use ilc_behavior::grammar::Category;
use ilc_behavior::lexicon::reading_form;
use ilc_behavior::paraphrase::Shape;
use ilc_behavior::{generator, paraphrase};
use ilc_language::{CachedEmbedder, Embedder, Pooling};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Distils wide paraphrases into a trained transformer's instruction encoder.
#[derive(Parser)]
struct Args {
    /// Trained behavior weights folder (teacher and starting point).
    #[arg(long)]
    behavior: PathBuf,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Sampled composition instructions (beside every primitive and constrained one).
    #[arg(long, default_value_t = 6000)]
    compositions: usize,
    /// Sampled parallel compositions ("T while G") beside `--compositions`, each in
    /// `--wordings` wordings too: a uniform draw of compositions is parallel 1.3 % of the time.
    /// They are drawn from a random stream of their own, so every other instruction and
    /// wording is the same as without them (and their embeddings stay cached).
    #[arg(long, default_value_t = 0)]
    parallel_compositions: usize,
    /// More sampled composition instructions in their own wording only, anchors that keep the
    /// codes of the grammar where the teacher had them.
    #[arg(long, default_value_t = 0)]
    anchors: usize,
    /// Anchor, beside `--anchors`, every composition of the grammar said canonically (each
    /// part in its primitive's first phrasing, digits, "then" / "while" and the first gerund:
    /// `ilc_behavior::paraphrase::Shape::canonical`), in its own wording: the clause reader
    /// sends every composition it reads to the transformer in that wording, so none of them
    /// may drift from the teacher's code.
    #[arg(long)]
    canonical_anchors: bool,
    /// Share of a primitive or constrained instruction's wordings that say it as a gerund in a
    /// frame ("continue rotating right for 3 seconds"), so that a turn's gerund is not only ever
    /// heard beside a translation. Those instructions' wordings are then drawn from a random
    /// stream of their own, so every other instruction and wording is as without the option.
    #[arg(long, default_value_t = 0.0)]
    single_gerunds: f64,
    /// Wordings per instruction, the instruction itself included.
    #[arg(long, default_value_t = 12)]
    wordings: usize,
    /// More wordings per taught instruction with every part said in the broad verbs
    /// (`ilc_behavior::paraphrase::broad_phrasings`: "pivot", "scoot", "freeze", ...), drawn
    /// from a random stream of their own, so every other instruction and wording is as
    /// without them.
    #[arg(long, default_value_t = 0)]
    broad_wordings: usize,
    /// Teach every wording but the broad and written ones the teacher's own code of it
    /// (learning without forgetting), so that only those move the encoder towards their
    /// instructions' codes and every wording the teacher reads keeps its meaning.
    #[arg(long, conflicts_with = "keep_single_codes")]
    keep_wide_codes: bool,
    /// Teach every wording of a primitive or constrained instruction the teacher's own code of
    /// it, so that only the compositions' wordings move the encoder towards their instructions'
    /// codes and every single command keeps the meaning the teacher gives it.
    #[arg(long)]
    keep_single_codes: bool,
    /// Times each primitive and constrained instruction's own wording is taught per epoch
    /// (1: as often as each of its other wordings), so that the grammar's few short
    /// instructions keep the teacher's codes among many compositions.
    #[arg(long, default_value_t = 1)]
    own_repeats: usize,
    /// Times each wording of a parallel composition of a side-step and a turn the other way
    /// ("step right while turning left") is taught per epoch (1: as often as any other), so
    /// that the encoder must tell apart wordings of the two such instructions, which the
    /// order-aware embedding puts close together ("step right and turn left at the same time"
    /// and its swap).
    #[arg(long, default_value_t = 1)]
    mixed_parallel_repeats: usize,
    /// JSON Lines of written paraphrases, `{"text": ..., "canonical": ...}` (may be given more
    /// than once): each text, in the stack's reading form (`ilc_behavior::lexicon::reading_form`),
    /// is taught as one more wording of its instruction, `--written-repeats` times per epoch; a
    /// composition is taught clause by clause, each clause as a wording of the single
    /// instruction it says (`ilc_behavior::clauses::labelled_clauses`), as the stack reads it;
    /// one that does not split at all, whole, as a wording of its composition (read whole by the
    /// stack too); one that splits otherwise than its canonical instruction is joined is listed
    /// in `written_unsplit.txt` and not taught.
    #[arg(long)]
    written_wordings: Vec<PathBuf>,
    /// Times each written wording is taught per epoch.
    #[arg(long, default_value_t = 1)]
    written_repeats: usize,
    /// Epochs.
    #[arg(long, default_value_t = 20)]
    epochs: usize,
    /// Wordings per step.
    #[arg(long, default_value_t = 256)]
    batch_size: usize,
    /// Adam's step size.
    #[arg(long, default_value_t = 3e-4)]
    learning_rate: f64,
    /// Weight of the (frozen) program probe's loss on the student's codes (0: none).
    #[arg(long, default_value_t = 0.0)]
    probe_weight: f64,
    /// Hidden size of an instruction adapter to add before the encoder (0: none; weights with
    /// an adapter keep theirs).
    #[arg(long, default_value_t = 0)]
    adapter: usize,
    /// Deviation of the Gaussian noise added to each standardised wording embedding at each
    /// step (0: none).
    #[arg(long, default_value_t = 0.0)]
    embedding_noise: f64,
    /// Start the student encoder afresh (seeded uniform weights, zero biases) once the
    /// teacher's codes are taken, instead of from the teacher's own encoder.
    #[arg(long)]
    fresh_encoder: bool,
    /// Seed of the instructions, wordings and batch order.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Sentence-embedding model (default: all-MiniLM-L6-v2); it must be the weights' own.
    #[arg(long)]
    model: Option<String>,
    /// Embedding cache file, reused across runs (default: none).
    #[arg(long)]
    embedding_cache: Option<PathBuf>,
    /// Threads that embed (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Embed with order-aware pooling (`ilc_language::Pooling::MeanAndHalfDifference`: the mean
    /// over all tokens beside the difference of the means over each half, twice the model's
    /// width) instead of the model's own; the weights record it, and the stack's examples pick
    /// it from them.
    #[arg(long)]
    order_aware_pooling: bool,
}

/// The `(text, canonical)` pairs of a JSON Lines file of written paraphrases.
fn written_wordings(path: &std::path::Path) -> anyhow::Result<Vec<(String, String)>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading written wordings from {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(k, line)| {
            let value: serde_json::Value = serde_json::from_str(line)
                .with_context(|| format!("{} line {}: not JSON", path.display(), k + 1))?;
            match (value["text"].as_str(), value["canonical"].as_str()) {
                (Some(text), Some(canonical)) => Ok((text.to_string(), canonical.to_string())),
                _ => anyhow::bail!(
                    "{} line {}: needs string fields \"text\" and \"canonical\"",
                    path.display(),
                    k + 1
                ),
            }
        })
        .collect()
}

/// The `draws` not in `taken`, sorted, each once.
fn new_distinct<'a>(
    draws: impl Iterator<Item = &'a str>,
    taken: &std::collections::HashSet<String>,
) -> Vec<String> {
    let mut out: Vec<String> = draws
        .filter(|i| !taken.contains(*i))
        .map(str::to_string)
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        (0.0..=1.0).contains(&args.single_gerunds),
        "--single-gerunds is a share: give a number from 0 to 1, not {}",
        args.single_gerunds
    );
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let short: std::collections::HashSet<&str> = [Category::Primitive, Category::Constrained]
        .iter()
        .flat_map(|&c| generator::instructions(c).iter().map(String::as_str))
        .collect();
    let mut instructions: Vec<String> = short.iter().map(|s| s.to_string()).collect();
    instructions.extend(
        (0..args.compositions).map(|_| generator::sample(Category::Composition, &mut rng).into()),
    );
    instructions.sort_unstable();
    instructions.dedup();
    let mut wordings = instructions
        .iter()
        .map(|i| paraphrase::wide_wordings(i, args.wordings.max(1), 0.0, &mut rng))
        .collect::<Result<Vec<_>, _>>()?;
    if args.single_gerunds > 0.0 {
        let mut gerund_rng = ChaCha8Rng::seed_from_u64(args.seed);
        gerund_rng.set_stream(2);
        for (instruction, said) in instructions.iter().zip(&mut wordings) {
            if short.contains(instruction.as_str()) {
                *said = paraphrase::wide_wordings(
                    instruction,
                    args.wordings.max(1),
                    args.single_gerunds,
                    &mut gerund_rng,
                )?;
            }
        }
    }
    let paraphrased: std::collections::HashSet<String> = instructions.iter().cloned().collect();
    let canonical = generator::instructions(Category::Composition)
        .iter()
        .map(String::as_str)
        .filter(|i| args.canonical_anchors && Shape::of(i).is_ok_and(|s| s.canonical() == *i));
    let mut anchors = new_distinct(
        (0..args.anchors)
            .map(|_| generator::sample(Category::Composition, &mut rng))
            .chain(canonical),
        &paraphrased,
    );
    let mut parallel_rng = ChaCha8Rng::seed_from_u64(args.seed);
    parallel_rng.set_stream(1);
    let parallel = new_distinct(
        (0..args.parallel_compositions).map(|_| generator::sample_parallel(&mut parallel_rng)),
        &paraphrased,
    );
    let parallel_count = parallel.len();
    for instruction in &parallel {
        wordings.push(paraphrase::wide_wordings(
            instruction,
            args.wordings.max(1),
            0.0,
            &mut parallel_rng,
        )?);
    }
    let taught_parallel: std::collections::HashSet<&String> = parallel.iter().collect();
    anchors.retain(|a| !taught_parallel.contains(a));
    instructions.extend(parallel);
    let mut broad_texts = std::collections::HashSet::new();
    if args.broad_wordings > 0 {
        let mut broad_rng = ChaCha8Rng::seed_from_u64(args.seed);
        broad_rng.set_stream(3);
        for (instruction, said) in instructions.iter().zip(&mut wordings) {
            let broad =
                paraphrase::broad_wordings(instruction, args.broad_wordings, &mut broad_rng)?;
            broad_texts.extend(broad.iter().cloned());
            said.extend(broad);
        }
    }
    let mut written_count = 0;
    let mut written_texts = std::collections::HashSet::new();
    let mut unsplit = Vec::new();
    for path in &args.written_wordings {
        for (text, canonical) in written_wordings(path)? {
            let said = reading_form(&text);
            let taught = if short.contains(canonical.as_str()) {
                vec![(canonical.clone(), said)]
            } else if let Some(clauses) = labelled_clauses(&said, &canonical) {
                clauses
                    .into_iter()
                    .map(|(part, clause)| (Shape::Single(part).canonical(), clause))
                    .collect()
            } else {
                ilc_behavior::parse(&canonical).with_context(|| {
                    format!(
                        "{}: '{canonical}' is not an instruction of the grammar",
                        path.display()
                    )
                })?;
                if split(&said).is_some() {
                    unsplit.push(format!("{text}\t{canonical}"));
                    continue;
                }
                vec![(canonical.clone(), said)]
            };
            for (instruction, said) in taught {
                let index = match instructions.iter().position(|i| *i == instruction) {
                    Some(index) => index,
                    None => {
                        instructions.push(instruction.clone());
                        wordings.push(vec![instruction]);
                        instructions.len() - 1
                    }
                };
                written_texts.insert(said.clone());
                wordings[index].extend(std::iter::repeat_n(said, args.written_repeats.max(1)));
            }
            written_count += 1;
        }
    }
    if !unsplit.is_empty() {
        eprintln!(
            "{} written compositions split otherwise than their canonical instruction is joined (not taught; listed in written_unsplit.txt)",
            unsplit.len()
        );
    }
    anchors.retain(|a| !instructions.contains(a));
    wordings.extend(anchors.iter().map(|a| vec![a.clone()]));
    let anchor_count = anchors.len();
    instructions.extend(anchors);
    let mut texts: Vec<&str> = wordings.iter().flatten().map(String::as_str).collect();
    texts.sort_unstable();
    texts.dedup();
    eprintln!(
        "{} wordings of {} instructions ({} distinct texts)",
        wordings.iter().map(Vec::len).sum::<usize>(),
        instructions.len(),
        texts.len()
    );
    let inner = load_embedder(
        args.model.as_deref(),
        args.order_aware_pooling
            .then_some(Pooling::MeanAndHalfDifference),
    )?;
    let embedder = match &args.embedding_cache {
        Some(path) => CachedEmbedder::with_file(inner, path)?,
        None => CachedEmbedder::in_memory(inner),
    };
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let vectors = embed_with_bar(&embedder, &texts, threads, "wordings")?;
    embedder.save()?;
    let by_text: std::collections::HashMap<&str, Vec<f32>> =
        texts.iter().copied().zip(vectors).collect();
    let mut examples = Vec::new();
    for (instruction, wordings) in instructions.iter().zip(&wordings) {
        let program = ilc_behavior::parse(instruction)?;
        let repeats = if short.contains(instruction.as_str()) {
            args.own_repeats.max(1)
        } else {
            1
        };
        let own = std::iter::repeat_n(instruction, repeats - 1);
        let wording_repeats = if args.mixed_parallel_repeats > 1
            && paraphrase::Shape::of(instruction)?.turns_against_its_side_step()
        {
            args.mixed_parallel_repeats
        } else {
            1
        };
        let repeated = wordings
            .iter()
            .flat_map(|w| std::iter::repeat_n(w, wording_repeats));
        for wording in repeated.chain(own) {
            examples.push(DistillationExample {
                instruction: instruction.clone(),
                program: program.clone(),
                wording_embedding: by_text[wording.as_str()].clone(),
                instruction_embedding: by_text[instruction.as_str()].clone(),
                keep_own_code: (args.keep_wide_codes
                    && !broad_texts.contains(wording)
                    && !written_texts.contains(wording))
                    || (args.keep_single_codes && short.contains(instruction.as_str())),
            });
        }
    }
    let config = DistillationConfig {
        batch_size: args.batch_size,
        learning_rate: args.learning_rate,
        probe_weight: args.probe_weight,
        seed: args.seed,
        adapter_hidden: args.adapter,
        embedding_noise: args.embedding_noise,
        fresh_encoder: args.fresh_encoder,
        ..DistillationConfig::default()
    };
    let mut distiller =
        InstructionDistiller::new(&args.behavior, embedder.model_id(), &examples, config)
            .with_context(|| format!("starting from {}", args.behavior.display()))?;
    std::fs::create_dir_all(&args.out)?;
    let (taught, anchored) = instructions.split_at(instructions.len() - anchor_count);
    for (name, list) in [
        ("taught.txt", taught),
        ("anchors.txt", anchored),
        ("written_unsplit.txt", &unsplit),
    ] {
        std::fs::write(args.out.join(name), list.join("\n") + "\n")?;
    }
    let csv_path = args.out.join("distillation.csv");
    let mut csv = std::fs::File::create(&csv_path)?;
    writeln!(
        csv,
        "epoch,train_loss,held_out_loss,held_out_probe_accuracy,held_out_instruction_loss,held_out_instruction_probe_accuracy,seconds"
    )?;
    let row = |csv: &mut std::fs::File, epoch: usize, train: f64, fit: HeldOutFit, s: f64| {
        let (w, i) = (fit.wordings, fit.instructions);
        writeln!(
            csv,
            "{epoch},{train},{},{},{},{},{s:.1}",
            w.loss, w.probe_accuracy, i.loss, i.probe_accuracy
        )
    };
    let start = distiller.held_out_fit()?;
    row(&mut csv, 0, f64::NAN, start, 0.0)?;
    let (train, held_out) = distiller.sizes();
    eprintln!(
        "{train} training and {held_out} held-out wordings; {}: held-out loss {:.4}, probe accuracy {:.3} (on the instructions' own wordings {:.3})",
        if args.fresh_encoder {
            "fresh student"
        } else {
            "teacher"
        },
        start.wordings.loss,
        start.wordings.probe_accuracy,
        start.instructions.probe_accuracy
    );
    let bar = ProgressBar::new(args.epochs as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] epoch {pos}/{len} {msg}",
    )?);
    let provenance = format!(
        "instruction encoder distilled by distill_instructions on {} instructions ({} compositions and {} more parallel ones sampled, {parallel_count} of them new) in {} wide wordings and {} broad ones each and {} anchor compositions in their own wording (every canonical one among them: {}), primitive and constrained instructions' own wordings {} times and said as gerunds in a share {} of their wordings ({train} training / {held_out} held-out wordings), embedder {}, adapter {} (0: none added), {} epochs, batch {}, lr {}, probe weight {}, embedding noise {}, fresh encoder {}, wide wordings keeping their own codes {}, single commands' wordings keeping their own codes {}, mixed-direction parallels' wordings {} times, {written_count} written wordings (compositions clause by clause) {} times ({}), seed {}",
        instructions.len() - anchor_count,
        args.compositions,
        args.parallel_compositions,
        args.wordings,
        args.broad_wordings,
        anchor_count,
        args.canonical_anchors,
        args.own_repeats.max(1),
        args.single_gerunds,
        embedder.model_id(),
        args.adapter,
        args.epochs,
        args.batch_size,
        args.learning_rate,
        args.probe_weight,
        args.embedding_noise,
        args.fresh_encoder,
        args.keep_wide_codes,
        args.keep_single_codes,
        args.mixed_parallel_repeats.max(1),
        args.written_repeats.max(1),
        if args.written_wordings.is_empty() {
            "none".to_string()
        } else {
            args.written_wordings
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        },
        args.seed
    );
    for _ in 0..args.epochs {
        let stats = distiller.epoch()?;
        row(
            &mut csv,
            stats.epoch,
            stats.train_loss,
            stats.held_out,
            stats.seconds,
        )?;
        csv.flush()?;
        distiller.save(
            &args.out,
            &format!("{provenance}; saved after epoch {}", stats.epoch),
        )?;
        let (w, i) = (stats.held_out.wordings, stats.held_out.instructions);
        let message = format!(
            "train loss {:.4}, held-out loss {:.4}, probe {:.3}; own wordings: loss {:.4}, probe {:.3}",
            stats.train_loss, w.loss, w.probe_accuracy, i.loss, i.probe_accuracy
        );
        eprintln!("epoch {}: {message}", stats.epoch);
        bar.set_message(message);
        bar.inc(1);
    }
    bar.finish();
    println!(
        "weights in {}, curve in {}",
        args.out.display(),
        csv_path.display()
    );
    Ok(())
}
