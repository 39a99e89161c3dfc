//! The engine entry points the tracer records, with fixed input and output
//! names and layouts, so the tracer, the tests and the emitter agree on
//! what a traced function's arguments and results are.
//!
//! [`run`] is generic: the numeric reference (`T = f64`/`f32`) and the
//! recording (`T = Sym`) execute the very same code.

use super::float::Precision;
use super::graph::Graph;
use super::sym::{record_in, Sym};
use super::TraceError;
use crate::engine::centroidal::centroidal_momentum_matrix;
use crate::engine::com::center_of_mass;
use crate::engine::crba::crba;
use crate::engine::kinematics::frames_forward_kinematics;
use crate::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use crate::engine::Data;
use crate::model::Model;
use tauforge_runtime::Scalar;

/// A traceable engine function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// `tau = rnea(q, v, a)`, dim NV.
    Rnea,
    /// `mass_matrix = crba(q)`, NV×NV row-major (both triangles).
    Crba,
    /// `nle = nonlinear_effects(q, v)`, dim NV.
    NonlinearEffects,
    /// `gravity = generalized_gravity(q)`, dim NV.
    GeneralizedGravity,
    /// `com = center_of_mass(q)`, dim 3.
    CenterOfMass,
    /// `ag = centroidal_momentum_matrix(q)`, 6×NV row-major.
    CentroidalMomentumMatrix,
    /// `o_m_f = frames_forward_kinematics(q)`: for each frame in model
    /// order, its world rotation (row-major, 9 values) then translation
    /// (3 values).
    FramePlacements,
}

impl Function {
    /// Every function, in a fixed order.
    pub const ALL: [Function; 7] = [
        Function::Rnea,
        Function::Crba,
        Function::NonlinearEffects,
        Function::GeneralizedGravity,
        Function::CenterOfMass,
        Function::CentroidalMomentumMatrix,
        Function::FramePlacements,
    ];

    /// A snake-case name (also a valid Rust identifier).
    pub fn name(self) -> &'static str {
        match self {
            Function::Rnea => "rnea",
            Function::Crba => "crba",
            Function::NonlinearEffects => "nonlinear_effects",
            Function::GeneralizedGravity => "generalized_gravity",
            Function::CenterOfMass => "center_of_mass",
            Function::CentroidalMomentumMatrix => "centroidal_momentum_matrix",
            Function::FramePlacements => "frame_placements",
        }
    }

    /// Input groups `(name, len)`, in argument order.
    pub fn inputs(self, model: &Model) -> Vec<(&'static str, usize)> {
        let (nq, nv) = (model.nq, model.nv);
        match self {
            Function::Rnea => vec![("q", nq), ("v", nv), ("a", nv)],
            Function::NonlinearEffects => vec![("q", nq), ("v", nv)],
            _ => vec![("q", nq)],
        }
    }

    /// The name of the single output group.
    pub fn output_name(self) -> &'static str {
        match self {
            Function::Rnea => "tau",
            Function::Crba => "mass_matrix",
            Function::NonlinearEffects => "nle",
            Function::GeneralizedGravity => "gravity",
            Function::CenterOfMass => "com",
            Function::CentroidalMomentumMatrix => "ag",
            Function::FramePlacements => "o_m_f",
        }
    }
}

/// Runs `f` on scalar type `T` with one slice per input group (see
/// [`Function::inputs`]) and returns its output, flattened.
pub fn run<T: Scalar>(f: Function, model: &Model, data: &mut Data<T>, inputs: &[&[T]]) -> Vec<T> {
    assert_eq!(
        inputs.len(),
        f.inputs(model).len(),
        "{}: wrong number of input groups",
        f.name()
    );
    match f {
        Function::Rnea => rnea(model, data, inputs[0], inputs[1], inputs[2]).to_vec(),
        Function::Crba => crba(model, data, inputs[0]).to_vec(),
        Function::NonlinearEffects => nonlinear_effects(model, data, inputs[0], inputs[1]).to_vec(),
        Function::GeneralizedGravity => generalized_gravity(model, data, inputs[0]).to_vec(),
        Function::CenterOfMass => center_of_mass(model, data, inputs[0]).to_vec(),
        Function::CentroidalMomentumMatrix => centroidal_momentum_matrix(model, data, inputs[0]).to_vec(),
        Function::FramePlacements => {
            frames_forward_kinematics(model, data, inputs[0]);
            let mut out = Vec::with_capacity(12 * data.o_m_f.len());
            for x in &data.o_m_f {
                for row in &x.rot {
                    out.extend_from_slice(row);
                }
                out.extend_from_slice(&x.trans);
            }
            out
        }
    }
}

/// Records `f` on `model` in `precision`, with a fresh `Data::<Sym>` (so
/// the graph depends on nothing but the model, as an emitted function
/// must). Inputs are named as in [`Function::inputs`], the one output as
/// [`Function::output_name`].
pub fn trace(f: Function, model: &Model, precision: Precision) -> Result<Graph, TraceError> {
    trace_many(&[f], model, precision)
}

/// Records several functions into one graph (sharing their common
/// subexpressions), each with its own fresh `Data::<Sym>`. The inputs are
/// the union of theirs, in the order `q`, `v`, `a`; the outputs one group
/// per function, in the order given.
pub fn trace_many(fs: &[Function], model: &Model, precision: Precision) -> Result<Graph, TraceError> {
    record_in(precision, |ctx| {
        let mut groups: Vec<(&'static str, Vec<Sym>)> = Vec::new();
        for name in ["q", "v", "a"] {
            let len = fs
                .iter()
                .flat_map(|f| f.inputs(model))
                .find(|(n, _)| *n == name)
                .map(|(_, l)| l);
            if let Some(len) = len {
                groups.push((name, ctx.inputs(name, len)));
            }
        }
        let mut outputs = Vec::with_capacity(fs.len());
        for &f in fs {
            let args: Vec<&[Sym]> = f
                .inputs(model)
                .iter()
                .map(|(n, _)| {
                    groups
                        .iter()
                        .find(|(g, _)| g == n)
                        .map(|(_, s)| s.as_slice())
                        .expect("declared above")
                })
                .collect();
            let mut data = Data::<Sym>::new(model);
            outputs.push((f.output_name(), run(f, model, &mut data, &args)));
        }
        outputs
    })
}
