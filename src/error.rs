//! Errors of the library and their mapping to process exit codes.
//!
//! Two kinds matter to a user: *bad input* (a parameter file, a trace, an argument that is
//! wrong; exit code 2) and *internal failure* (a bug or an I/O failure we did not expect;
//! exit code 1). Every bad-input message names where the value came from (file, JSON path),
//! the value, and the valid range.

use std::fmt;
use std::path::Path;

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What kind of failure an [`Error`] is; decides the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The user gave something invalid (exit code 2).
    BadInput,
    /// Something failed that the user could not have prevented (exit code 1).
    Internal,
    /// A statistical battery ran and at least one test failed (exit code 3).
    TestFailed,
    /// The architecture cannot make a probability the workload asks of it (a PCMOS switch
    /// at p = ½ or beyond its supply). Bad input (exit code 2), but a report over several
    /// architectures records it as a finding and goes on.
    Unservable,
}

/// An error with a human-readable message carrying its full context.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    pub kind: ErrorKind,
    pub message: String,
}

impl Error {
    /// Bad input with a free-form message.
    pub fn bad_input(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::BadInput,
            message: message.into(),
        }
    }

    /// An architecture that cannot serve a probability.
    pub fn unservable(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::Unservable,
            message: message.into(),
        }
    }

    /// An internal failure.
    pub fn internal(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::Internal,
            message: message.into(),
        }
    }

    /// A value at `path` (a JSON path like `mask_generator.pcmos.target_p`) that lies outside
    /// its valid range.
    pub fn out_of_range(path: &str, value: impl fmt::Display, range: &str) -> Self {
        Error::bad_input(format!(
            "field `{path}`: value {value} is out of range; valid: {range}"
        ))
    }

    /// A value of the setting `field` that is not valid, with what is: "field `keep`: value `x`
    /// is not valid; valid: a number in (0, 1]".
    pub fn field(field: &str, value: impl fmt::Display, valid: &str) -> Self {
        Error::bad_input(format!(
            "field `{field}`: value `{value}` is not valid; valid: {valid}"
        ))
    }

    /// The same error, as the architecture's refusal of a probability asked of it: bad input
    /// becomes [`ErrorKind::Unservable`] (same exit code, same message); other kinds stay.
    pub fn into_unservable(mut self) -> Self {
        if self.kind == ErrorKind::BadInput {
            self.kind = ErrorKind::Unservable;
        }
        self
    }

    /// Prefix the message with the file it concerns.
    pub fn in_file(mut self, file: &Path) -> Self {
        self.message = format!("{}: {}", file.display(), self.message);
        self
    }

    /// Prefix the message with some context.
    pub fn context(mut self, what: impl fmt::Display) -> Self {
        self.message = format!("{what}: {}", self.message);
        self
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            ErrorKind::BadInput | ErrorKind::Unservable => 2,
            ErrorKind::Internal => 1,
            ErrorKind::TestFailed => 3,
        }
    }

    /// An I/O error on `path`: reading a user's file is bad input (missing, unreadable),
    /// writing our own output is an internal failure.
    pub fn io_read(path: &Path, e: std::io::Error) -> Self {
        Error::bad_input(format!("{}: cannot read: {e}", path.display()))
    }

    /// An I/O error while writing `path`.
    pub fn io_write(path: &Path, e: std::io::Error) -> Self {
        Error::internal(format!("{}: cannot write: {e}", path.display()))
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}
