//! The straight-line program the emitter turns into Rust: what the tracer
//! hands over, after dead-code elimination, in topological order.

/// One operation. Operands refer to earlier nodes only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    /// Element `index` of input argument `arg`.
    Input {
        /// Argument number.
        arg: usize,
        /// Element.
        index: usize,
    },
    /// A constant, already rounded to the target scalar type and stored
    /// exactly in an `f64`.
    Const(f64),
    /// a + b.
    Add(usize, usize),
    /// a − b.
    Sub(usize, usize),
    /// a · b.
    Mul(usize, usize),
    /// a / b.
    Div(usize, usize),
    /// −a.
    Neg(usize),
    /// √a (`libm`).
    Sqrt(usize),
    /// sin a (`libm`).
    Sin(usize),
    /// cos a (`libm`).
    Cos(usize),
    /// The sine half of `libm`'s sincos(a).
    SinOfSinCos(usize),
    /// The cosine half of `libm`'s sincos(a).
    CosOfSinCos(usize),
}

impl Op {
    /// The operands, in order (none for inputs and constants).
    pub fn operands(&self) -> impl Iterator<Item = usize> {
        let (a, b) = match *self {
            Op::Input { .. } | Op::Const(_) => (None, None),
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => (Some(a), Some(b)),
            Op::Neg(a) | Op::Sqrt(a) | Op::Sin(a) | Op::Cos(a) | Op::SinOfSinCos(a) | Op::CosOfSinCos(a) => {
                (Some(a), None)
            }
        };
        a.into_iter().chain(b)
    }
}

/// Shape of one output argument.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `[T; n]`.
    Vector(usize),
    /// `[[T; cols]; rows]`, row-major.
    Matrix {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
}

impl Shape {
    /// Number of elements.
    pub fn len(&self) -> usize {
        match *self {
            Shape::Vector(n) => n,
            Shape::Matrix { rows, cols } => rows * cols,
        }
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An argument of an emitted function.
#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    /// Rust parameter name.
    pub name: String,
    /// Rust type written in the signature, e.g. `NQ` for `[Real; NQ]`:
    /// the length expression, so signatures read `&[Real; NQ]`.
    pub len_expr: String,
    /// Shape (the `len_expr` must evaluate to its length for vectors).
    pub shape: Shape,
    /// One-line doc: meaning, units, convention.
    pub doc: String,
}

/// A straight-line function.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// Function name.
    pub name: String,
    /// Doc paragraph (what it computes, conventions).
    pub doc: String,
    /// Inputs.
    pub inputs: Vec<Arg>,
    /// Outputs, written through `&mut`.
    pub outputs: Vec<Arg>,
    /// Nodes in topological order.
    pub nodes: Vec<Op>,
    /// For each output, one node per element, row-major.
    pub results: Vec<Vec<usize>>,
}

/// Operation counts of a [`Program`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations.
    pub neg: usize,
    /// Square roots.
    pub sqrt: usize,
    /// Sines and cosines.
    pub trig: usize,
}

impl OpCounts {
    /// Floating-point operations: add + mul + div + sqrt + trig (negation
    /// is a sign flip).
    pub fn flops(&self) -> usize {
        self.add + self.mul + self.div + self.sqrt + self.trig
    }
    /// Every operation, negations included: the total the emitted docs
    /// and `tauforge generate` print.
    pub fn total(&self) -> usize {
        self.flops() + self.neg
    }
}

/// `add A, mul M, div D, neg N, sqrt S, trig T`: the breakdown the emitted
/// docs and `tauforge generate` print after [`OpCounts::total`].
impl core::fmt::Display for OpCounts {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "add {}, mul {}, div {}, neg {}, sqrt {}, trig {}",
            self.add, self.mul, self.div, self.neg, self.sqrt, self.trig
        )
    }
}

impl Program {
    /// Counts the operations.
    pub fn op_counts(&self) -> OpCounts {
        let mut c = OpCounts::default();
        for op in &self.nodes {
            match op {
                Op::Add(..) | Op::Sub(..) => c.add += 1,
                Op::Mul(..) => c.mul += 1,
                Op::Div(..) => c.div += 1,
                Op::Neg(..) => c.neg += 1,
                Op::Sqrt(..) => c.sqrt += 1,
                Op::Sin(..) | Op::Cos(..) | Op::SinOfSinCos(..) | Op::CosOfSinCos(..) => c.trig += 1,
                Op::Input { .. } | Op::Const(..) => {}
            }
        }
        c
    }
}
