//! The one error type of the library.
//!
//! Every variant says *where* (file, and the line, accessor, JSON pointer or element inside it)
//! and *what to do*, all in its own message: no variant has a [`std::error::Error::source`],
//! so a reporter that prints the chain (anyhow's `{:#}`) shows each cause once. The binary
//! maps variants to exit codes with [`Error::exit_code`]: every variant is 2 (bad input, an
//! unusable value, a limit, a failed read or write: something the user can change), a cancelled
//! job 130. Exit code 1 is the binary's own, for a script that fails in `populace run` and for
//! errors that do not come from the library; a panic (a bug) exits 101.

use std::fmt;
use std::path::{Path, PathBuf};

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A place inside a file.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Location {
    /// The whole file.
    File,
    /// A 1-based line (text formats: OBJ).
    Line(usize),
    /// A byte offset (binary containers: GLB chunks, the database header).
    Byte(u64),
    /// A glTF accessor index.
    Accessor(usize),
    /// A JSON pointer (RFC 6901), e.g. `/landmarks/l_elbow/vertex`.
    Pointer(String),
    /// A named element (a mesh, a skin, a bone, a tensor).
    Element(String),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File => Ok(()),
            Location::Line(n) => write!(f, ":{n}"),
            Location::Byte(b) => write!(f, " (byte {b})"),
            Location::Accessor(a) => write!(f, " (accessor {a})"),
            Location::Pointer(p) => write!(f, " (at {p})"),
            Location::Element(e) => write!(f, " ({e})"),
        }
    }
}

/// Everything that can go wrong in populace.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed at the operating-system level.
    #[error("{}: {error}\n  what to do: {hint}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (in the message, so not also a `source`: it would print twice).
        error: std::io::Error,
        /// What the user can do about it.
        hint: String,
    },
    /// A file's content is malformed or unsupported.
    #[error("{}{at}: {msg}\n  what to do: {hint}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// Where in the file.
        at: Location,
        /// What is wrong.
        msg: String,
        /// What the user can do about it.
        hint: String,
    },
    /// An argument or an in-memory value is unusable (wrong counts, mismatched topology, ...).
    #[error("{context}: {msg}\n  what to do: {hint}")]
    Invalid {
        /// What was being done or which object, e.g. `normalize body_003`.
        context: String,
        /// What is wrong.
        msg: String,
        /// What the user can do about it.
        hint: String,
    },
    /// A size limit was hit (file too large, too many faces, nesting too deep).
    #[error("{context}: {msg} (limit {limit})\n  what to do: {hint}")]
    Limit {
        /// The file or object.
        context: String,
        /// What exceeded the limit.
        msg: String,
        /// The limit that was hit.
        limit: String,
        /// What the user can do about it.
        hint: String,
    },
    /// A long job was cancelled through its [`crate::job::Cancel`] token.
    #[error("cancelled")]
    Cancelled,
}

impl Error {
    /// An I/O error on `path`, with a hint chosen from the error kind.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        use std::io::ErrorKind as K;
        let hint = match source.kind() {
            K::NotFound => "check the path and the working directory",
            K::PermissionDenied => "check the file's permissions and the folder's owner",
            K::AlreadyExists => "remove the existing file or choose another name",
            K::UnexpectedEof => "the file is truncated; export or copy it again",
            _ => "check the disk (space, mounts) and try again",
        };
        Error::Io {
            path: path.as_ref().to_path_buf(),
            error: source,
            hint: hint.to_string(),
        }
    }

    /// A format error in `path` at `at`.
    pub fn format(
        path: impl AsRef<Path>,
        at: Location,
        msg: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        Error::Format {
            path: path.as_ref().to_path_buf(),
            at,
            msg: msg.into(),
            hint: hint.into(),
        }
    }

    /// An invalid value or argument.
    pub fn invalid(
        context: impl Into<String>,
        msg: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            context: context.into(),
            msg: msg.into(),
            hint: hint.into(),
        }
    }

    /// A size limit hit.
    pub fn limit(
        context: impl Into<String>,
        msg: impl Into<String>,
        limit: impl fmt::Display,
        hint: impl Into<String>,
    ) -> Self {
        Error::Limit {
            context: context.into(),
            msg: msg.into(),
            limit: limit.to_string(),
            hint: hint.into(),
        }
    }

    /// The process exit code for this error: 130 for cancellation, 2 for every other variant.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Cancelled => 130,
            _ => 2,
        }
    }

    /// Re-labels an [`Error::Invalid`] or [`Error::Format`] with the file it came from, so a
    /// check that runs on in-memory data can still name the file.
    pub fn in_file(self, path: impl AsRef<Path>) -> Self {
        match self {
            Error::Invalid { context, msg, hint } => Error::Format {
                path: path.as_ref().to_path_buf(),
                at: if context.starts_with('/') {
                    Location::Pointer(context)
                } else {
                    Location::Element(context)
                },
                msg,
                hint,
            },
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_place_and_remedy() {
        let e = Error::format(
            "a/b.obj",
            Location::Line(12),
            "face index 40 out of range",
            "fix the face",
        );
        assert_eq!(
            e.to_string(),
            "a/b.obj:12: face index 40 out of range\n  what to do: fix the face"
        );
        let e = Error::io(
            "x.glb",
            std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        );
        assert!(e.to_string().starts_with("x.glb: gone"));
        assert!(e.to_string().contains("check the path"));
        assert_eq!(e.exit_code(), 2);
        assert_eq!(Error::Cancelled.exit_code(), 130);
    }

    #[test]
    fn a_chained_report_shows_each_cause_once_and_every_variant_exits_2() {
        let e = Error::io(
            "x.glb",
            std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        );
        // What a chain reporter prints: the error, then each source.
        let mut chain = e.to_string();
        let mut cause = std::error::Error::source(&e);
        while let Some(c) = cause {
            chain.push_str(&format!(": {c}"));
            cause = c.source();
        }
        assert_eq!(chain.matches("gone").count(), 1, "{chain}");
        for e in [
            e,
            Error::format("a", Location::File, "m", "h"),
            Error::invalid("c", "m", "h"),
            Error::limit("c", "m", 1, "h"),
        ] {
            assert_eq!(e.exit_code(), 2, "{e}");
            assert!(std::error::Error::source(&e).is_none(), "{e}");
        }
    }
}
