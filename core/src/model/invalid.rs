//! A parameter of the model outside what it may be.

/// A model parameter outside what it may be (a robot's lengths, a trajectory out of the
/// workspace): the message names the parameter, its value and what it takes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidParameter(pub(crate) String);

impl InvalidParameter {
    /// The error with its message (the parameter, its value, what it takes).
    pub fn new(message: impl Into<String>) -> Self {
        InvalidParameter(message.into())
    }
    /// What is wrong, for the user.
    pub fn message(&self) -> &str {
        &self.0
    }
}
