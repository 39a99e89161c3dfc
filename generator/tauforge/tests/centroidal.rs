//! A_G·v equals the centroidal momentum summed link by link.

mod common;
use common::*;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::rnea::rnea;
use tauforge::engine::spatial::{add3, cross, mul_mv, sub3};
use tauforge::engine::Data;

#[test]
fn centroidal_matrix_times_v_is_the_sum_of_link_momenta() {
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(20);
        let nv = model.nv;
        for _ in 0..10 {
            let q = random_q(&model, &mut r);
            let v = random_vec(nv, 1.5, &mut r);
            let ag = centroidal_momentum_matrix(&model, &mut data, &q).to_vec();
            let hg: Vec<f64> = (0..6).map(|i| (0..nv).map(|j| ag[i * nv + j] * v[j]).sum()).collect();
            // Independently: body velocities from RNEA's forward pass, each
            // body's momentum m·ċ_i and I_c·ω + c_i × m ċ_i in world axes.
            let c = center_of_mass(&model, &mut data, &q);
            let z = vec![0.0; nv];
            rnea(&model, &mut data, &q, &v, &z);
            tauforge::engine::kinematics::forward_kinematics(&model, &mut data, &q);
            let mut lin = [0.0; 3];
            let mut ang = [0.0; 3];
            for (i, b) in model.bodies.iter().enumerate() {
                let mass = b.inertia.mass;
                if mass == 0.0 && b.inertia.inertia_o.iter().flatten().all(|x| *x == 0.0) {
                    continue;
                }
                let x = &data.o_m_i[i];
                let vi = &data.v[i];
                // Momentum about the body origin in body axes, then to world.
                let y = tauforge::engine::spatial::Inertia::<f64>::from_body(&b.inertia);
                let h = y.mul_motion(vi);
                let hw = x.act_force(&h);
                lin = add3(&lin, &hw.lin);
                // Moment about the CoM: n_O − c × f.
                ang = add3(&ang, &sub3(&hw.ang, &cross(&c, &hw.lin)));
                let _ = mul_mv::<f64>;
            }
            let want = [lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]];
            let e = rel_err(&hg, &want);
            assert!(e < 1e-11, "{name}: A_G v vs Σ link momenta: {e:e}");
        }
    }
}

#[test]
fn centroidal_linear_momentum_is_mass_times_com_velocity() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let mut r = rng(21);
    let nv = model.nv;
    let q = random_q(&model, &mut r);
    let v = random_vec(nv, 1.0, &mut r);
    let ag = centroidal_momentum_matrix(&model, &mut data, &q).to_vec();
    let l: Vec<f64> = (0..3).map(|i| (0..nv).map(|j| ag[i * nv + j] * v[j]).sum()).collect();
    // ċ by central differences along q ⊕ t v.
    let h = 1e-6;
    let cp = center_of_mass(
        &model,
        &mut data,
        &tauforge::engine::configuration::integrate(&model, &q, &v.iter().map(|x| x * h).collect::<Vec<_>>()),
    );
    let cm = center_of_mass(
        &model,
        &mut data,
        &tauforge::engine::configuration::integrate(&model, &q, &v.iter().map(|x| -x * h).collect::<Vec<_>>()),
    );
    let m = model.total_mass();
    let want: Vec<f64> = (0..3).map(|k| m * (cp[k] - cm[k]) / (2.0 * h)).collect();
    let e = rel_err(&l, &want);
    assert!(e < 1e-6, "m ċ: {e:e} {l:?} {want:?}");
}
