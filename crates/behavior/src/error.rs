//! Parse errors, each naming what could not be understood.

/// Why an instruction is not in the grammar.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseError {
    /// Nothing but whitespace and punctuation.
    #[error("the instruction is empty: say a locomotion command such as \"walk forward\"")]
    Empty,
    /// A part names no known behavior.
    #[error(
        "'{phrase}' is not a locomotion behavior (known: stop, walk forward/backward, step left/right, turn left/right, run forward, and their phrasings)"
    )]
    UnknownBehavior { phrase: String },
    /// A count outside 1..=6 or not a number.
    #[error("'{count}' is not a count from 1 to 6 (in '{phrase}')")]
    BadCount { phrase: String, count: String },
    /// A parallel composition that is not a translation with a turn.
    #[error(
        "'{left}' while '{right}': only a translation (walk, run, side-step) while turning is possible"
    )]
    IncompatibleParallel { left: String, right: String },
    /// More parts than one composition of two.
    #[error(
        "'{instruction}' composes more than two behaviors; use at most one 'then' or one 'while'"
    )]
    TooManyParts { instruction: String },
    /// The program does not fit the transformer's 6 s context.
    #[error("'{instruction}' lasts about {seconds:.1} s, more than the 6 s a command may take")]
    TooLong { instruction: String, seconds: f64 },
}
