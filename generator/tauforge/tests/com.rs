//! Centre of mass: weighted link CoMs, and the floating base's invariance.

mod common;
use common::*;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::kinematics::forward_kinematics;
use tauforge::engine::Data;

#[test]
fn com_is_the_mass_weighted_mean_of_link_coms() {
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(30);
        let q = random_q(&model, &mut r);
        let c = center_of_mass(&model, &mut data, &q);
        assert!((data.mass - model.total_mass()).abs() < 1e-12, "{name}");
        forward_kinematics(&model, &mut data, &q);
        let mut acc = [0.0; 3];
        let mut m = 0.0;
        for (i, b) in model.bodies.iter().enumerate() {
            if b.inertia.mass == 0.0 {
                continue;
            }
            let ci = b.inertia.h.map(|h| h / b.inertia.mass);
            let w = data.o_m_i[i].act_point(&ci);
            for k in 0..3 {
                acc[k] += b.inertia.mass * w[k];
            }
            m += b.inertia.mass;
        }
        for k in 0..3 {
            assert!(
                (c[k] - acc[k] / m).abs() < 1e-12,
                "{name}: com[{k}] {} vs {}",
                c[k],
                acc[k] / m
            );
        }
    }
}

#[test]
fn com_moves_with_the_base() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let q0 = model.neutral();
    let c0 = center_of_mass(&model, &mut data, &q0);
    let mut q1 = q0.clone();
    q1[0] += 0.25;
    q1[2] -= 0.5;
    let c1 = center_of_mass(&model, &mut data, &q1);
    assert!((c1[0] - c0[0] - 0.25).abs() < 1e-14);
    assert!((c1[1] - c0[1]).abs() < 1e-14);
    assert!((c1[2] - c0[2] + 0.5).abs() < 1e-14);
}
