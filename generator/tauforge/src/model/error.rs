//! The one error type of model loading.
//!
//! Every rejection of a URDF names the file, the element at fault (as a
//! short path such as `joint "l_knee" <axis>` or `link "pelvis" <inertial>`)
//! and the reason, plus the line when it is known, so that a user can go
//! straight to the offending text.

use std::fmt;

/// Why a URDF could not be turned into a [`super::Model`].
///
/// Displays as `{file}:{line}: {element}: {reason}`, or
/// `{file}: {element}: {reason}` when the line is unknown.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct ModelError {
    /// The file (or source name given to [`super::urdf::parse`]).
    pub file: String,
    /// 1-based line of the element at fault, when known.
    pub line: Option<u32>,
    /// The element at fault, e.g. `joint "l_knee" <axis>`.
    pub element: String,
    /// What is wrong with it.
    pub reason: String,
}

impl ModelError {
    /// Builds an error.
    pub fn new(
        file: impl Into<String>,
        line: Option<u32>,
        element: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        ModelError {
            file: file.into(),
            line,
            element: element.into(),
            reason: reason.into(),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}: {}", self.file, line, self.element, self.reason),
            None => write!(f, "{}: {}: {}", self.file, self.element, self.reason),
        }
    }
}

impl std::error::Error for ModelError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_with_and_without_line() {
        let e = ModelError::new("r.urdf", Some(12), "joint \"j\" <axis>", "axis is zero");
        assert_eq!(e.to_string(), "r.urdf:12: joint \"j\" <axis>: axis is zero");
        let e = ModelError::new("r.urdf", None, "robot", "no links");
        assert_eq!(e.to_string(), "r.urdf: robot: no links");
    }
}
