//! Embedding a large batch on several threads: the training sets' tens of thousands of
//! wordings, which one thread embeds in minutes.

use crate::{Embedder, LanguageError};

/// Texts per [`Embedder::embed_batch`] call of [`embed_in_parallel`]; also how often it reports
/// progress.
pub const PARALLEL_CHUNK: usize = 256;

/// Embeds `texts` on `threads` threads: the texts are cut into chunks of [`PARALLEL_CHUNK`]
/// and thread `t` embeds chunks `t, t + threads, ...`, each with one [`Embedder::embed_batch`]
/// call. Element `i` of the result is the embedding of `texts[i]`, equal to what one
/// `embed_batch` call over all the texts gives up to float rounding (bit for bit with the
/// native BERT engine, whose embeddings do not depend on the batch). `on_chunk(n)` is called,
/// from the embedding threads, after each chunk of `n` texts: for a progress bar.
///
/// # Errors
/// The first [`LanguageError`] of any chunk, in chunk order.
pub fn embed_in_parallel<E: Embedder + ?Sized>(
    embedder: &E,
    texts: &[&str],
    threads: usize,
    on_chunk: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Vec<f32>>, LanguageError> {
    let chunks: Vec<&[&str]> = texts.chunks(PARALLEL_CHUNK).collect();
    let threads = threads.clamp(1, chunks.len().max(1));
    let mut per_chunk: Vec<Option<Result<Vec<Vec<f32>>, LanguageError>>> =
        (0..chunks.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let chunks = &chunks;
                scope.spawn(move || {
                    chunks
                        .iter()
                        .enumerate()
                        .skip(t)
                        .step_by(threads)
                        .map(|(k, chunk)| {
                            let result = embedder.embed_batch(chunk);
                            on_chunk(chunk.len());
                            (k, result)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for handle in handles {
            match handle.join() {
                Ok(results) => {
                    for (k, result) in results {
                        per_chunk[k] = Some(result);
                    }
                }
                // An embedder's panic is its own bug; it goes on as the caller's panic.
                Err(payload) => std::panic::resume_unwind(payload),
            }
        }
    });
    let mut out = Vec::with_capacity(texts.len());
    for result in per_chunk.into_iter().flatten() {
        out.extend(result?);
    }
    Ok(out)
}
