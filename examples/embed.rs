//! Embeds language commands: reads JSON Lines `{"text": ...}` from `--input FILE` or stdin and
//! writes JSON Lines `{"text": ..., "embedding": [...]}` to stdout. Malformed lines are reported
//! on stderr with their line number and skipped; the exit status is 1 if any was.
//!
//! ```text
//! echo '{"text": "walk forward"}' | cargo run --release --example embed
//! cargo run --release --example embed -- --input commands.jsonl --model intfloat/e5-mistral-7b-instruct
//! cargo run --release --example embed -- --input commands.jsonl --order-aware-pooling
//! ```
//!
//! `--order-aware-pooling` gives the embeddings the behavior transformers read
//! (`ilc_language::Pooling::MeanAndHalfDifference`, twice the model's width).

use std::path::PathBuf;

use anyhow::bail;
use clap::Parser;
use ilc_language::{EmbedToolOptions, Pooling, run_embed_tool};

/// Embed JSON Lines commands with a sentence embedder.
#[derive(Parser)]
struct Args {
    /// JSON Lines input (one {"text": ...} per line); standard input if absent.
    #[arg(long)]
    input: Option<PathBuf>,
    /// Model directory (Hugging Face layout) or hub id; default: all-MiniLM-L6-v2 from setup.
    #[arg(long)]
    model: Option<String>,
    /// Embedding cache file, read and updated.
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Texts embedded at once.
    #[arg(long, default_value_t = 32)]
    batch: usize,
    /// Pool order-aware (the mean beside the difference of the halves' means) instead of the
    /// model's own pooling, as the shipped behavior transformers' embedder does.
    #[arg(long)]
    order_aware_pooling: bool,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let options = EmbedToolOptions {
        input: args.input,
        model: args.model,
        cache: args.cache,
        batch: args.batch,
        pooling: args
            .order_aware_pooling
            .then_some(Pooling::MeanAndHalfDifference),
    };
    let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
    let summary = run_embed_tool(&options, &mut stdout, &mut std::io::stderr())?;
    if summary.skipped > 0 {
        bail!("{} malformed line(s) skipped", summary.skipped);
    }
    Ok(())
}
