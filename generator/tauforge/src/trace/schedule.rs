//! The emitter-ready form of a graph: dead code removed, instructions
//! renumbered densely, in a topological order, and operation counts.

use super::float::Precision;
use super::graph::{BinOp, Graph, InputGroup, NodeId, Op, OutputGroup, UnOp};
use super::TraceError;
use std::fmt;

/// One instruction of a [`Program`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instr {
    /// What it computes; operands are indices of earlier instructions.
    pub op: Op,
    /// True when some output element is this instruction's value.
    pub is_output: bool,
}

/// A straight-line program: the live part of a [`Graph`] for a chosen set
/// of outputs.
///
/// Instruction `k` only reads instructions `< k`. The order is the
/// recording order restricted to live nodes, so the numbering depends only
/// on the engine's operation sequence: the same model gives the same
/// program, run after run (no hash-map order leaks in). Inputs and
/// constants are instructions too ([`Op::Input`], [`Op::Const`]), so an
/// output element can be a constant or an input; unused inputs are
/// dropped from `instrs` but every input group keeps its declared length.
#[derive(Clone, Debug)]
pub struct Program {
    /// Precision of every value and constant.
    pub precision: Precision,
    /// The input groups, in declaration order (all of them, used or not).
    pub inputs: Vec<InputGroup>,
    /// The instructions, in a topological order.
    pub instrs: Vec<Instr>,
    /// The output groups; values are instruction indices.
    pub outputs: Vec<OutputGroup>,
}

impl Program {
    pub(crate) fn from_graph(g: &Graph, outputs: &[OutputGroup]) -> Program {
        let nodes = g.nodes();
        let n = nodes.len();
        // Operands precede users, so one backward sweep marks every node
        // reachable from the outputs.
        let mut live = vec![false; n];
        let mut is_out = vec![false; n];
        for o in outputs {
            for &id in &o.values {
                live[id.index()] = true;
                is_out[id.index()] = true;
            }
        }
        for i in (0..n).rev() {
            if live[i] {
                for a in nodes[i].operands() {
                    live[a.index()] = true;
                }
            }
        }
        const DEAD: u32 = u32::MAX;
        let mut new_id = vec![DEAD; n];
        let mut instrs = Vec::with_capacity(live.iter().filter(|&&l| l).count());
        for i in 0..n {
            if live[i] {
                new_id[i] = instrs.len() as u32;
                let op = nodes[i].map_operands(|a| NodeId(new_id[a.index()]));
                instrs.push(Instr {
                    op,
                    is_output: is_out[i],
                });
            }
        }
        let outputs = outputs
            .iter()
            .map(|o| OutputGroup {
                name: o.name.clone(),
                values: o.values.iter().map(|&id| NodeId(new_id[id.index()])).collect(),
            })
            .collect();
        Program {
            precision: g.precision(),
            inputs: g.inputs().to_vec(),
            instrs,
            outputs,
        }
    }

    /// Operation counts (subtractions count as additions).
    pub fn op_counts(&self) -> OpCounts {
        let mut c = OpCounts::default();
        for ins in &self.instrs {
            match ins.op {
                Op::Input { .. } => c.inputs += 1,
                Op::Const(_) => c.consts += 1,
                Op::Bin(BinOp::Add | BinOp::Sub, ..) => c.add += 1,
                Op::Bin(BinOp::Mul, ..) => c.mul += 1,
                Op::Bin(BinOp::Div, ..) => c.div += 1,
                Op::Un(UnOp::Neg, _) => c.neg += 1,
                Op::Un(UnOp::Sqrt, _) => c.sqrt += 1,
                Op::Un(UnOp::Sin | UnOp::SinOfSinCos, _) => c.sin += 1,
                Op::Un(UnOp::Cos | UnOp::CosOfSinCos, _) => c.cos += 1,
            }
        }
        c
    }

    /// One output group by name.
    pub fn output(&self, name: &str) -> Option<&OutputGroup> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// For each instruction, the index of the last instruction reading it
    /// (`None` if only outputs read it): what an emitter needs to reuse
    /// registers or locals.
    pub fn last_uses(&self) -> Vec<Option<u32>> {
        let mut last = vec![None; self.instrs.len()];
        for (k, ins) in self.instrs.iter().enumerate() {
            for a in ins.op.operands() {
                last[a.index()] = Some(k as u32);
            }
        }
        last
    }
}

/// Live operation counts of a program.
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
    /// Sines.
    pub sin: usize,
    /// Cosines.
    pub cos: usize,
    /// Distinct constants used (not operations; for information).
    pub consts: usize,
    /// Inputs used (not operations; for information).
    pub inputs: usize,
}

impl OpCounts {
    /// Arithmetic operations: everything but inputs and constants.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.neg + self.sqrt + self.sin + self.cos
    }
}

impl fmt::Display for OpCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "add {} mul {} div {} neg {} sqrt {} sin {} cos {} (total {}; {} constants, {} inputs)",
            self.add,
            self.mul,
            self.div,
            self.neg,
            self.sqrt,
            self.sin,
            self.cos,
            self.total(),
            self.consts,
            self.inputs
        )
    }
}

impl Graph {
    /// The straight-line program computing every output (dead code
    /// removed, nodes renumbered densely in creation order).
    pub fn program(&self) -> Program {
        Program::from_graph(self, self.outputs())
    }

    /// The program computing only the named output groups (in the order
    /// given), e.g. `["tau"]`.
    pub fn program_for(&self, names: &[&str]) -> Result<Program, TraceError> {
        let mut groups = Vec::with_capacity(names.len());
        for &n in names {
            let g = self.output(n).ok_or_else(|| TraceError::UnknownOutput(n.to_string()))?;
            groups.push(g.clone());
        }
        Ok(Program::from_graph(self, &groups))
    }

    /// Operation counts of [`Graph::program`] (live nodes only).
    pub fn op_counts(&self) -> OpCounts {
        self.program().op_counts()
    }

    /// Operation counts of the named output groups, after dead-code
    /// elimination (shared subexpressions counted once).
    pub fn op_counts_for(&self, names: &[&str]) -> Result<OpCounts, TraceError> {
        Ok(self.program_for(names)?.op_counts())
    }
}
