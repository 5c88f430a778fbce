//! Errors of the library and their mapping to process exit codes.
//!
//! Two kinds matter to a user: *bad input* (a parameter file, a trace, an argument that is
//! wrong; exit code 2) and *internal failure* (a bug or an I/O failure we did not expect;
//! exit code 1). Every bad-input message names where the value came from (file, JSON path),
//! the value, and the valid range.
//!
//! The library speaks in *fields* (`keep`, `precision_bits`), not in the flags of a command
//! line: an error about a setting says "field `keep`: …" and carries the field's name
//! ([`Error::field`]), so that a client maps it to what its user typed — the CLI to `--keep`,
//! the Python binding to its argument (`Error::rename_field`).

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
    /// The setting the error is about, as the library names it (`keep`, `precision_bits`);
    /// `None` for an error about a file's contents or no one setting.
    pub field: Option<String>,
}

impl Error {
    /// Bad input with a free-form message.
    pub fn bad_input(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::BadInput,
            message: message.into(),
            field: None,
        }
    }

    /// An architecture that cannot serve a probability.
    pub fn unservable(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::Unservable,
            message: message.into(),
            field: None,
        }
    }

    /// An internal failure.
    pub fn internal(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::Internal,
            message: message.into(),
            field: None,
        }
    }

    /// A value at `path` (a JSON path like `mask_generator.pcmos.target_p`) that lies outside
    /// its valid range.
    pub fn out_of_range(path: &str, value: impl fmt::Display, range: &str) -> Self {
        Error::in_field(path, format!("value {value} is out of range; valid: {range}"))
    }

    /// Bad input about the setting `field`: "field `field`: {detail}", the field carried.
    pub fn in_field(field: &str, detail: impl fmt::Display) -> Self {
        Error {
            field: Some(field.to_string()),
            ..Error::bad_input(format!("field `{field}`: {detail}"))
        }
    }

    /// This error, in the context of the setting `field` ("field `field`: …"); the field is
    /// carried unless the error already names one.
    pub fn in_field_context(mut self, field: &str) -> Self {
        self.message = format!("field `{field}`: {}", self.message);
        self.field.get_or_insert_with(|| field.to_string());
        self
    }

    /// The message with the field's name given as the client calls it: `to` maps the
    /// library's name to the client's (`keep` → `--keep`), which is added after the first
    /// "field `keep`" as "field `keep` (--keep)"; `None` leaves the message as it is.
    pub fn rename_field(mut self, to: impl Fn(&str) -> Option<String>) -> Self {
        if let Some(f) = &self.field
            && let Some(name) = to(f)
        {
            let at = format!("field `{f}`");
            self.message = self.message.replacen(&at, &format!("{at} ({name})"), 1);
        }
        self
    }

    /// A value of the setting `field` that is not valid, with what is: "field `keep`: value `x`
    /// is not valid; valid: a number in (0, 1]".
    pub fn field(field: &str, value: impl fmt::Display, valid: &str) -> Self {
        Error::in_field(field, format!("value `{value}` is not valid; valid: {valid}"))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_field_is_carried_through_context_and_renamed_by_the_client() {
        let e = Error::out_of_range("precision_bits", 40, "[1, 32]").context("--ideal source");
        assert_eq!(e.field.as_deref(), Some("precision_bits"));
        assert_eq!(e.exit_code(), 2);
        let cli = e.rename_field(|f| Some(format!("--{}", f.replace('_', "-"))));
        assert_eq!(
            cli.message,
            "--ideal source: field `precision_bits` (--precision-bits): value 40 is out of range; valid: [1, 32]"
        );
        let plain = Error::bad_input("no field").rename_field(|_| Some("--x".into()));
        assert_eq!(plain.message, "no field");
        let c = Error::bad_input("bad").in_field_context("masks");
        assert_eq!(
            (c.message.as_str(), c.field.as_deref()),
            ("field `masks`: bad", Some("masks"))
        );
    }
}
