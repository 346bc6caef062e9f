//! The one error type of the core. Every fallible entry point returns it, so
//! the bindings can map each kind to a fitting Python exception and nothing
//! ever panics across the language boundary.

use std::fmt;

/// What went wrong, with a message that names the offending argument.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// An argument has the wrong shape, a non-finite value or is out of range.
    InvalidArgument(String),
    /// A robot description could not be read or does not describe a chain.
    Urdf(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidArgument(m) | Error::Urdf(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

/// Shorthand for an [`Error::InvalidArgument`].
pub(crate) fn invalid(msg: impl Into<String>) -> Error {
    Error::InvalidArgument(msg.into())
}

/// Checks that `values` has `expected` entries, all finite.
pub(crate) fn check_vector(name: &str, values: &[f64], expected: usize) -> Result<(), Error> {
    if values.len() != expected {
        return Err(invalid(format!(
            "{name} must have length {expected}, got {}",
            values.len()
        )));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "{name}[{i}] is not finite ({})",
            values[i]
        )));
    }
    Ok(())
}
