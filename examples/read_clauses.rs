//! How instructions outside the grammar are read clause by clause, without physics.
//!
//! `cargo run --release --example read_clauses -- --commands assets/language/paraphrases_fresh51.jsonl [--commands ...] --json reading.json [--behavior DIR]`
//!
//! Each line of `--commands` is `{"text": ..., "canonical": ...}`. For every text the example
//! says whether it splits into two clauses (`ilc_behavior::clauses::split`), how the
//! transformer's instruction encoder reads each clause, the canonical instruction it is read as,
//! and whether that means the line's `canonical` program; and the nearest single instruction
//! to the text's embedding, whole (`nearest_single`) and as the stack reads it
//! (`nearest_single_read`: its `reading_form`, or the composition it is read as). Per category it counts the lines read
//! clause by clause and those read right; a single command read as a composition is a false
//! split. `in_grammar_as_typed` / `in_grammar_read` say whether the text, as typed or in its
//! reading form, is already an instruction of the grammar (a paraphrase set should have none);
//! `to_transformer` is the text whose embedding drives the transformer (`LoadedStack::read`).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Parser;
use ilc::stack::{DEFAULT_BEHAVIOR, DEFAULT_POLICY, LoadedStack};
use ilc_behavior::clauses::{ClauseReader, split};
use ilc_behavior::lexicon::reading_form;
use ilc_behavior::paraphrase::Shape;
use ilc_behavior::parse;

/// Clause-by-clause readings of paraphrased commands.
#[derive(Parser)]
struct Args {
    /// JSON Lines of {"text", "canonical"} (repeat for several files).
    #[arg(long, required = true)]
    commands: Vec<PathBuf>,
    /// Where to write the readings.
    #[arg(long)]
    json: PathBuf,
    /// Behavior transformer folder (its instruction encoder reads the clauses).
    #[arg(long, default_value = DEFAULT_BEHAVIOR)]
    behavior: PathBuf,
    /// Locomotion policy folder (loaded with the stack; not run).
    #[arg(long, default_value = DEFAULT_POLICY)]
    policy: PathBuf,
    /// Embedder (default: the installed all-MiniLM-L6-v2).
    #[arg(long)]
    model: Option<String>,
}

/// Lines, lines read clause by clause, and those read as the canonical program, per category.
#[derive(Default, serde::Serialize)]
struct Counts {
    lines: usize,
    read_by_clauses: usize,
    read_right: usize,
}

/// The median of `values` (0 when empty).
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(0.0)
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let loaded = LoadedStack::load(&args.policy, &args.behavior, args.model.as_deref())?;
    let start = Instant::now();
    let reader = loaded.clause_reader()?;
    let reader_ms = start.elapsed().as_secs_f64() * 1e3;
    let reader_wordings = ClauseReader::wordings().len();
    let mut read_ms = Vec::new();
    let mut whole_ms = Vec::new();
    let mut counts: BTreeMap<String, Counts> = BTreeMap::new();
    let mut lines = Vec::new();
    for path in &args.commands {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        for (k, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let where_ = || format!("{} line {}", path.display(), k + 1);
            let value: serde_json::Value =
                serde_json::from_str(line).with_context(|| format!("{}: not JSON", where_()))?;
            let (Some(said), Some(canonical)) =
                (value["text"].as_str(), value["canonical"].as_str())
            else {
                anyhow::bail!(
                    "{}: needs string fields \"text\" and \"canonical\"",
                    where_()
                );
            };
            let program = parse(canonical).map_err(|e| {
                anyhow::anyhow!(
                    "{}: canonical '{canonical}' is not in the grammar: {e}",
                    where_()
                )
            })?;
            let category = format!("{:?}", program.category);
            let start = Instant::now();
            let (read_embedding, reading) =
                loaded.instruction_embedding(said, Some(&reader), &[])?;
            let read_elapsed = start.elapsed().as_secs_f64() * 1e3;
            let read_as = reading.as_ref().and_then(|r| r.canonical.clone());
            let right = read_as
                .as_ref()
                .is_some_and(|c| parse(c).is_ok_and(|p| p.segments == program.segments));
            let entry = counts.entry(category.clone()).or_default();
            entry.lines += 1;
            entry.read_by_clauses += usize::from(read_as.is_some());
            entry.read_right += usize::from(right);
            let start = Instant::now();
            let (whole, _) = loaded.instruction_embedding(said, None, &[])?;
            if reading.is_some() {
                read_ms.push(read_elapsed);
                whole_ms.push(start.elapsed().as_secs_f64() * 1e3);
            }
            let nearest_single =
                Shape::Single(reader.read(&loaded.behavior, &whole)?.instruction).canonical();
            let nearest_single_read =
                Shape::Single(reader.read(&loaded.behavior, &read_embedding)?.instruction)
                    .canonical();
            let (to_transformer, _) = loaded
                .read(&reader, said)
                .with_context(|| format!("reading {}", where_()))?;
            let read_text = reading_form(said);
            let split = split(&read_text);
            lines.push(serde_json::json!({
                "file": path,
                "text": said,
                "reading_form": read_text,
                "to_transformer": to_transformer,
                "in_grammar_as_typed": parse(said).is_ok(),
                "in_grammar_read": parse(&read_text).is_ok(),
                "canonical": canonical,
                "category": category,
                "split": split.map(|s| serde_json::json!({ "first": s.first, "second": s.second, "relation": format!("{:?}", s.relation) })),
                "read_as": read_as,
                "clauses": reading.as_ref().map(|r| serde_json::json!([
                    { "clause": r.first.0, "read_as": Shape::Single(r.first.1.instruction).canonical(), "distance": r.first.1.distance },
                    { "clause": r.second.0, "read_as": Shape::Single(r.second.1.instruction).canonical(), "distance": r.second.1.distance },
                ])),
                "read_right": right,
                "nearest_single": nearest_single,
                "nearest_single_read": nearest_single_read,
            }));
        }
    }
    for (category, c) in &counts {
        println!(
            "{category:12} {:4} lines, {:4} read clause by clause, {:4} of them right",
            c.lines, c.read_by_clauses, c.read_right
        );
    }
    let (read_median, whole_median) = (median(&mut read_ms), median(&mut whole_ms));
    println!(
        "reader of {reader_wordings} wordings built in {reader_ms:.0} ms; per line that splits, median {read_median:.2} ms read clause by clause and embedded, {whole_median:.2} ms embedded whole"
    );
    let report = serde_json::json!({
        "reader_wordings": reader_wordings,
        "reader_build_ms": reader_ms,
        "median_read_ms": read_median,
        "median_whole_sentence_ms": whole_median,
        "behavior": args.behavior,
        "commands": args.commands,
        "categories": counts,
        "lines": lines,
    });
    std::fs::write(&args.json, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", args.json.display()))?;
    Ok(())
}
