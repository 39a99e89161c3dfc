//! The reference interpreter: runs a [`Program`] on numbers, one IEEE
//! operation per instruction, in the recording precision.
//!
//! It is the oracle the emitted code is held to (and what the tests compare
//! to the numeric engine before an emitter exists): each instruction calls
//! the same `apply_bin` / `apply_un` as constant folding, which call the
//! runtime's `Scalar` impl of `f32` / `f64`, i.e. plain IEEE operators and
//! `libm`.

use super::float::{apply_bin, apply_un, TraceFloat};
use super::graph::{NodeId, Op};
use super::schedule::Program;
use super::TraceError;

/// Evaluates one [`Program`] repeatedly, reusing its value buffer.
#[derive(Clone, Debug)]
pub struct Evaluator<'p, F> {
    program: &'p Program,
    values: Vec<F>,
}

impl<'p, F: TraceFloat> Evaluator<'p, F> {
    /// An evaluator for `program`, which must have been recorded in `F`:
    /// its constants were rounded and folded in that precision, so
    /// evaluating it in another would be neither engine's result.
    pub fn new(program: &'p Program) -> Result<Self, TraceError> {
        if program.precision != F::PRECISION {
            return Err(TraceError::PrecisionMismatch {
                recorded: program.precision,
                requested: F::PRECISION,
            });
        }
        let mut values = vec![F::default(); program.instrs.len()];
        // Constants do not change between runs: load them once.
        for (v, ins) in values.iter_mut().zip(&program.instrs) {
            if let Op::Const(c) = ins.op {
                *v = F::from_stored(c);
            }
        }
        Ok(Evaluator { program, values })
    }

    /// Runs the program on one input slice per input group, in declaration
    /// order. Read the results with [`Evaluator::output`] or
    /// [`Evaluator::value`].
    pub fn run(&mut self, inputs: &[&[F]]) -> Result<(), TraceError> {
        let decl = &self.program.inputs;
        if inputs.len() != decl.len() || inputs.iter().zip(decl).any(|(x, d)| x.len() != d.len) {
            return Err(TraceError::InputShape {
                expected: decl.iter().map(|d| d.len).collect(),
                got: inputs.iter().map(|x| x.len()).collect(),
            });
        }
        let vals = &mut self.values;
        for (k, ins) in self.program.instrs.iter().enumerate() {
            let v = match ins.op {
                Op::Input { group, index } => inputs[group as usize][index as usize],
                Op::Const(_) => continue,
                Op::Bin(op, a, b) => apply_bin(op, vals[a.index()], vals[b.index()]),
                Op::Un(op, a) => apply_un(op, vals[a.index()]),
            };
            vals[k] = v;
        }
        Ok(())
    }

    /// The value of one instruction after [`Evaluator::run`].
    pub fn value(&self, id: NodeId) -> F {
        self.values[id.index()]
    }

    /// The values of output group `name` after [`Evaluator::run`].
    pub fn output(&self, name: &str) -> Option<Vec<F>> {
        let g = self.program.output(name)?;
        Some(g.values.iter().map(|&id| self.values[id.index()]).collect())
    }

    /// The values of every output group, in declaration order.
    pub fn outputs(&self) -> Vec<Vec<F>> {
        self.program
            .outputs
            .iter()
            .map(|g| g.values.iter().map(|&id| self.values[id.index()]).collect())
            .collect()
    }
}

impl Program {
    /// One-shot evaluation: every output group's values, in declaration
    /// order. For many evaluations keep an [`Evaluator`].
    pub fn eval<F: TraceFloat>(&self, inputs: &[&[F]]) -> Result<Vec<Vec<F>>, TraceError> {
        let mut e = Evaluator::new(self)?;
        e.run(inputs)?;
        Ok(e.outputs())
    }
}
