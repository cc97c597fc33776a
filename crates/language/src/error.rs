//! The one error type of this crate. Every variant carries the path, model or text it is about
//! and its message says what to do about it.

use std::path::PathBuf;

/// Everything that can go wrong while locating, loading or running an embedder, or while
/// reading and writing an embedding cache.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LanguageError {
    /// The default model directory does not exist (or lacks a file).
    #[error(
        "the default language model is not installed at {dir}: run ./scripts/setup.sh (it unpacks \
         all-MiniLM-L6-v2 there), or set ILC_MINILM_DIR to a directory with config.json, \
         tokenizer.json and model.safetensors"
    )]
    DefaultModelMissing {
        /// Where the model was looked for.
        dir: PathBuf,
    },

    /// A `--model` argument is neither an existing directory nor a Hugging Face model id.
    #[error(
        "{arg:?} is neither a model directory nor a Hugging Face model id (owner/name): pass the \
         directory that holds config.json, or an id such as sentence-transformers/all-MiniLM-L6-v2"
    )]
    NoSuchModel {
        /// The argument as given.
        arg: String,
    },

    /// A file the model needs is absent from a model directory.
    #[error(
        "{file} is missing from the model directory {dir}: point --model (or the loader) at a \
         directory in the Hugging Face layout (config.json, tokenizer.json, model.safetensors or \
         model.safetensors.index.json with its shards)"
    )]
    MissingFile {
        /// The model directory.
        dir: PathBuf,
        /// The file name that was expected in it.
        file: String,
    },

    /// Reading or writing a file failed.
    #[error("cannot {action} {path}: {source}; check that the path exists and is accessible")]
    Io {
        /// What was being done ("read", "write", "rename", ...).
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// A JSON file of a model directory does not parse as what it should be.
    #[error("{path} is not a valid {what}: {message}; re-download or re-install the model")]
    BadModelFile {
        /// The file concerned.
        path: PathBuf,
        /// What the file should contain ("BERT config.json", ...).
        what: &'static str,
        /// The parser's message.
        message: String,
    },

    /// The model directory holds an architecture or option this crate does not implement.
    #[error("{model}: {message}")]
    UnsupportedModel {
        /// The model directory or id.
        model: String,
        /// What is unsupported and what to use instead.
        message: String,
    },

    /// An option passed to a loader is out of range.
    #[error("invalid option {option} = {value}: {expected}")]
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// The value that was given.
        value: String,
        /// What is accepted.
        expected: String,
    },

    /// The tokenizer refused a text.
    #[error("cannot tokenize {text:?}: {message}; pass valid UTF-8 text")]
    Tokenize {
        /// The start of the text (at most 80 characters).
        text: String,
        /// The tokenizer's message.
        message: String,
    },

    /// A candle tensor operation failed (weights of the wrong shape, out of memory, ...).
    #[error("{context}: {source}")]
    Candle {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: candle_core::Error,
    },

    /// The model produced a non-finite embedding (a NaN or an infinity).
    #[error(
        "model {model_id} produced a non-finite embedding for {text:?}: the weights are broken or \
         the dtype overflows; reload the model in F32"
    )]
    NonFinite {
        /// The model concerned.
        model_id: String,
        /// The start of the text (at most 80 characters).
        text: String,
    },

    /// Downloading from (or resolving in the cache of) the Hugging Face hub failed.
    #[error(
        "cannot fetch {file} of {model_id} from the Hugging Face hub ({message}) and it is not in \
         the local hub cache: connect to the network once, or download the model yourself and \
         pass its directory instead"
    )]
    Hub {
        /// The model id on the hub.
        model_id: String,
        /// The file that could not be fetched.
        file: String,
        /// The client's message.
        message: String,
    },

    /// An embedder returned a vector of the wrong length, or a cache was asked to store one.
    #[error("model {model_id} gave a {got}-d embedding where {expected}-d was expected")]
    DimensionMismatch {
        /// The model concerned.
        model_id: String,
        /// The embedder's declared dimension.
        expected: usize,
        /// The length that was seen.
        got: usize,
    },

    /// A wrapper that prepares a text before it is embedded (e.g. one that reads a command
    /// clause by clause) failed.
    #[error("could not prepare {text:?} for embedding: {message}")]
    Prepare {
        /// The text, shortened.
        text: String,
        /// What failed.
        message: String,
    },

    /// An embedder returned a different number of vectors than texts it was given.
    #[error("model {model_id} returned {got} embeddings for {expected} texts")]
    CountMismatch {
        /// The model concerned.
        model_id: String,
        /// The number of texts.
        expected: usize,
        /// The number of embeddings returned.
        got: usize,
    },
}

impl LanguageError {
    /// Wraps a candle error with what was being done.
    pub(crate) fn candle(context: impl Into<String>) -> impl FnOnce(candle_core::Error) -> Self {
        let context = context.into();
        move |source| Self::Candle { context, source }
    }

    /// Wraps an I/O error with the action and the path.
    pub(crate) fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io {
            action,
            path,
            source,
        }
    }
}

/// The start of `text`, at most 80 characters, for error messages.
pub(crate) fn excerpt(text: &str) -> String {
    const MAX_CHARS: usize = 80;
    match text.char_indices().nth(MAX_CHARS) {
        Some((end, _)) => format!("{}...", &text[..end]),
        None => text.to_owned(),
    }
}
