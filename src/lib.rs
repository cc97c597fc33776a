//! Helpers shared by the example binaries in `examples/` (output folders, JSON, plots), so no
//! example copies another's code. The libraries proper live in `crates/`.

pub mod live;
pub mod plot;
pub mod render;
pub mod stack;

/// The configuration of type `T` read from the JSON file at `path` (absent fields keep their
/// defaults when `T` says so), or `T::default()` without a path. `what` names the config in
/// the error message.
///
/// # Errors
/// An unreadable file or JSON that does not parse as `T`, naming the file.
pub fn config_or_default<T: serde::de::DeserializeOwned + Default>(
    path: Option<&std::path::Path>,
    what: &str,
) -> anyhow::Result<T> {
    use anyhow::Context;
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {} as {what}", path.display()))
}

/// Embeds `texts` on `threads` threads behind a progress bar naming `what`; says how long it
/// took on stderr.
///
/// # Errors
/// The embedder's.
pub fn embed_with_bar(
    embedder: &impl ilc_language::Embedder,
    texts: &[&str],
    threads: usize,
    what: &str,
) -> anyhow::Result<Vec<Vec<f32>>> {
    let bar = indicatif::ProgressBar::new(texts.len() as u64);
    bar.set_style(indicatif::ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:30}}] embedding {what} {{pos}}/{{len}}"
    ))?);
    let start = std::time::Instant::now();
    let embeddings =
        ilc_language::embed_in_parallel(embedder, texts, threads, &|n| bar.inc(n as u64))?;
    bar.finish_and_clear();
    eprintln!(
        "embedded {} {what} in {:.0} s on {threads} threads",
        texts.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(embeddings)
}
