//! The expression graph: nodes, the simplifying hash-consing builder used
//! while recording, and the finished [`Graph`].
//!
//! # Which simplifications, and why they are exact
//!
//! Every rewrite below yields, for every finite input, a value whose bits
//! equal what the unsimplified IEEE expression computes, except possibly
//! the sign of an exact zero (marked "±0"). Such a zero-sign difference can
//! only reach a non-zero value through a division by that zero, which makes
//! an infinity, and the equivalence contract excludes non-finite
//! intermediates. Rounding to nearest is symmetric under negation, so
//! round(−t) = −round(t), which is what makes the sign rules exact.
//!
//! | rule | why |
//! |---|---|
//! | constant ∘ constant → constant | folded in the recording precision with the same code as the interpreter |
//! | x·1, 1·x, x/1 → x | exact |
//! | x·(−1), (−1)·x, x/(−1) → −x | exact |
//! | x·(±0), (±0)·x → +0 | x finite, so the product is an exact zero (±0) |
//! | x + (±0), (±0) + x → x | exact for x ≠ −0 (±0) |
//! | x − (±0) → x | exact, or ±0 |
//! | (±0) − x → −x | ±0 |
//! | x − x → +0 | x finite |
//! | −(−x) → x | exact |
//! | −(x − y) → y − x | ±0 |
//! | a + (−y) → a − y, (−x) + b → b − x | IEEE defines a − y as a + (−y); + commutes |
//! | a − (−y) → a + y | same |
//! | (−x)·y, x·(−y) → −(x·y); (−x)·(−y) → x·y | rounding is sign-symmetric |
//! | (−x)/y, x/(−y) → −(x/y) | same |
//! | (−x)·c, (−x)/c → x·(−c), x/(−c) for a constant c | same, and no negation left |
//! | a + b ≡ b + a, a·b ≡ b·a (shared node) | IEEE + and · commute exactly |
//!
//! Pulling negations outwards lets additions absorb them (a + (−y) becomes
//! a − y), so the recorded graph carries fewer negations than the engine
//! spells out. Never done: reassociation, reordering of sums, distribution,
//! fused multiply-add, x/x → 1 (x may be 0), 0/x → 0 (x may be 0), any
//! rewrite of sin, cos, sincos or sqrt other than folding (`libm` is not guaranteed
//! to be odd/even-symmetric bit for bit).

use super::float::{fold_bin, fold_un, Precision};
pub use super::ops::{BinOp, UnOp};
use rustc_hash::FxHashMap;

/// Index of a node in a [`Graph`] (or of an instruction in a
/// [`Program`]): operands always have smaller indices than their users.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The index as `usize`.
    #[inline(always)]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a node computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    /// Element `index` of input group `group` (groups in declaration order).
    Input {
        /// Input group, in the order the groups were declared.
        group: u32,
        /// Element within the group.
        index: u32,
    },
    /// A constant, stored as the `f64` that is exactly its value in the
    /// graph's precision (for [`Precision::F32`], an `f32` widened).
    Const(f64),
    /// A binary operation on two earlier nodes.
    Bin(BinOp, NodeId, NodeId),
    /// A unary operation on an earlier node.
    Un(UnOp, NodeId),
}

impl Op {
    /// The operands, in order (none for inputs and constants).
    pub fn operands(&self) -> impl Iterator<Item = NodeId> {
        let (a, b) = match *self {
            Op::Input { .. } | Op::Const(_) => (None, None),
            Op::Bin(_, a, b) => (Some(a), Some(b)),
            Op::Un(_, a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }

    /// The same operation on renumbered operands.
    pub(crate) fn map_operands(&self, f: impl Fn(NodeId) -> NodeId) -> Op {
        match *self {
            Op::Bin(o, a, b) => Op::Bin(o, f(a), f(b)),
            Op::Un(o, a) => Op::Un(o, f(a)),
            other => other,
        }
    }
}

/// A named group of inputs (e.g. `q`), in declaration order.
#[derive(Clone, Debug, PartialEq)]
pub struct InputGroup {
    /// Name given to [`super::Ctx::inputs`].
    pub name: String,
    /// Number of elements.
    pub len: usize,
}

/// A named group of outputs (e.g. `tau`) and the nodes holding its values.
/// A node may appear several times (a symmetric mass matrix), and may be a
/// constant or an input.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputGroup {
    /// Name.
    pub name: String,
    /// One node per element.
    pub values: Vec<NodeId>,
}

/// The interning key. Inputs are never interned (each is unique anyway);
/// constants are keyed by their bits, so +0 and −0 stay distinct.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Bin(BinOp, u32, u32),
    Un(UnOp, u32),
}

/// Records nodes while the engine runs: applies the exact simplifications
/// and shares identical nodes. Node ids are creation order, so the graph is
/// topologically sorted by construction and numbering is deterministic.
pub(crate) struct Builder {
    pub(crate) precision: Precision,
    nodes: Vec<Op>,
    /// Node sharing. FxHash (rustc-hash): the keys are small integers we
    /// produce ourselves, so a DoS-resistant hasher only costs time; the
    /// map is only looked up, never iterated, so the hasher cannot change
    /// the graph.
    intern: FxHashMap<Key, u32>,
    pub(crate) inputs: Vec<InputGroup>,
}

impl Builder {
    pub(crate) fn new(precision: Precision) -> Self {
        Builder {
            precision,
            nodes: Vec::new(),
            intern: FxHashMap::default(),
            inputs: Vec::new(),
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Finishes the graph.
    pub(crate) fn finish(self, outputs: Vec<OutputGroup>) -> Graph {
        Graph {
            precision: self.precision,
            nodes: self.nodes,
            inputs: self.inputs,
            outputs,
        }
    }

    fn push(&mut self, op: Op) -> u32 {
        let id = u32::try_from(self.nodes.len()).expect("trace: more than 2^32 nodes");
        self.nodes.push(op);
        id
    }

    fn intern(&mut self, key: Key, op: Op) -> u32 {
        if let Some(&id) = self.intern.get(&key) {
            return id;
        }
        let id = self.push(op);
        self.intern.insert(key, id);
        id
    }

    /// Declares an input group and returns its element nodes.
    pub(crate) fn input_group(&mut self, name: &str, len: usize) -> Vec<u32> {
        let group = self.inputs.len() as u32;
        self.inputs.push(InputGroup {
            name: name.to_string(),
            len,
        });
        (0..len as u32)
            .map(|index| self.push(Op::Input { group, index }))
            .collect()
    }

    /// A model constant: rounded into the recording precision exactly as
    /// `Scalar::from_f64` rounds it for the numeric type.
    pub(crate) fn constant(&mut self, x: f64) -> u32 {
        let v = self.precision.round(x);
        self.stored_constant(v)
    }

    /// A constant already in the recording precision.
    fn stored_constant(&mut self, v: f64) -> u32 {
        self.intern(Key::Const(v.to_bits()), Op::Const(v))
    }

    /// The value of a constant node.
    #[inline(always)]
    pub(crate) fn const_value(&self, id: u32) -> Option<f64> {
        match self.nodes[id as usize] {
            Op::Const(v) => Some(v),
            _ => None,
        }
    }

    /// `Some(x)` when node `id` is `−x`.
    #[inline(always)]
    fn negated(&self, id: u32) -> Option<u32> {
        match self.nodes[id as usize] {
            Op::Un(UnOp::Neg, x) => Some(x.0),
            _ => None,
        }
    }

    fn is_zero(c: Option<f64>) -> bool {
        c == Some(0.0)
    }

    /// Interns `a op b` with the operands in canonical (id) order, for the
    /// commutative operations only: IEEE + and · commute exactly.
    fn intern_commutative(&mut self, op: BinOp, a: u32, b: u32) -> u32 {
        let (x, y) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Key::Bin(op, x, y), Op::Bin(op, NodeId(x), NodeId(y)))
    }

    fn intern_ordered(&mut self, op: BinOp, a: u32, b: u32) -> u32 {
        self.intern(Key::Bin(op, a, b), Op::Bin(op, NodeId(a), NodeId(b)))
    }

    /// Records `a op b`, simplified (see the module docs for each rule).
    pub(crate) fn bin(&mut self, op: BinOp, a: u32, b: u32) -> u32 {
        let (ca, cb) = (self.const_value(a), self.const_value(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            let v = fold_bin(self.precision, op, x, y);
            return self.stored_constant(v);
        }
        match op {
            BinOp::Add => self.add(a, b, ca, cb),
            BinOp::Sub => self.sub(a, b, ca, cb),
            BinOp::Mul => self.mul(a, b, ca, cb),
            BinOp::Div => self.div(a, b, ca, cb),
        }
    }

    fn add(&mut self, a: u32, b: u32, ca: Option<f64>, cb: Option<f64>) -> u32 {
        if Self::is_zero(cb) {
            return a;
        }
        if Self::is_zero(ca) {
            return b;
        }
        if let Some(y) = self.negated(b) {
            return self.bin(BinOp::Sub, a, y);
        }
        if let Some(x) = self.negated(a) {
            return self.bin(BinOp::Sub, b, x);
        }
        self.intern_commutative(BinOp::Add, a, b)
    }

    fn sub(&mut self, a: u32, b: u32, ca: Option<f64>, cb: Option<f64>) -> u32 {
        if Self::is_zero(cb) {
            return a;
        }
        if Self::is_zero(ca) {
            return self.un(UnOp::Neg, b);
        }
        if a == b {
            return self.stored_constant(0.0);
        }
        if let Some(y) = self.negated(b) {
            return self.bin(BinOp::Add, a, y);
        }
        self.intern_ordered(BinOp::Sub, a, b)
    }

    fn mul(&mut self, a: u32, b: u32, ca: Option<f64>, cb: Option<f64>) -> u32 {
        for (c, x) in [(ca, b), (cb, a)] {
            let Some(v) = c else { continue };
            if v == 1.0 {
                return x;
            }
            if v == -1.0 {
                return self.un(UnOp::Neg, x);
            }
            if v == 0.0 {
                // ±0 · finite x is an exact zero; only its sign is unknown.
                return self.stored_constant(0.0);
            }
        }
        match (self.negated(a), self.negated(b)) {
            (Some(x), Some(y)) => return self.bin(BinOp::Mul, x, y),
            (Some(x), None) => {
                return match cb {
                    Some(c) => {
                        let nc = self.stored_constant(-c);
                        self.bin(BinOp::Mul, x, nc)
                    }
                    None => {
                        let p = self.bin(BinOp::Mul, x, b);
                        self.un(UnOp::Neg, p)
                    }
                };
            }
            (None, Some(y)) => {
                return match ca {
                    Some(c) => {
                        let nc = self.stored_constant(-c);
                        self.bin(BinOp::Mul, nc, y)
                    }
                    None => {
                        let p = self.bin(BinOp::Mul, a, y);
                        self.un(UnOp::Neg, p)
                    }
                };
            }
            (None, None) => {}
        }
        self.intern_commutative(BinOp::Mul, a, b)
    }

    fn div(&mut self, a: u32, b: u32, ca: Option<f64>, cb: Option<f64>) -> u32 {
        if cb == Some(1.0) {
            return a;
        }
        if cb == Some(-1.0) {
            return self.un(UnOp::Neg, a);
        }
        if let Some(x) = self.negated(a) {
            return match cb {
                Some(c) => {
                    let nc = self.stored_constant(-c);
                    self.bin(BinOp::Div, x, nc)
                }
                None => {
                    let q = self.bin(BinOp::Div, x, b);
                    self.un(UnOp::Neg, q)
                }
            };
        }
        if let Some(y) = self.negated(b) {
            return match ca {
                Some(c) => {
                    let nc = self.stored_constant(-c);
                    self.bin(BinOp::Div, nc, y)
                }
                None => {
                    let q = self.bin(BinOp::Div, a, y);
                    self.un(UnOp::Neg, q)
                }
            };
        }
        self.intern_ordered(BinOp::Div, a, b)
    }

    /// Records `op a`, simplified.
    pub(crate) fn un(&mut self, op: UnOp, a: u32) -> u32 {
        if let Some(x) = self.const_value(a) {
            let v = fold_un(self.precision, op, x);
            return self.stored_constant(v);
        }
        if op == UnOp::Neg {
            match self.nodes[a as usize] {
                Op::Un(UnOp::Neg, x) => return x.0,
                Op::Bin(BinOp::Sub, x, y) => return self.bin(BinOp::Sub, y.0, x.0),
                _ => {}
            }
        }
        self.intern(Key::Un(op, a), Op::Un(op, NodeId(a)))
    }
}

/// A recorded expression graph: every node the simplifying recorder kept,
/// in creation order (a topological order), plus the named inputs and
/// outputs. It may hold dead nodes; [`Graph::program`] removes them.
#[derive(Clone, Debug)]
pub struct Graph {
    precision: Precision,
    nodes: Vec<Op>,
    inputs: Vec<InputGroup>,
    outputs: Vec<OutputGroup>,
}

impl Graph {
    /// The precision the graph was recorded (and constants folded) in.
    pub fn precision(&self) -> Precision {
        self.precision
    }
    /// Every recorded node, dead ones included, in creation order.
    pub fn nodes(&self) -> &[Op] {
        &self.nodes
    }
    /// One node.
    pub fn node(&self, id: NodeId) -> Op {
        self.nodes[id.index()]
    }
    /// The input groups, in declaration order.
    pub fn inputs(&self) -> &[InputGroup] {
        &self.inputs
    }
    /// The output groups, in declaration order.
    pub fn outputs(&self) -> &[OutputGroup] {
        &self.outputs
    }
    /// One output group by name.
    pub fn output(&self, name: &str) -> Option<&OutputGroup> {
        self.outputs.iter().find(|o| o.name == name)
    }
    /// The value of node `id` if it is a constant.
    pub fn const_value(&self, id: NodeId) -> Option<f64> {
        match self.nodes[id.index()] {
            Op::Const(v) => Some(v),
            _ => None,
        }
    }
}
