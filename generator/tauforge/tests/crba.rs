//! CRBA: M is symmetric positive definite and its columns are RNEA's
//! responses to unit accelerations.

mod common;
use common::*;
use nalgebra::DMatrix;
use tauforge::engine::crba::crba;
use tauforge::engine::rnea::{generalized_gravity, rnea};
use tauforge::engine::Data;

#[test]
fn crba_is_symmetric_positive_definite() {
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(10);
        let nv = model.nv;
        for _ in 0..20 {
            let q = random_q(&model, &mut r);
            let m = crba(&model, &mut data, &q).to_vec();
            for i in 0..nv {
                for j in 0..nv {
                    // Exactly symmetric: each pair is computed once.
                    assert_eq!(m[i * nv + j].to_bits(), m[j * nv + i].to_bits(), "{name}: M[{i}][{j}]");
                }
            }
            let mm = DMatrix::from_row_slice(nv, nv, &m);
            assert!(mm.clone().cholesky().is_some(), "{name}: M not positive definite");
            let eig = mm.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{name}: min eigenvalue {}", eig.min());
        }
    }
}

#[test]
fn crba_columns_match_rnea_unit_accelerations() {
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(11);
        let nv = model.nv;
        let q = random_q(&model, &mut r);
        let m = crba(&model, &mut data, &q).to_vec();
        let g = generalized_gravity(&model, &mut data, &q).to_vec();
        let zero = vec![0.0; nv];
        for k in 0..nv {
            let mut e = vec![0.0; nv];
            e[k] = 1.0;
            let tau = rnea(&model, &mut data, &q, &zero, &e).to_vec();
            let col: Vec<f64> = (0..nv).map(|i| tau[i] - g[i]).collect();
            let mk: Vec<f64> = (0..nv).map(|i| m[i * nv + k]).collect();
            let err = rel_err(&mk, &col);
            assert!(err < 1e-11, "{name}: column {k}: {err:e}");
        }
    }
}
