//! The same engine code in f32 agrees with f64 to 1e-4 relative on the
//! reference humanoid.

mod common;
use common::*;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::crba::crba;
use tauforge::engine::rnea::rnea;
use tauforge::engine::Data;

fn f32s(x: &[f64]) -> Vec<f32> {
    x.iter().map(|v| *v as f32).collect()
}
fn f64s(x: &[f32]) -> Vec<f64> {
    x.iter().map(|v| *v as f64).collect()
}

#[test]
fn scalar_f32_agrees_with_f64() {
    let model = humanoid();
    let mut d64 = Data::<f64>::new(&model);
    let mut d32 = Data::<f32>::new(&model);
    let mut r = rng(60);
    let mut worst = [0.0f64; 3];
    for _ in 0..50 {
        // Inputs exactly representable in f32, so only the arithmetic differs.
        let q = f64s(&f32s(&random_q(&model, &mut r)));
        let v = f64s(&f32s(&random_vec(model.nv, 1.0, &mut r)));
        let a = f64s(&f32s(&random_vec(model.nv, 1.0, &mut r)));
        let (q32, v32, a32) = (f32s(&q), f32s(&v), f32s(&a));
        let t64 = rnea(&model, &mut d64, &q, &v, &a).to_vec();
        let t32 = f64s(rnea(&model, &mut d32, &q32, &v32, &a32));
        let m64 = crba(&model, &mut d64, &q).to_vec();
        let m32 = f64s(crba(&model, &mut d32, &q32));
        let g64 = centroidal_momentum_matrix(&model, &mut d64, &q).to_vec();
        let g32 = f64s(centroidal_momentum_matrix(&model, &mut d32, &q32));
        // Relative to each quantity's largest entry.
        for (k, (x, y)) in [(&t32, &t64), (&m32, &m64), (&g32, &g64)].into_iter().enumerate() {
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = x.iter().zip(y.iter()).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
            worst[k] = worst[k].max(err);
        }
    }
    for (k, w) in worst.iter().enumerate() {
        assert!(*w < 1e-4, "quantity {k} (tau, M, A_G): f32 vs f64 {w:e}");
    }
    eprintln!(
        "f32 vs f64 worst relative error: tau {:e}, M {:e}, A_G {:e}",
        worst[0], worst[1], worst[2]
    );
}
