//! Coupled mimic joints: with q_m = k·q_master + o, the coupled dynamics
//! are the uncoupled ones seen through v_u = T·v_c, so M_c = Tᵀ M_u T and
//! τ_c = Tᵀ τ_u. This checks RNEA, CRBA, A_G and Jacobians of the coupled
//! model against the independent-DoF model of the same URDF.

mod common;
use common::*;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::crba::crba;
use tauforge::engine::jacobian::{frame_jacobian, ReferenceFrame};
use tauforge::engine::rnea::rnea;
use tauforge::engine::Data;
use tauforge::model::urdf::{parse, LoadOptions};

#[test]
fn mimic_coupled_dynamics_are_the_uncoupled_ones_through_t() {
    for floating in [false, true] {
        let base = LoadOptions {
            floating_base: floating,
            ..LoadOptions::default()
        };
        let mu = parse(GRIPPER, "gripper.urdf", &base).expect("uncoupled");
        let mc = parse(
            GRIPPER,
            "gripper.urdf",
            &LoadOptions {
                couple_mimic: true,
                ..base
            },
        )
        .expect("coupled");
        assert_eq!(mu.nv, mc.nv + 2);
        assert_eq!(mc.joint_names(), vec!["wrist", "a_finger"]);
        // T (nv_u × nv_c) and the map of configurations.
        let (nvu, nvc) = (mu.nv, mc.nv);
        let mut t = vec![0.0; nvu * nvc];
        for (bu, bc) in mu.bodies.iter().zip(&mc.bodies) {
            assert_eq!(bu.joint_name, bc.joint_name);
            let k = bc.mimic.map(|m| m.multiplier).unwrap_or(1.0);
            for d in 0..bu.kind.nv() {
                t[(bu.idx_v + d) * nvc + bc.idx_v + d] = k;
            }
        }
        let qu_of = |qc: &[f64]| {
            let mut qu = vec![0.0; mu.nq];
            for (bu, bc) in mu.bodies.iter().zip(&mc.bodies) {
                match bc.mimic {
                    Some(m) => qu[bu.idx_q] = m.multiplier * qc[bc.idx_q] + m.offset,
                    None => {
                        qu[bu.idx_q..bu.idx_q + bu.kind.nq()].copy_from_slice(&qc[bc.idx_q..bc.idx_q + bc.kind.nq()])
                    }
                }
            }
            qu
        };
        let tmul = |x: &[f64]| {
            (0..nvu)
                .map(|i| (0..nvc).map(|j| t[i * nvc + j] * x[j]).sum())
                .collect::<Vec<f64>>()
        };
        let ttmul = |x: &[f64]| {
            (0..nvc)
                .map(|j| (0..nvu).map(|i| t[i * nvc + j] * x[i]).sum())
                .collect::<Vec<f64>>()
        };
        let (mut du, mut dc) = (Data::<f64>::new(&mu), Data::<f64>::new(&mc));
        let mut r = rng(70);
        for _ in 0..20 {
            let qc = random_q(&mc, &mut r);
            let vc = random_vec(nvc, 1.0, &mut r);
            let ac = random_vec(nvc, 1.0, &mut r);
            let qu = qu_of(&qc);
            let tau_c = rnea(&mc, &mut dc, &qc, &vc, &ac).to_vec();
            let tau_u = rnea(&mu, &mut du, &qu, &tmul(&vc), &tmul(&ac)).to_vec();
            assert!(rel_err(&tau_c, &ttmul(&tau_u)) < 1e-12, "floating={floating}: τ");
            let m_c = crba(&mc, &mut dc, &qc).to_vec();
            let m_u = crba(&mu, &mut du, &qu).to_vec();
            for j in 0..nvc {
                let col_u: Vec<f64> = (0..nvu)
                    .map(|i| (0..nvu).map(|k| m_u[i * nvu + k] * t[k * nvc + j]).sum())
                    .collect();
                let want = ttmul(&col_u);
                let got: Vec<f64> = (0..nvc).map(|i| m_c[i * nvc + j]).collect();
                assert!(rel_err(&got, &want) < 1e-12, "floating={floating}: M column {j}");
            }
            let ag_c = centroidal_momentum_matrix(&mc, &mut dc, &qc).to_vec();
            let ag_u = centroidal_momentum_matrix(&mu, &mut du, &qu).to_vec();
            let hu: Vec<f64> = (0..6)
                .map(|i| (0..nvu).map(|k| ag_u[i * nvu + k] * tmul(&vc)[k]).sum())
                .collect();
            let hc: Vec<f64> = (0..6)
                .map(|i| (0..nvc).map(|k| ag_c[i * nvc + k] * vc[k]).sum())
                .collect();
            assert!(rel_err(&hc, &hu) < 1e-12, "floating={floating}: A_G v");
            let f = mc.frame_id("tip_b").expect("frame");
            let (mut jc, mut ju) = (vec![0.0; 6 * nvc], vec![0.0; 6 * nvu]);
            frame_jacobian(&mc, &mut dc, &qc, f, ReferenceFrame::Local, &mut jc);
            frame_jacobian(&mu, &mut du, &qu, f, ReferenceFrame::Local, &mut ju);
            let vu = tmul(&vc);
            let twc: Vec<f64> = (0..6)
                .map(|i| (0..nvc).map(|k| jc[i * nvc + k] * vc[k]).sum())
                .collect();
            let twu: Vec<f64> = (0..6)
                .map(|i| (0..nvu).map(|k| ju[i * nvu + k] * vu[k]).sum())
                .collect();
            assert!(rel_err(&twc, &twu) < 1e-12, "floating={floating}: J v");
        }
    }
}
