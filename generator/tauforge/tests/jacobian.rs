//! Frame Jacobians: J·v equals the frame twist from the RNEA forward pass,
//! and the LOCAL_WORLD_ALIGNED linear rows equal the derivative of the
//! frame position.

mod common;
use common::*;
use tauforge::engine::configuration::integrate;
use tauforge::engine::jacobian::{frame_jacobian, ReferenceFrame};
use tauforge::engine::kinematics::{frame_placement, frames_forward_kinematics};
use tauforge::engine::rnea::rnea;
use tauforge::engine::Data;

fn mul(j: &[f64], v: &[f64], nv: usize) -> Vec<f64> {
    (0..6).map(|r| (0..nv).map(|c| j[r * nv + c] * v[c]).sum()).collect()
}

#[test]
fn jacobian_local_times_v_is_the_frame_twist() {
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(40);
        let nv = model.nv;
        let q = random_q(&model, &mut r);
        let v = random_vec(nv, 1.0, &mut r);
        let mut jac = vec![0.0; 6 * nv];
        for (fid, f) in model.frames.iter().enumerate() {
            let Some(b) = f.body else { continue };
            frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::Local, &mut jac);
            let jv = mul(&jac, &v, nv);
            rnea(&model, &mut data, &q, &v, &vec![0.0; nv]);
            let x = tauforge::engine::spatial::Se3::<f64>::from_pose(&f.placement);
            let tw = x.act_inv_motion(&data.v[b]).to_array();
            let e = rel_err(&jv, &tw);
            assert!(e < 1e-12, "{name}: frame {}: {e:e}", f.name);
        }
    }
}

#[test]
fn jacobian_world_aligned_is_the_derivative_of_the_frame_position() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let mut r = rng(41);
    let nv = model.nv;
    let q = random_q(&model, &mut r);
    let v = random_vec(nv, 1.0, &mut r);
    let h = 1e-6;
    let qp = integrate(&model, &q, &v.iter().map(|x| x * h).collect::<Vec<_>>());
    let qm = integrate(&model, &q, &v.iter().map(|x| -x * h).collect::<Vec<_>>());
    let mut jac = vec![0.0; 6 * nv];
    let mut jw = vec![0.0; 6 * nv];
    for fid in [model.frame_id("l_sole"), model.frame_id("r_sole")]
        .into_iter()
        .flatten()
    {
        frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::LocalWorldAligned, &mut jac);
        frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::World, &mut jw);
        let jv = mul(&jac, &v, nv);
        frames_forward_kinematics(&model, &mut data, &qp);
        let pp = frame_placement(&model, &data, fid).trans;
        frames_forward_kinematics(&model, &mut data, &qm);
        let pm = frame_placement(&model, &data, fid).trans;
        let fd: Vec<f64> = (0..3).map(|k| (pp[k] - pm[k]) / (2.0 * h)).collect();
        let e = rel_err(&jv[..3], &fd);
        assert!(e < 1e-7, "frame {fid}: {e:e}");
        // Angular rows agree between WORLD and LOCAL_WORLD_ALIGNED.
        let jwv = mul(&jw, &v, nv);
        assert!(rel_err(&jwv[3..], &jv[3..]) < 1e-13);
    }
}
