//! The library's one error type. Every variant carries the context a user needs to fix the
//! problem (file, field, line, value); messages are one line, lowercase, and say what to do.

use std::path::PathBuf;

use crate::render::RenderError;

/// A location in a scene file: 1-based line and column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// Formats `path[:line:col]`.
fn at(path: &std::path::Path, loc: &Option<Location>) -> String {
    match loc {
        Some(l) => format!("{}:{}", path.display(), l),
        None => path.display().to_string(),
    }
}

/// Everything that can go wrong in jetflex.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What was being done ("cannot read scene", "cannot write frame").
        action: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// The scene file is not valid TOML or does not match the format (unknown field, wrong type).
    #[error("{}: {message}", at(path, location))]
    SceneSyntax {
        /// The scene file.
        path: PathBuf,
        /// Where in the file, when known.
        location: Option<Location>,
        /// The parser's one-line message.
        message: String,
    },
    /// A scene field (or a command-line override of one) has an impossible value.
    #[error("{}: field `{field}`: {message}", at(path, location))]
    SceneField {
        /// The scene file.
        path: PathBuf,
        /// Dotted path of the field, e.g. `actuator[0].stiffness`.
        field: String,
        /// Where in the file, when the field is written there.
        location: Option<Location>,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A command-line argument has an impossible value.
    #[error("argument {arg}: {message}")]
    BadArgument {
        /// The argument, e.g. `--segments`.
        arg: &'static str,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// The simulation produced a non-finite or runaway state.
    #[error(
        "{}: simulation blew up at t = {time:.4} s ({what}): reduce `sim.dt` or check the actuator's parameters",
        scene.display()
    )]
    Diverged {
        /// The scene file.
        scene: PathBuf,
        /// Simulated time (s).
        time: f64,
        /// What was found (which actuator, which quantity).
        what: String,
    },
    /// Rendering failed (no adapter, bad size, bad camera, GPU error).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// An output path exists and jetflex cannot prove it wrote it: nothing was touched.
    #[error(
        "{}: {reason}: jetflex replaces only what it wrote (a directory with its .jetflex marker, or an empty one): choose another output path, or move this one away yourself",
        path.display()
    )]
    NotOurs {
        /// The output path given.
        path: PathBuf,
        /// What was found there.
        reason: String,
    },
    /// The run was stopped by a signal (SIGINT, SIGTERM) before it finished.
    #[error(
        "interrupted by {}: stopped before writing anything (an earlier output is untouched)",
        crate::interrupt::signal_name(*signal)
    )]
    Interrupted {
        /// The signal number.
        signal: i32,
    },
    /// A gait search stopped by a signal: what it finished is in its journal.
    #[error(
        "interrupted by {}: the {done} candidate(s) finished are in {}; continue with the same command and --resume",
        crate::interrupt::signal_name(*signal),
        journal.display()
    )]
    SearchInterrupted {
        /// The signal number.
        signal: i32,
        /// The search's journal.
        journal: PathBuf,
        /// Candidates in it.
        done: usize,
    },
    /// An input image cannot be read or compared (unreadable, not an image, another size).
    #[error("{}: {message}", path.display())]
    BadImage {
        /// The image file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Two images differ by more than the bounds allowed (`jetflex compare`).
    #[error(
        "{} differs from {}: {summary}{}",
        test.display(),
        reference.display(),
        diff.as_ref().map_or(String::new(), |d| format!(": see {}", d.display()))
    )]
    ImagesDiffer {
        /// The reference image.
        reference: PathBuf,
        /// The new image.
        test: PathBuf,
        /// The comparison's figures, in one line.
        summary: String,
        /// Where the picture of the changed pixels was written, if it was.
        diff: Option<PathBuf>,
    },
    /// Sweep shards cannot be run or merged (missing or repeated cases, shards of another
    /// sweep).
    #[error("{}: {message}", path.display())]
    Shards {
        /// The shard file or directory.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// `jetflex view` cannot open its window: no display, or no adapter that can present.
    #[error(
        "cannot open a window: {message}: for headless work use `jetflex run` (frames, GIF) or `jetflex snapshot` (one PNG)"
    )]
    Window {
        /// What is missing.
        message: String,
    },
    /// An image or animation could not be encoded.
    #[error("{}: cannot encode {what}: {message}", path.display())]
    Encode {
        /// The output file.
        path: PathBuf,
        /// "png", "gif".
        what: &'static str,
        /// The encoder's message.
        message: String,
    },
}

impl Error {
    /// The signal that stopped the work, if a signal did.
    pub fn signal(&self) -> Option<i32> {
        match self {
            Error::Interrupted { signal } | Error::SearchInterrupted { signal, .. } => {
                Some(*signal)
            }
            _ => None,
        }
    }

    /// True for errors caused by the user's input (scene, arguments): the CLI exits with 2.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::SceneSyntax { .. }
                | Error::SceneField { .. }
                | Error::BadArgument { .. }
                | Error::NotOurs { .. }
                | Error::BadImage { .. }
        ) || matches!(self, Error::Io { action, .. } if *action == READ_SCENE || *action == READ_INPUT)
    }
}

/// The `action` of an [`Error::Io`] raised when a scene file cannot be read.
pub const READ_SCENE: &str = "cannot read scene file (check the path)";
/// The `action` of an [`Error::Io`] raised when an input file (measured data, run directory)
/// cannot be read.
pub const READ_INPUT: &str = "cannot read input file (check the path)";

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
