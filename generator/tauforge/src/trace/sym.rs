//! The recording scalar [`Sym`], the recording scope ([`record`], [`Ctx`])
//! and the thread-local stack of active recordings behind them.
//!
//! `Scalar`'s operations take no context argument, so a `Sym` finds its
//! graph through a thread-local. To keep that safe:
//! - every recording gets a process-wide unique id, and every `Sym`
//!   carries the id of the recording it belongs to; an operation looks its
//!   recording up by that id, so nested recordings (a stack) cannot write
//!   into each other's graphs, and a `Sym` that outlived its recording, or
//!   was sent to another thread, is caught instead of silently indexing
//!   another graph;
//! - mixing two recordings' `Sym`s in one operation panics with a message
//!   (an operator cannot return an error); everything that *can* return an
//!   error ([`record`], [`super::Graph::program_for`], the evaluator) does;
//! - the recording is popped by a drop guard, so a panic inside the closure
//!   leaves the thread clean for the next recording.

use super::float::{Precision, TraceFloat};
use super::graph::{BinOp, Builder, Graph, NodeId, OutputGroup, UnOp};
use super::TraceError;
use core::fmt;
use core::marker::PhantomData;
use core::ops::{Add, Div, Mul, Neg, Sub};
use std::cell::RefCell;
use std::sync::atomic::{AtomicU32, Ordering};
use tauforge_runtime::Scalar;

struct Recording {
    id: u32,
    builder: Builder,
}

thread_local! {
    /// Active recordings on this thread, innermost last.
    static ACTIVE: RefCell<Vec<Recording>> = const { RefCell::new(Vec::new()) };
}

/// Recording ids, unique across threads so a `Sym` carried to another
/// thread cannot match a recording there.
static NEXT_ID: AtomicU32 = AtomicU32::new(1);

const OUTSIDE: &str = "tauforge::trace: a Sym was used outside its recording (inside no trace::record on this \
                       thread, or after that recording ended)";

/// Runs `f` on the builder of recording `rec`.
///
/// The borrow is never re-entered: `f` only touches the builder, it never
/// calls user code.
#[inline]
fn with_builder<R>(rec: u32, f: impl FnOnce(&mut Builder) -> R) -> R {
    ACTIVE.with(|s| {
        let mut s = s.borrow_mut();
        let r = s
            .iter_mut()
            .rev()
            .find(|r| r.id == rec)
            .unwrap_or_else(|| panic!("{OUTSIDE}"));
        f(&mut r.builder)
    })
}

/// The id of the innermost active recording on this thread.
#[inline]
fn innermost() -> u32 {
    ACTIVE.with(|s| s.borrow().last().map(|r| r.id)).unwrap_or_else(|| {
        panic!(
            "tauforge::trace: Sym::from_f64 (or zero/one) called with no trace::record active on this thread; \
             build Data::<Sym> inside the recording closure"
        )
    })
}

/// A symbolic scalar: a handle to a node of the graph being recorded.
///
/// Implements [`Scalar`], so the generic engine runs on it unchanged; each
/// operation appends (or reuses) a node. `Sym`s only work inside the
/// [`record`] call that made them. Model constants enter through
/// `from_f64` (in practice `Data::<Sym>::new`, which must therefore be
/// called inside the recording closure) and are rounded to the recording
/// precision at once.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Sym {
    node: u32,
    rec: u32,
}

impl Sym {
    /// The node this value is (in the [`Graph`] the recording returns).
    pub fn node(self) -> NodeId {
        NodeId(self.node)
    }

    #[inline]
    fn bin(self, op: BinOp, o: Sym) -> Sym {
        if self.rec != o.rec {
            panic!("tauforge::trace: an operation mixes Syms of two different recordings");
        }
        let node = with_builder(self.rec, |b| b.bin(op, self.node, o.node));
        Sym { node, rec: self.rec }
    }

    #[inline]
    fn un(self, op: UnOp) -> Sym {
        let node = with_builder(self.rec, |b| b.un(op, self.node));
        Sym { node, rec: self.rec }
    }
}

impl fmt::Debug for Sym {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Sym(#{}", self.node)?;
        // Best effort, without panicking in a formatter.
        let c = ACTIVE
            .try_with(|s| {
                let s = s.try_borrow().ok()?;
                let r = s.iter().find(|r| r.id == self.rec)?;
                r.builder.const_value(self.node)
            })
            .ok()
            .flatten();
        match c {
            Some(v) => write!(f, " = {v:?})"),
            None => write!(f, ")"),
        }
    }
}

macro_rules! bin_impl {
    ($tr:ident, $m:ident, $op:expr) => {
        impl $tr for Sym {
            type Output = Sym;
            #[inline]
            fn $m(self, o: Sym) -> Sym {
                self.bin($op, o)
            }
        }
    };
}
bin_impl!(Add, add, BinOp::Add);
bin_impl!(Sub, sub, BinOp::Sub);
bin_impl!(Mul, mul, BinOp::Mul);
bin_impl!(Div, div, BinOp::Div);

impl Neg for Sym {
    type Output = Sym;
    #[inline]
    fn neg(self) -> Sym {
        self.un(UnOp::Neg)
    }
}

impl Scalar for Sym {
    /// A constant of the innermost active recording, rounded into its
    /// precision (`x as f32` when recording in `f32`).
    fn from_f64(x: f64) -> Self {
        let rec = innermost();
        Sym {
            node: with_builder(rec, |b| b.constant(x)),
            rec,
        }
    }
    fn sqrt(self) -> Self {
        self.un(UnOp::Sqrt)
    }
    fn sin(self) -> Self {
        self.un(UnOp::Sin)
    }
    fn cos(self) -> Self {
        self.un(UnOp::Cos)
    }
    /// Two nodes, the halves of one `sincos` call (the emitter fuses them
    /// back into one call).
    fn sin_cos(self) -> (Self, Self) {
        (self.un(UnOp::SinOfSinCos), self.un(UnOp::CosOfSinCos))
    }
    /// `Some` for a constant (its value in the recording precision,
    /// widened, exactly as `f32::to_f64` would give), `None` otherwise, and
    /// `None` for a `Sym` whose recording has ended.
    fn to_f64(self) -> Option<f64> {
        ACTIVE
            .with(|s| {
                s.borrow()
                    .iter()
                    .find(|r| r.id == self.rec)
                    .map(|r| r.builder.const_value(self.node))
            })
            .flatten()
    }
}

/// What a recording closure may return as outputs: `()` (outputs declared
/// with [`Ctx::output`] only) or a list of `(name, values)`.
pub trait IntoOutputs {
    /// The `(name, values)` pairs.
    fn into_outputs(self) -> Vec<(String, Vec<Sym>)>;
}

impl IntoOutputs for () {
    fn into_outputs(self) -> Vec<(String, Vec<Sym>)> {
        Vec::new()
    }
}

impl<N: Into<String>> IntoOutputs for Vec<(N, Vec<Sym>)> {
    fn into_outputs(self) -> Vec<(String, Vec<Sym>)> {
        self.into_iter().map(|(n, v)| (n.into(), v)).collect()
    }
}

impl<N: Into<String>, const K: usize> IntoOutputs for [(N, Vec<Sym>); K] {
    fn into_outputs(self) -> Vec<(String, Vec<Sym>)> {
        self.into_iter().map(|(n, v)| (n.into(), v)).collect()
    }
}

/// The recording scope handed to the [`record`] closure: declares inputs
/// and outputs.
pub struct Ctx {
    rec: u32,
    precision: Precision,
    input_names: Vec<String>,
    outputs: Vec<(String, Vec<Sym>)>,
    error: Option<TraceError>,
    /// Tied to the thread whose thread-local holds the graph.
    _not_send: PhantomData<*const ()>,
}

impl Ctx {
    /// The recording precision.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Declares an input group of `len` values (e.g. `q`, dim NQ). Groups
    /// are passed to the evaluator (and become emitted function arguments)
    /// in declaration order. A repeated name makes [`record`] fail.
    pub fn inputs(&mut self, name: &str, len: usize) -> Vec<Sym> {
        if self.input_names.iter().any(|n| n == name) {
            self.fail(TraceError::DuplicateInput(name.to_string()));
        }
        self.input_names.push(name.to_string());
        let rec = self.rec;
        with_builder(rec, |b| b.input_group(name, len))
            .into_iter()
            .map(|node| Sym { node, rec })
            .collect()
    }

    /// A constant in this recording (the same as `Sym::from_f64` when this
    /// recording is the innermost one).
    pub fn constant(&self, x: f64) -> Sym {
        Sym {
            node: with_builder(self.rec, |b| b.constant(x)),
            rec: self.rec,
        }
    }

    /// Declares an output group. Groups returned by the closure come after
    /// those declared here. A repeated name makes [`record`] fail.
    pub fn output(&mut self, name: impl Into<String>, values: &[Sym]) {
        self.outputs.push((name.into(), values.to_vec()));
    }

    /// Nodes recorded so far (dead ones included).
    pub fn nodes_recorded(&self) -> usize {
        with_builder(self.rec, |b| b.len())
    }

    fn fail(&mut self, e: TraceError) {
        self.error.get_or_insert(e);
    }
}

/// Pops recording `id` when dropped, even on unwinding.
struct PopGuard(u32);

impl PopGuard {
    fn take(self) -> Builder {
        let b = pop(self.0);
        core::mem::forget(self);
        b.expect("tauforge::trace: recording vanished from the stack")
    }
}

impl Drop for PopGuard {
    fn drop(&mut self) {
        // `try_with`: during thread teardown the thread-local may be gone.
        let _ = ACTIVE.try_with(|s| {
            if let Ok(mut s) = s.try_borrow_mut() {
                s.retain(|r| r.id != self.0);
            }
        });
    }
}

fn pop(id: u32) -> Option<Builder> {
    ACTIVE.with(|s| {
        let mut s = s.borrow_mut();
        let pos = s.iter().rposition(|r| r.id == id)?;
        Some(s.remove(pos).builder)
    })
}

/// Records a computation in precision `F` (`f32` or `f64`).
///
/// ```
/// use tauforge::trace::{record, Sym};
/// use tauforge_runtime::Scalar;
/// let g = record::<f64, _>(|ctx| {
///     let x = ctx.inputs("x", 2);
///     let y = x[0] * x[1] + Sym::from_f64(1.0).sqrt();
///     vec![("y", vec![y])]
/// })
/// .unwrap();
/// let p = g.program();
/// assert_eq!(p.eval::<f64>(&[&[3.0, 4.0]]).unwrap(), vec![vec![13.0]]);
/// ```
///
/// Recordings nest (an inner `record` inside the closure gets its own
/// graph) and run independently on different threads.
pub fn record<F: TraceFloat, O: IntoOutputs>(f: impl FnOnce(&mut Ctx) -> O) -> Result<Graph, TraceError> {
    record_in(F::PRECISION, f)
}

/// [`record`] with the precision chosen at run time.
pub fn record_in<O: IntoOutputs>(precision: Precision, f: impl FnOnce(&mut Ctx) -> O) -> Result<Graph, TraceError> {
    let mut id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
    if id == 0 {
        // Wrapped after 2^32 recordings; 0 is never handed out.
        id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
    }
    ACTIVE.with(|s| {
        s.borrow_mut().push(Recording {
            id,
            builder: Builder::new(precision),
        })
    });
    let guard = PopGuard(id);
    let mut ctx = Ctx {
        rec: id,
        precision,
        input_names: Vec::new(),
        outputs: Vec::new(),
        error: None,
        _not_send: PhantomData,
    };
    let returned = f(&mut ctx).into_outputs();
    let builder = guard.take();
    if let Some(e) = ctx.error {
        return Err(e);
    }
    let mut outputs: Vec<OutputGroup> = Vec::new();
    for (name, values) in ctx.outputs.into_iter().chain(returned) {
        if outputs.iter().any(|o| o.name == name) {
            return Err(TraceError::DuplicateOutput(name));
        }
        if values.iter().any(|s| s.rec != id) {
            return Err(TraceError::ForeignSym(name));
        }
        outputs.push(OutputGroup {
            name,
            values: values.iter().map(|s| s.node()).collect(),
        });
    }
    Ok(builder.finish(outputs))
}
