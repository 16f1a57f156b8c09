//! One error type for the engine. Every message is a single line that names what was wrong.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A bad input: `field` names the scene key (dotted path) or argument.
    Input { field: String, message: String },
    /// A file could not be read or written.
    Io { path: String, message: String },
    /// The simulation produced a value it cannot continue from.
    Numerical { message: String },
    /// The run was stopped by an interrupt (Ctrl-C, SIGTERM) at a step boundary.
    Interrupted,
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn input(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input { field: field.into(), message: compact_numbers(&message.into()) }
    }
    pub fn io(path: impl fmt::Display, err: impl fmt::Display) -> Self {
        Error::Io { path: path.to_string(), message: err.to_string() }
    }
    pub fn numerical(message: impl Into<String>) -> Self {
        Error::Numerical { message: message.into() }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input { field, message } => write!(f, "{field}: {message}"),
            Error::Io { path, message } => write!(f, "{path}: {message}"),
            Error::Numerical { message } => write!(f, "{message}"),
            Error::Interrupted => write!(f, "interrupted"),
        }
    }
}

impl std::error::Error for Error {}

/// `msg` with every number longer than 17 characters (`{}` of 1e300 prints 301 digits)
/// rewritten in exponent form, so a message quotes what was given and stays readable.
fn compact_numbers(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let (before, from) = rest.split_at(start);
        out.push_str(before);
        let len = from.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(from.len());
        // A trailing full stop ends the sentence; it is not part of the number.
        let token = from[..len].strip_suffix('.').unwrap_or(&from[..len]);
        let after = &from[token.len()..];
        match token.parse::<f64>() {
            Ok(x) if token.len() > 17 => out.push_str(&format!("{x:e}")),
            _ => out.push_str(token),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}
