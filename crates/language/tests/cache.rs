//! The embedding cache, in memory and on disk, around a counting stand-in model (no weights
//! needed): hits skip the model, files round-trip, and corrupt or foreign files are detected,
//! ignored and rewritten.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use ilc_language::{CacheFileProblem, CacheFileStatus, CachedEmbedder, Embedder, LanguageError};

/// A deterministic stand-in: the embedding of a text is derived from its bytes.
struct Counting {
    id: String,
    dim: usize,
    texts_embedded: AtomicUsize,
}

impl Counting {
    fn new(id: &str, dim: usize) -> Self {
        Self {
            id: id.to_owned(),
            dim,
            texts_embedded: AtomicUsize::new(0),
        }
    }

    fn calls(&self) -> usize {
        self.texts_embedded.load(Ordering::SeqCst)
    }
}

impl Embedder for Counting {
    fn dim(&self) -> usize {
        self.dim
    }

    fn model_id(&self) -> &str {
        &self.id
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        self.texts_embedded.fetch_add(1, Ordering::SeqCst);
        let seed = text
            .bytes()
            .fold(17u32, |h, b| h.wrapping_mul(31) ^ u32::from(b));
        Ok((0..self.dim)
            .map(|i| ((seed as usize + i * 7919) % 1000) as f32 / 1000.0)
            .collect())
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        texts.iter().map(|text| self.embed(text)).collect()
    }
}

/// A fresh path under cargo's per-target temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ilc-language-cache-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn leftover_temporaries(path: &std::path::Path) -> Vec<String> {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .filter_map(|entry| entry.ok())
        .map(|entry| entry.file_name().to_string_lossy().into_owned())
        .filter(|file| file.starts_with(&format!(".{name}")))
        .collect()
}

#[test]
fn memory_hits_skip_the_model() {
    let cache = CachedEmbedder::in_memory(Counting::new("m", 8));
    let a = cache.embed("walk forward").unwrap();
    let b = cache.embed("walk forward").unwrap();
    assert_eq!(a, b);
    assert_eq!(cache.inner().calls(), 1);
    assert_eq!(cache.get("walk forward").as_deref(), Some(&a[..]));
    assert!(cache.get("stop").is_none());

    let batch = cache
        .embed_batch(&["stop", "walk forward", "stop", "turn left"])
        .unwrap();
    assert_eq!(
        cache.inner().calls(),
        3,
        "duplicates and hits are not recomputed"
    );
    assert_eq!(batch[0], batch[2]);
    assert_eq!(batch[1], a);
    assert_eq!(batch[3], cache.inner().embed("turn left").unwrap());
    assert_eq!(cache.len(), 3);
    assert_eq!(cache.model_id(), "m");
    assert_eq!(cache.file_status(), &CacheFileStatus::MemoryOnly);
    assert_eq!(cache.save().unwrap(), 0);
}

#[test]
fn a_file_round_trips_and_is_written_atomically() {
    let path = scratch("round-trip.bin");
    let texts = ["walk forward", "", "向前走", "a\u{0}b"];
    let first = CachedEmbedder::with_file(Counting::new("m", 16), &path).unwrap();
    assert_eq!(first.file_status(), &CacheFileStatus::Absent);
    let embedded = first.embed_batch(&texts).unwrap();
    assert_eq!(first.save().unwrap(), 4);
    assert!(leftover_temporaries(&path).is_empty());

    let second = CachedEmbedder::with_file(Counting::new("m", 16), &path).unwrap();
    assert_eq!(
        second.file_status(),
        &CacheFileStatus::Loaded { entries: 4 }
    );
    assert_eq!(second.embed_batch(&texts).unwrap(), embedded);
    assert_eq!(second.inner().calls(), 0, "everything came from the file");
}

#[test]
fn saves_of_two_caches_on_one_file_are_merged() {
    let path = scratch("merge.bin");
    let a = CachedEmbedder::with_file(Counting::new("m", 4), &path).unwrap();
    let b = CachedEmbedder::with_file(Counting::new("m", 4), &path).unwrap();
    a.embed("walk forward").unwrap();
    b.embed("turn left").unwrap();
    assert_eq!(a.save().unwrap(), 1);
    assert_eq!(b.save().unwrap(), 2);
    let c = CachedEmbedder::with_file(Counting::new("m", 4), &path).unwrap();
    assert_eq!(c.file_status(), &CacheFileStatus::Loaded { entries: 2 });
}

/// Writes a valid two-entry file for model "m", 8-d, and returns its bytes.
fn valid_file(path: &std::path::Path) -> Vec<u8> {
    let cache = CachedEmbedder::with_file(Counting::new("m", 8), path).unwrap();
    cache.embed_batch(&["walk forward", "stop"]).unwrap();
    cache.save().unwrap();
    std::fs::read(path).unwrap()
}

/// Opens `path` for model "m", 8-d, expects `problem`, and checks that the file is rebuilt.
fn expect_rebuilt(path: &std::path::Path, problem: CacheFileProblem) {
    let cache = CachedEmbedder::with_file(Counting::new("m", 8), path).unwrap();
    assert_eq!(cache.file_status(), &CacheFileStatus::Rebuilt(problem));
    assert!(cache.is_empty(), "nothing from a bad file is trusted");
    cache.embed("turn left").unwrap();
    assert_eq!(cache.save().unwrap(), 1);
    let reopened = CachedEmbedder::with_file(Counting::new("m", 8), path).unwrap();
    assert_eq!(
        reopened.file_status(),
        &CacheFileStatus::Loaded { entries: 1 }
    );
}

#[test]
fn a_corrupt_file_is_detected_and_rebuilt() {
    let path = scratch("corrupt.bin");
    let mut bytes = valid_file(&path);
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    expect_rebuilt(&path, CacheFileProblem::ChecksumMismatch);
}

#[test]
fn a_truncated_file_is_detected_and_rebuilt() {
    let path = scratch("truncated.bin");
    let bytes = valid_file(&path);
    std::fs::write(&path, &bytes[..bytes.len() - 13]).unwrap();
    expect_rebuilt(&path, CacheFileProblem::ChecksumMismatch);
    std::fs::write(&path, &bytes[..10]).unwrap();
    expect_rebuilt(&path, CacheFileProblem::BadLength);
}

#[test]
fn a_file_that_is_no_cache_is_detected_and_rebuilt() {
    let path = scratch("not-a-cache.bin");
    std::fs::write(&path, b"{\"text\": \"walk forward\"}\n").unwrap();
    expect_rebuilt(&path, CacheFileProblem::NotACacheFile);
    std::fs::write(&path, b"").unwrap();
    expect_rebuilt(&path, CacheFileProblem::NotACacheFile);
}

#[test]
fn a_file_of_another_version_is_rebuilt() {
    let path = scratch("version.bin");
    let mut bytes = valid_file(&path);
    bytes[8] = 99;
    std::fs::write(&path, &bytes).unwrap();
    expect_rebuilt(&path, CacheFileProblem::UnsupportedVersion { version: 99 });
}

#[test]
fn a_file_of_another_model_is_rejected_and_rebuilt() {
    let path = scratch("foreign.bin");
    let other = CachedEmbedder::with_file(Counting::new("other-model@0123", 8), &path).unwrap();
    other.embed("walk forward").unwrap();
    other.save().unwrap();
    expect_rebuilt(
        &path,
        CacheFileProblem::ForeignModel {
            model_id: "other-model@0123".to_owned(),
        },
    );

    let path = scratch("foreign-dim.bin");
    let other = CachedEmbedder::with_file(Counting::new("m", 4), &path).unwrap();
    other.embed("walk forward").unwrap();
    other.save().unwrap();
    expect_rebuilt(&path, CacheFileProblem::WrongDimension { dim: 4 });
}

#[test]
fn an_unreadable_path_is_a_typed_error() {
    let dir = scratch("a-directory");
    std::fs::create_dir_all(&dir).unwrap();
    assert!(matches!(
        CachedEmbedder::with_file(Counting::new("m", 8), &dir),
        Err(LanguageError::Io { .. })
    ));
}
