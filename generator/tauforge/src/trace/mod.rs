//! The symbolic tracer: runs the engine's own generic algorithms on a
//! recording scalar, [`Sym`], and gets back an expression graph with the
//! robot's constants folded in (what Pinocchio's code generator does by
//! running `pinocchio::rnea` on a CppAD scalar).
//!
//! ```
//! use tauforge::trace::{record, Sym};
//! use tauforge_runtime::Scalar;
//! let graph = record::<f32, _>(|ctx| {
//!     let x = ctx.inputs("x", 1)[0];
//!     // 0.1 is rounded to f32 when it enters, and 0.1 · 3 is folded in f32.
//!     let k = Sym::from_f64(0.1) * Sym::from_f64(3.0);
//!     vec![("y", vec![x * k + Sym::zero()])]
//! })
//! .unwrap();
//! let program = graph.program(); // dead code removed, ready for an emitter
//! assert_eq!(program.op_counts().mul, 1); // `+ 0` is gone
//! let y = program.eval::<f32>(&[&[2.0]]).unwrap();
//! assert_eq!(y[0][0].to_bits(), (2.0f32 * (0.1f32 * 3.0)).to_bits());
//! ```
//!
//! Pipeline:
//! - [`record`] / [`record_in`] open a recording in a target precision
//!   (`f32` or `f64`); inside, [`Ctx::inputs`] declares inputs and
//!   `Data::<Sym>::new(model)` turns the model's constants into graph
//!   constants rounded to that precision, exactly as `Data::<f32>` /
//!   `Data::<f64>` round them;
//! - the recorder ([`graph`]) folds constant-only subexpressions in the
//!   target precision, applies only bit-preserving simplifications (listed
//!   with their justification in [`graph`]) and shares identical nodes;
//! - [`Graph::program`] / [`Graph::program_for`] remove dead nodes and give
//!   a densely numbered, deterministic, topological [`Program`] with
//!   [`OpCounts`];
//! - [`Evaluator`] interprets a program in its precision, with the same
//!   IEEE operations and `libm` functions as the numeric engine: the
//!   reference the emitted code is held to.
//!
//! [`functions`] names the engine entry points ([`Function`]) with fixed
//! input and output layouts, and traces them ([`trace`], [`trace_many`]).
//!
//! The contract: for finite inputs with finite intermediates, a program
//! recorded in `F` evaluates to `to_bits()`-equal outputs as the engine run
//! on `Data::<F>`, except for the sign of an exact zero (some rules, such as
//! x + 0 → x, can turn a +0 into −0) and NaN payloads.

pub mod eval;
pub mod float;
pub mod functions;
pub mod graph;
pub mod ops;
pub mod schedule;
pub mod sym;

pub use eval::Evaluator;
pub use float::{Precision, TraceFloat};
pub use functions::{trace, trace_many, Function};
pub use graph::{BinOp, Graph, InputGroup, NodeId, Op, OutputGroup, UnOp};
pub use schedule::{Instr, OpCounts, Program};
pub use sym::{record, record_in, Ctx, IntoOutputs, Sym};

/// What can go wrong when recording or evaluating a trace.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TraceError {
    /// Two input groups of one recording share a name.
    #[error("input group {0:?} declared twice")]
    DuplicateInput(String),
    /// Two output groups of one recording share a name.
    #[error("output group {0:?} declared twice")]
    DuplicateOutput(String),
    /// An output holds a `Sym` of another recording.
    #[error("output group {0:?} holds a Sym of another recording")]
    ForeignSym(String),
    /// [`Graph::program_for`] was asked for an output that does not exist.
    #[error("no output group {0:?}")]
    UnknownOutput(String),
    /// A program was evaluated in a precision other than its own.
    #[error("program recorded in {recorded:?} cannot be evaluated in {requested:?}")]
    PrecisionMismatch {
        /// The recording precision.
        recorded: Precision,
        /// The evaluation type's precision.
        requested: Precision,
    },
    /// The inputs given to an evaluator do not match the declared groups.
    #[error("inputs have lengths {got:?}, the program expects {expected:?}")]
    InputShape {
        /// Declared group lengths.
        expected: Vec<usize>,
        /// Given slice lengths.
        got: Vec<usize>,
    },
}

#[cfg(test)]
mod tests;
