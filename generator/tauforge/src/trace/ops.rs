//! The operator vocabulary of a traced graph: what [`super::graph::Op`]
//! nodes apply, defined once for the graph, the folder and the interpreter.

/// A binary operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `a + b`.
    Add,
    /// `a − b`.
    Sub,
    /// `a · b`.
    Mul,
    /// `a / b`.
    Div,
}

/// A unary operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnOp {
    /// `−a` (a sign flip, exact).
    Neg,
    /// `sqrt(a)`, `libm`.
    Sqrt,
    /// `sin(a)`, `libm`.
    Sin,
    /// `cos(a)`, `libm`.
    Cos,
    /// The sine half of `libm`'s `sincos(a)`.
    SinOfSinCos,
    /// The cosine half of `libm`'s `sincos(a)`.
    CosOfSinCos,
}
