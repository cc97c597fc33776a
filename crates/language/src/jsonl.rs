//! The JSON Lines embedding tool behind `examples/embed.rs`: reads lines `{"text": ...}`, writes
//! lines `{"text": ..., "embedding": [f32; dim]}` in input order. A line that is not valid UTF-8,
//! not JSON, has no string `text`, or fails to embed is reported with its (1-based) line number
//! and skipped; the run goes on with the next line. Blank lines are ignored.

use std::io::{BufRead, Write};
use std::path::PathBuf;

use crate::{
    CacheFileStatus, CachedEmbedder, Device, Embedder, LanguageError, ModelSource, Pooling,
    load_pooled,
};

/// A skipped input line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineError {
    /// 1-based line number in the input.
    pub line: usize,
    /// Why it was skipped.
    pub message: String,
}

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

/// Counts of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct JsonlSummary {
    /// Lines embedded and written.
    pub embedded: usize,
    /// Lines reported and skipped.
    pub skipped: usize,
}

#[derive(serde::Deserialize)]
struct InputLine {
    text: String,
}

#[derive(serde::Serialize)]
struct OutputLine<'a> {
    text: &'a str,
    embedding: &'a [f32],
}

/// Embeds the JSON Lines of `input` into `output`, `batch` texts at a time, calling `on_error`
/// for every skipped line (see the module docs).
///
/// # Errors
/// [`LanguageError::Io`] if reading `input` or writing `output` fails;
/// [`LanguageError::InvalidOption`] if `batch` is 0. Bad lines are not errors.
pub fn embed_jsonl<R: BufRead, W: Write>(
    mut input: R,
    output: &mut W,
    embedder: &dyn Embedder,
    batch: usize,
    on_error: &mut dyn FnMut(&LineError),
) -> Result<JsonlSummary, LanguageError> {
    if batch == 0 {
        return Err(LanguageError::InvalidOption {
            option: "batch",
            value: "0".to_owned(),
            expected: "at least 1".to_owned(),
        });
    }
    let mut summary = JsonlSummary::default();
    let mut pending: Vec<(usize, String)> = Vec::with_capacity(batch);
    let mut raw = Vec::new();
    let mut line = 0;
    loop {
        raw.clear();
        let read = input
            .read_until(b'\n', &mut raw)
            .map_err(LanguageError::io("read", "<input>"))?;
        if read == 0 {
            break;
        }
        line += 1;
        let mut skip = |message: String| {
            summary.skipped += 1;
            on_error(&LineError { line, message });
        };
        let Ok(text) = std::str::from_utf8(&raw) else {
            skip("not valid UTF-8".to_owned());
            continue;
        };
        if text.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<InputLine>(text) {
            Ok(parsed) => pending.push((line, parsed.text)),
            Err(err) => {
                skip(format!("not a JSON object with a string \"text\": {err}"));
                continue;
            }
        }
        if pending.len() == batch {
            flush(&mut pending, output, embedder, &mut summary, on_error)?;
        }
    }
    flush(&mut pending, output, embedder, &mut summary, on_error)?;
    output
        .flush()
        .map_err(LanguageError::io("flush", "<output>"))?;
    Ok(summary)
}

/// Embeds and writes the pending lines; if the batch fails, retries them one by one so that only
/// the failing lines are skipped.
fn flush<W: Write>(
    pending: &mut Vec<(usize, String)>,
    output: &mut W,
    embedder: &dyn Embedder,
    summary: &mut JsonlSummary,
    on_error: &mut dyn FnMut(&LineError),
) -> Result<(), LanguageError> {
    if pending.is_empty() {
        return Ok(());
    }
    let texts: Vec<&str> = pending.iter().map(|(_, text)| text.as_str()).collect();
    let results: Vec<Result<Vec<f32>, LanguageError>> = match embedder.embed_batch(&texts) {
        Ok(embeddings) if embeddings.len() == texts.len() => {
            embeddings.into_iter().map(Ok).collect()
        }
        _ => texts.iter().map(|text| embedder.embed(text)).collect(),
    };
    for ((line, text), result) in pending.iter().zip(results) {
        match result {
            Ok(embedding) => {
                let record = OutputLine {
                    text,
                    embedding: &embedding,
                };
                serde_json::to_writer(&mut *output, &record)
                    .map_err(std::io::Error::from)
                    .and_then(|()| output.write_all(b"\n"))
                    .map_err(LanguageError::io("write", "<output>"))?;
                summary.embedded += 1;
            }
            Err(err) => {
                summary.skipped += 1;
                on_error(&LineError {
                    line: *line,
                    message: err.to_string(),
                });
            }
        }
    }
    pending.clear();
    Ok(())
}

/// Options of [`run_embed_tool`], one per command-line flag of `examples/embed.rs`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EmbedToolOptions {
    /// JSON Lines input file; `None` reads standard input.
    pub input: Option<PathBuf>,
    /// A model directory or hub id; `None` is the default model ([`crate::default_model_dir`]).
    pub model: Option<String>,
    /// An embedding cache file to read and update; `None` caches nothing.
    pub cache: Option<PathBuf>,
    /// Texts embedded at once.
    pub batch: usize,
    /// A BERT-family model's pooling ([`crate::BertOptions::pooling`]); `None`: the model's own.
    pub pooling: Option<Pooling>,
}

impl Default for EmbedToolOptions {
    fn default() -> Self {
        Self {
            input: None,
            model: None,
            cache: None,
            batch: 32,
            pooling: None,
        }
    }
}

/// The `embed` tool: loads the model on the CPU, embeds `options.input` (or stdin) to `output`,
/// and writes skipped lines, cache notices and a summary to `log`.
///
/// # Errors
/// Model loading errors, [`LanguageError::Io`] for the input, output or cache file.
pub fn run_embed_tool<W: Write, L: Write>(
    options: &EmbedToolOptions,
    output: &mut W,
    log: &mut L,
) -> Result<JsonlSummary, LanguageError> {
    let source = match &options.model {
        Some(model) => ModelSource::parse(model)?,
        None => ModelSource::default_model()?,
    };
    let embedder = load_pooled(&source, options.pooling, &Device::Cpu)?;
    note(
        log,
        &format!(
            "model {} ({}-d) from {source}",
            embedder.model_id(),
            embedder.dim()
        ),
    );
    let cached = match &options.cache {
        Some(path) => {
            let cached = CachedEmbedder::with_file(embedder, path)?;
            if let CacheFileStatus::Rebuilt(problem) = cached.file_status() {
                let path = path.display();
                note(
                    log,
                    &format!("ignoring the cache file {path} ({problem:?}); it will be rewritten"),
                );
            }
            cached
        }
        None => CachedEmbedder::in_memory(embedder),
    };
    let mut on_error = |error: &LineError| note(log, &format!("skipped {error}"));
    let summary = match &options.input {
        Some(path) => {
            let file = std::fs::File::open(path).map_err(LanguageError::io("open", path))?;
            let reader = std::io::BufReader::new(file);
            embed_jsonl(reader, output, &cached, options.batch, &mut on_error)?
        }
        None => embed_jsonl(
            std::io::stdin().lock(),
            output,
            &cached,
            options.batch,
            &mut on_error,
        )?,
    };
    cached.save()?;
    let JsonlSummary { embedded, skipped } = summary;
    note(
        log,
        &format!("{embedded} line(s) embedded, {skipped} skipped"),
    );
    Ok(summary)
}

/// Writes one diagnostic line. The log is diagnostics only: failing to write it must not stop
/// the run, so its errors are dropped.
fn note<L: Write>(log: &mut L, message: &str) {
    let _ = writeln!(log, "embed: {message}");
}
