//! Why generation failed: one error type for the config, the model, the
//! tracer, the emitter and the file system, each naming its file.

/// Why generation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GenerateError {
    /// The robot did not load.
    #[error(transparent)]
    Model(#[from] crate::model::urdf::ModelError),
    /// A config file was bad.
    #[error("{file}: {reason}")]
    Config {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// A frame named in the config is not in the robot.
    #[error("{file}: frames: no frame named \"{frame}\" in robot \"{robot}\"")]
    UnknownFrame {
        /// The URDF.
        file: String,
        /// The frame.
        frame: String,
        /// The robot.
        robot: String,
    },
    /// Tracing failed.
    #[error("tracing: {0}")]
    Trace(#[from] crate::trace::TraceError),
    /// Emission failed.
    #[error(transparent)]
    Emit(#[from] crate::emit::rust::EmitError),
    /// A template is broken.
    #[error(transparent)]
    Crate(#[from] crate::emit::krate::CrateError),
    /// Writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// `compile()` outside a build script without `out_dir`.
    #[error("OUT_DIR is not set: call Config::out_dir or run from build.rs")]
    NoOutDir,
}
