//! Typed errors of the engine's API: misuse is reported, never a panic.

/// What went wrong when differentiating, evaluating or emitting.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// Differentiation or binding needs a symbol, and got another expression.
    #[error("{context}: entry {index} must be a symbol, found {found}")]
    NotASymbol {
        /// Which argument was wrong.
        context: &'static str,
        /// Its position in the list.
        index: usize,
        /// A description of what was passed.
        found: String,
    },
    /// Two lists that must have equal lengths do not.
    #[error("{context}: expected {expected} entries, found {found}")]
    LengthMismatch {
        /// Which argument was wrong.
        context: &'static str,
        /// The required length.
        expected: usize,
        /// The length passed.
        found: usize,
    },
    /// A symbol appears twice where each must appear once.
    #[error("{context}: symbol `{name}` appears twice")]
    DuplicateSymbol {
        /// Which argument was wrong.
        context: &'static str,
        /// The symbol's name.
        name: String,
    },
    /// The dimensions of two matrices (or a matrix and a vector) do not fit the operation.
    #[error("{context}: a {left:?} matrix and a {right:?} operand do not fit (rows, columns)")]
    DimensionMismatch {
        /// Which operation.
        context: &'static str,
        /// `(rows, columns)` of the left operand.
        left: (usize, usize),
        /// `(rows, columns)` of the right operand (a vector of length n is `(n, 1)`).
        right: (usize, usize),
    },
    /// No symbol of that name was made in this graph.
    #[error("unknown symbol `{0}`")]
    UnknownSymbol(String),
    /// Evaluation reached a symbol that was given no value.
    #[error("symbol `{0}` has no value")]
    UnboundSymbol(String),
    /// An emitted function's output depends on a symbol that none of its inputs provides.
    #[error(
        "function `{function}`: the outputs depend on symbol `{symbol}`, which is not in any input"
    )]
    FreeSymbol {
        /// The function being emitted.
        function: String,
        /// The symbol's name.
        symbol: String,
    },
    /// A function, input or output name is not a Rust identifier.
    #[error("`{0}` is not a valid Rust identifier")]
    InvalidIdentifier(String),
    /// A function uses one name for two of its parameters.
    #[error("function `{function}`: parameter name `{name}` is used twice")]
    DuplicateName {
        /// The function being emitted.
        function: String,
        /// The repeated name.
        name: String,
    },
    /// A parameter name collides with a name the emitted body uses itself (`t<digits>`,
    /// `part_<...>`, `work`).
    #[error("function `{function}`: parameter name `{name}` is reserved for the emitted body")]
    ReservedName {
        /// The function being emitted.
        function: String,
        /// The reserved name.
        name: String,
    },
    /// A rigid-body tree has no frame of that name.
    #[error("no frame `{name}`; the frames are: {frames}")]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// The tree's frames, comma-separated.
        frames: String,
    },
    /// An expression of another graph was passed.
    #[error("{context}: an expression of another graph was passed")]
    ForeignExpr {
        /// Which argument was wrong.
        context: &'static str,
    },
    /// An operator (`+`, `sin`, `select`, ..) combined expressions of two graphs; operators
    /// cannot return an error, so the graphs involved report it at their next fallible call.
    #[error(
        "{context}: an operator combined expressions of two graphs (build every expression of \
         one function in one Graph)"
    )]
    MixedGraphs {
        /// The call that found it.
        context: &'static str,
    },
}

/// Result type of the engine.
pub type Result<T, E = Error> = std::result::Result<T, E>;
