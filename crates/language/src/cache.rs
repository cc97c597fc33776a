//! Memoised embeddings: [`CachedEmbedder`] wraps any [`Embedder`] and remembers every vector by
//! (model id, text), in memory and optionally in one file on disk, so that data generation and
//! evaluation, which embed the same few thousand instructions over and over, run the model once
//! per instruction.
//!
//! A cache hit is a hash-map lookup under a read lock and a copy of `dim` floats (well under a
//! microsecond for 384-d). The wrapper is itself an [`Embedder`] with the inner model's id.
//!
//! # File format (little-endian)
//! ```text
//! magic    8 bytes  "ILCEMBC\0"
//! version  u32      1
//! model id u32 byte length, UTF-8 bytes
//! dim      u32
//! count    u64
//! count ×  { text: u32 byte length, UTF-8 bytes; embedding: dim × f32 }
//! checksum u64      64-bit FNV-1a of every byte before it
//! ```
//! A file that fails any check (magic, version, length, checksum, UTF-8) or that belongs to
//! another model id or dimension is never trusted: the cache starts empty, reports why in
//! [`CachedEmbedder::file_status`], and the next [`CachedEmbedder::save`] replaces the file.
//! Saving writes a temporary file in the same directory, syncs it and renames it over the old
//! one, so a crash leaves either the old or the new file; entries another process saved to the
//! same file meanwhile are merged in, not lost.

use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, PoisonError, RwLock};

use crate::source::Fnv1a;
use crate::{Embedder, LanguageError, embed_batch_checked};

const MAGIC: &[u8; 8] = b"ILCEMBC\0";
const VERSION: u32 = 1;

/// What [`CachedEmbedder::with_file`] found on disk.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheFileStatus {
    /// The cache lives in memory only.
    MemoryOnly,
    /// No file yet; [`CachedEmbedder::save`] creates it.
    Absent,
    /// The file was valid and its entries were loaded.
    Loaded {
        /// Number of embeddings read.
        entries: usize,
    },
    /// The file was unusable and is ignored; [`CachedEmbedder::save`] replaces it.
    Rebuilt(CacheFileProblem),
}

/// Why a cache file was not trusted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheFileProblem {
    /// It does not start with the cache magic: not a cache file.
    NotACacheFile,
    /// It was written by another version of the format.
    UnsupportedVersion {
        /// The version found.
        version: u32,
    },
    /// It ends early or has bytes past its end.
    BadLength,
    /// Its checksum does not match its contents.
    ChecksumMismatch,
    /// A text in it is not UTF-8.
    InvalidText,
    /// It holds embeddings of another model.
    ForeignModel {
        /// The model id found in the file.
        model_id: String,
    },
    /// It holds embeddings of another dimension.
    WrongDimension {
        /// The dimension found in the file.
        dim: usize,
    },
}

/// An [`Embedder`] that memoises another one (see the module docs).
pub struct CachedEmbedder<E> {
    inner: E,
    memory: RwLock<HashMap<Box<str>, Arc<[f32]>>>,
    path: Option<PathBuf>,
    status: CacheFileStatus,
    dirty: AtomicBool,
}

impl<E: Embedder + std::fmt::Debug> std::fmt::Debug for CachedEmbedder<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CachedEmbedder")
            .field("inner", &self.inner)
            .field("entries", &self.len())
            .field("path", &self.path)
            .field("status", &self.status)
            .finish_non_exhaustive()
    }
}

impl<E: Embedder> CachedEmbedder<E> {
    /// A cache in memory only.
    pub fn in_memory(inner: E) -> Self {
        Self {
            inner,
            memory: RwLock::new(HashMap::new()),
            path: None,
            status: CacheFileStatus::MemoryOnly,
            dirty: AtomicBool::new(false),
        }
    }

    /// A cache backed by the file at `path`: its entries are loaded if it is a valid cache of
    /// this model, and [`CachedEmbedder::save`] writes it.
    ///
    /// # Errors
    /// [`LanguageError::Io`] if the file exists but cannot be read. An invalid or foreign file
    /// is not an error: see [`CachedEmbedder::file_status`].
    pub fn with_file(inner: E, path: impl Into<PathBuf>) -> Result<Self, LanguageError> {
        let path = path.into();
        let (entries, status) = match read_file(&path, inner.model_id(), inner.dim())? {
            None => (HashMap::new(), CacheFileStatus::Absent),
            Some(Ok(entries)) => {
                let count = entries.len();
                (entries, CacheFileStatus::Loaded { entries: count })
            }
            Some(Err(problem)) => (HashMap::new(), CacheFileStatus::Rebuilt(problem)),
        };
        let rebuilt = matches!(status, CacheFileStatus::Rebuilt(_));
        Ok(Self {
            inner,
            memory: RwLock::new(entries),
            path: Some(path),
            status,
            dirty: AtomicBool::new(rebuilt),
        })
    }

    /// What was found on disk when the cache was opened.
    pub fn file_status(&self) -> &CacheFileStatus {
        &self.status
    }

    /// The wrapped embedder.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The cached embedding of `text`, without running the model.
    pub fn get(&self, text: &str) -> Option<Arc<[f32]>> {
        self.read().get(text).cloned()
    }

    /// Number of cached embeddings.
    pub fn len(&self) -> usize {
        self.read().len()
    }

    /// Whether nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the cache file (atomically; see the module docs) if anything changed since it
    /// was opened or last saved, merging entries another process saved meanwhile. Returns the
    /// number of entries in the file, or 0 for an in-memory cache.
    ///
    /// # Errors
    /// [`LanguageError::Io`] if the file cannot be read, written or renamed.
    pub fn save(&self) -> Result<usize, LanguageError> {
        let Some(path) = &self.path else {
            return Ok(0);
        };
        if !self.dirty.swap(false, Ordering::AcqRel) {
            return Ok(self.len());
        }
        let result = self.merge_and_write(path);
        if result.is_err() {
            self.dirty.store(true, Ordering::Release);
        }
        result
    }

    fn merge_and_write(&self, path: &Path) -> Result<usize, LanguageError> {
        let mut entries: HashMap<Box<str>, Arc<[f32]>> = self.read().clone();
        if let Some(Ok(on_disk)) = read_file(path, self.inner.model_id(), self.inner.dim())? {
            for (text, embedding) in on_disk {
                entries.entry(text).or_insert(embedding);
            }
        }
        let mut texts: Vec<&Box<str>> = entries.keys().collect();
        texts.sort();
        let mut bytes = Vec::with_capacity(64 + entries.len() * (16 + 4 * self.inner.dim()));
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&VERSION.to_le_bytes());
        put_bytes(&mut bytes, self.inner.model_id().as_bytes());
        put_len32(&mut bytes, self.inner.dim());
        bytes.extend_from_slice(&(texts.len() as u64).to_le_bytes());
        for text in &texts {
            put_bytes(&mut bytes, text.as_bytes());
            for x in entries[*text].iter() {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        let mut hash = Fnv1a::new();
        hash.write(&bytes);
        bytes.extend_from_slice(&hash.finish().to_le_bytes());
        write_atomically(path, &bytes)?;
        Ok(texts.len())
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, HashMap<Box<str>, Arc<[f32]>>> {
        // Inserts cannot leave the map half-written, so a poisoned lock still holds a valid map.
        self.memory.read().unwrap_or_else(PoisonError::into_inner)
    }

    fn insert(&self, text: &str, embedding: Vec<f32>) -> Result<Arc<[f32]>, LanguageError> {
        if embedding.len() != self.inner.dim() {
            return Err(LanguageError::DimensionMismatch {
                model_id: self.inner.model_id().to_owned(),
                expected: self.inner.dim(),
                got: embedding.len(),
            });
        }
        let embedding: Arc<[f32]> = embedding.into();
        self.memory
            .write()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(text.into(), embedding.clone());
        self.dirty.store(true, Ordering::Release);
        Ok(embedding)
    }
}

impl<E: Embedder> Embedder for CachedEmbedder<E> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn model_id(&self) -> &str {
        self.inner.model_id()
    }

    fn mean_block_model_id(&self) -> Option<&str> {
        self.inner.mean_block_model_id()
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        if let Some(hit) = self.get(text) {
            return Ok(hit.to_vec());
        }
        let embedding = self.inner.embed(text)?;
        self.insert(text, embedding).map(|e| e.to_vec())
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        let mut found: HashMap<&str, Arc<[f32]>> = HashMap::with_capacity(texts.len());
        let mut missing: Vec<&str> = Vec::new();
        let mut seen: HashSet<&str> = HashSet::new();
        {
            let memory = self.read();
            for &text in texts {
                if found.contains_key(text) {
                    continue;
                }
                match memory.get(text) {
                    Some(hit) => {
                        found.insert(text, hit.clone());
                    }
                    None if seen.insert(text) => missing.push(text),
                    None => {}
                }
            }
        }
        if !missing.is_empty() {
            let computed = embed_batch_checked(&self.inner, &missing)?;
            for (text, embedding) in missing.into_iter().zip(computed) {
                found.insert(text, self.insert(text, embedding)?);
            }
        }
        Ok(texts.iter().map(|text| found[text].to_vec()).collect())
    }
}

/// Appends a `u32` length and the bytes.
fn put_bytes(out: &mut Vec<u8>, bytes: &[u8]) {
    put_len32(out, bytes.len());
    out.extend_from_slice(bytes);
}

fn put_len32(out: &mut Vec<u8>, len: usize) {
    // Texts, ids and dimensions of 4 GiB and more do not occur; saturate rather than wrap, so
    // such a file fails its length check on reading instead of being misread.
    out.extend_from_slice(&u32::try_from(len).unwrap_or(u32::MAX).to_le_bytes());
}

type Entries = HashMap<Box<str>, Arc<[f32]>>;

/// Reads a cache file: `None` if there is none, `Some(Err(problem))` if it is not a valid cache
/// of `model_id` and `dim`.
fn read_file(
    path: &Path,
    model_id: &str,
    dim: usize,
) -> Result<Option<Result<Entries, CacheFileProblem>>, LanguageError> {
    match std::fs::read(path) {
        Ok(bytes) => Ok(Some(parse(&bytes, model_id, dim))),
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(err) => Err(LanguageError::io("read the embedding cache", path)(err)),
    }
}

fn parse(bytes: &[u8], model_id: &str, dim: usize) -> Result<Entries, CacheFileProblem> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(CacheFileProblem::NotACacheFile);
    }
    let mut reader = Reader {
        bytes,
        at: MAGIC.len(),
    };
    let version = reader.u32()?;
    if version != VERSION {
        return Err(CacheFileProblem::UnsupportedVersion { version });
    }
    let body_len = bytes
        .len()
        .checked_sub(8)
        .ok_or(CacheFileProblem::BadLength)?;
    let mut hash = Fnv1a::new();
    hash.write(&bytes[..body_len]);
    let stored = Reader {
        bytes,
        at: body_len,
    }
    .u64()?;
    if stored != hash.finish() {
        return Err(CacheFileProblem::ChecksumMismatch);
    }
    let reader = &mut Reader {
        bytes: &bytes[..body_len],
        at: reader.at,
    };
    let found_id = reader.text()?;
    if found_id != model_id {
        return Err(CacheFileProblem::ForeignModel {
            model_id: found_id.to_owned(),
        });
    }
    let found_dim = reader.u32()? as usize;
    if found_dim != dim {
        return Err(CacheFileProblem::WrongDimension { dim: found_dim });
    }
    let count = reader.u64()?;
    let mut entries = HashMap::new();
    for _ in 0..count {
        let text = reader.text()?;
        let raw = reader.take(dim.checked_mul(4).ok_or(CacheFileProblem::BadLength)?)?;
        let embedding: Arc<[f32]> = raw
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        entries.insert(text.into(), embedding);
    }
    if reader.at != reader.bytes.len() {
        return Err(CacheFileProblem::BadLength);
    }
    Ok(entries)
}

/// A bounds-checked little-endian cursor.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], CacheFileProblem> {
        let end = self.at.checked_add(n).ok_or(CacheFileProblem::BadLength)?;
        let slice = self
            .bytes
            .get(self.at..end)
            .ok_or(CacheFileProblem::BadLength)?;
        self.at = end;
        Ok(slice)
    }

    fn u32(&mut self) -> Result<u32, CacheFileProblem> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self) -> Result<u64, CacheFileProblem> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    fn text(&mut self) -> Result<&'a str, CacheFileProblem> {
        let len = self.u32()? as usize;
        std::str::from_utf8(self.take(len)?).map_err(|_| CacheFileProblem::InvalidText)
    }
}

/// Writes `bytes` to a temporary file beside `path`, syncs it and renames it over `path`.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), LanguageError> {
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(LanguageError::io("create the directory", &dir))?;
    let name = path
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| "embeddings".to_owned());
    // Unique per process and per save, so concurrent savers never share a temporary file.
    static SAVES: AtomicU64 = AtomicU64::new(0);
    let save = SAVES.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}.{save}.tmp", std::process::id()));
    let written = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    if let Err(err) = written {
        // Best effort: the temporary file is useless now, and the write error is what matters.
        let _ = std::fs::remove_file(&tmp);
        return Err(LanguageError::io("write", &tmp)(err));
    }
    std::fs::rename(&tmp, path).map_err(|err| {
        let _ = std::fs::remove_file(&tmp);
        LanguageError::io("rename the temporary cache file onto", path)(err)
    })
}
