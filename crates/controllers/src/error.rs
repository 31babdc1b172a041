//! Why a controller cannot be built or run.

/// A controller's error.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// The demonstration could not be read or holds no usable motion.
    #[error("demonstration: {0}")]
    Demonstration(#[from] cc_dmp::DemonstrationError),
    /// The demonstration holds no usable periodic pattern.
    #[error("demonstration: {0}")]
    Pattern(#[from] PatternError),
    /// A learned model could not be read or written.
    #[error("learned model: {0}")]
    Model(String),
    /// A parameter that makes no sense for this controller.
    #[error("{0}")]
    Config(String),
}

/// Why a demonstration holds no usable periodic pattern (`wiping::pattern::extract`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct PatternError(pub String);
