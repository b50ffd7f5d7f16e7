//! Errors of agent construction and of the logic loop.

use thiserror::Error;

/// An agent specification (drives, reflexes, couplings) that does not fit the world it is
/// built for, or holds a value outside what its key allows.
#[derive(Debug, Error, PartialEq)]
pub enum SpecError {
    /// A drive or reflex names a channel the world does not deliver.
    #[error("drive or reflex `{drive}`: `{key}` names {kind} channel `{channel}`, which the world does not deliver")]
    UnknownChannel {
        /// The drive or reflex.
        drive: String,
        /// The key that named the channel.
        key: &'static str,
        /// The channel name (or pattern).
        channel: String,
        /// `sensory` or `body`.
        kind: &'static str,
    },
    /// A coupling or reflex names a drive that does not exist.
    #[error("`{owner}`: `{key}` names drive `{drive}`, which this agent does not have")]
    UnknownDrive {
        /// The coupling or reflex.
        owner: String,
        /// The key.
        key: &'static str,
        /// The drive name.
        drive: String,
    },
    /// An Association Database column is inconsistent (a checkpoint being rebuilt).
    #[error("association database column `{column}`: {message}")]
    BadColumn {
        /// The column.
        column: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Two drives share a name.
    #[error("drive `{0}` is defined twice")]
    DuplicateDrive(String),
    /// A value outside what its key allows.
    #[error("`{owner}`: `{key}` = {value} is not allowed; expected {allowed}")]
    BadValue {
        /// The drive, reflex or coupling.
        owner: String,
        /// The key.
        key: &'static str,
        /// The value given.
        value: f32,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The agent has more drives or actions than the association store can index.
    #[error("too many drives: {0} (at most 255)")]
    TooManyDrives(usize),
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] crate::params::ParamError),
}

/// A percept that the logic loop cannot accept.
#[derive(Debug, Error, PartialEq)]
pub enum StepError {
    /// The percept's length differs from the world's declared channel count.
    #[error("percept has {got} {kind} values but the world declared {expected} channels")]
    Shape {
        /// `sensory` or `body`.
        kind: &'static str,
        /// Values delivered.
        got: usize,
        /// Channels declared.
        expected: usize,
    },
    /// A channel value is NaN or infinite.
    #[error("{kind} channel `{channel}` delivered a non-finite value ({value})")]
    NonFinite {
        /// `sensory` or `body`.
        kind: &'static str,
        /// The channel name.
        channel: String,
        /// The value.
        value: f32,
    },
}
