//! Typed errors of the evals library. Each variant carries the offending data (the file, the
//! line, the key, the directory) so that the `xmmm` binary can print one clear line and map
//! the kind of failure to an exit code.

use std::path::PathBuf;

use xmmm_core::params::ParamError;
use xmmm_core::{SpecError, StepError};
use xmmm_sim::SimError;

/// Everything that can go wrong loading a scenario, running it, or writing its outputs.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// An experiment protocol cannot run on this agent or world.
    #[error("protocol: {0}")]
    Protocol(String),
    /// A file could not be read.
    #[error("cannot read {file}: {source}")]
    Read {
        /// The file.
        file: String,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The scenario TOML did not parse, has an unknown key, or holds an inconsistent value.
    #[error("{file}:{line}: {message}")]
    Scenario {
        /// The scenario file (or `<default scenario>`).
        file: String,
        /// 1-based line of the problem (0 when unknown).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A `[params]` value is out of range or inconsistent.
    #[error("{file}:{line}: {source}")]
    Param {
        /// The scenario file.
        file: String,
        /// 1-based line of the offending key (0 when unknown).
        line: usize,
        /// The core's error, which names the key and the allowed range.
        #[source]
        source: ParamError,
    },
    /// A `--set KEY=VALUE` parameter setting is out of range, of the wrong type, or
    /// inconsistent with another parameter.
    #[error("--set: {0}")]
    Setting(ParamError),
    /// The layout or the world is invalid (sim's typed error).
    #[error("{context}: {source}")]
    Sim {
        /// Where the layout came from.
        context: String,
        /// sim's error.
        #[source]
        source: SimError,
    },
    /// The agent's body plan does not fit the world.
    #[error("agent body plan: {0}")]
    Spec(#[from] SpecError),
    /// The logic loop rejected a percept.
    #[error("cycle {cycle}: {source}")]
    Step {
        /// The cycle.
        cycle: u64,
        /// The core's error.
        #[source]
        source: StepError,
    },
    /// The output directory exists and is not empty.
    #[error("output directory {} exists and is not empty (pass --force to overwrite it)", dir.display())]
    OutDirExists {
        /// The directory.
        dir: PathBuf,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("cannot draw {}: {message}", path.display())]
    Plot {
        /// The PNG file.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// A trace or summary file is malformed.
    #[error("{}:{line}: {message}", path.display())]
    Trace {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 for the whole file).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint could not be saved, loaded or used.
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
    /// An observer asked the run to stop with an error.
    #[error("observer: {0}")]
    Observer(String),
}

impl EvalError {
    /// Whether the error is the user's input (scenario, parameters, layout, arguments) rather
    /// than a failure while running or writing.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            EvalError::Read { .. }
                | EvalError::Scenario { .. }
                | EvalError::Param { .. }
                | EvalError::Setting(_)
                | EvalError::Sim { .. }
                | EvalError::Spec(_)
                | EvalError::Checkpoint(
                    crate::checkpoint::CheckpointError::Magic { .. }
                        | crate::checkpoint::CheckpointError::Version { .. }
                        | crate::checkpoint::CheckpointError::Truncated { .. }
                        | crate::checkpoint::CheckpointError::Checksum { .. }
                        | crate::checkpoint::CheckpointError::Malformed { .. }
                        | crate::checkpoint::CheckpointError::Mismatch { .. }
                        | crate::checkpoint::CheckpointError::Agent { .. }
                )
        )
    }
}

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
