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
    Model(#[source] ModelError),
    /// A parameter that makes no sense for this controller.
    #[error("{0}")]
    Config(String),
}

/// Why a learned model (an LWPR coupling model, a phase table) could not be read or
/// written.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A single LWPR model (the trend alone) could not be read or written.
    #[error("{0}")]
    Lwpr(#[source] cc_dmp::LwprIoError),
    /// One model of a trend and detail pair could not be read.
    #[error("its {part} model: {source}")]
    Part {
        /// `trend` or `detail`.
        part: &'static str,
        /// Why the model could not be read.
        #[source]
        source: cc_dmp::LwprIoError,
    },
    /// A coupling model's JSON does not parse, or a trend and detail pair could not be
    /// written.
    #[error("{0}")]
    Json(#[source] serde_json::Error),
    /// A phase table was given where an LWPR coupling model belongs.
    #[error(
        "this is a phase table written by `phase_ilc`, not an LWPR coupling model; give it to \
         `wiping.method = \"phase_ilc\"`"
    )]
    PhaseTableGiven,
    /// A coupling model whose inputs are not the contact position's 2.
    #[error("a coupling model has 2 inputs (the contact position), this one has {inputs}")]
    CouplingInputs {
        /// The model's inputs.
        inputs: usize,
    },
    /// A phase table's JSON does not parse or does not describe a table.
    #[error("a phase table (JSON): {0}")]
    PhaseTableJson(#[source] serde_json::Error),
    /// An LWPR coupling model was given where a phase table belongs.
    #[error(
        "this is an LWPR coupling model written by `ccdmp_lwpr`, not a phase table; give \
         it to `wiping.method = \"ccdmp_lwpr\"`"
    )]
    LwprGiven,
    /// A phase table with no bins.
    #[error("a phase table needs at least one bin per period")]
    NoBins,
    /// The learned state could not be saved.
    #[error("saving the learned coupling: {0}")]
    Saving(#[source] Box<ModelError>),
}

impl From<ModelError> for ControllerError {
    fn from(e: ModelError) -> ControllerError {
        ControllerError::Model(e)
    }
}

/// Why a demonstration holds no usable periodic pattern (`wiping::pattern::extract`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct PatternError(pub String);
