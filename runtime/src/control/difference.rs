//! The chart: state difference q ⊖ q₀ and its inverse q₀ ⊕ Δ (see the
//! module docs of [`crate::control`] for the conventions).

use super::real::Real;
use super::{check_len, dims, Coord, TickError};
use crate::rotation::quat_to_rot;

/// Below this (relative) size the small-angle series are used. The dropped
/// terms are O(ε⁴) ≈ 1e-16 relative, below `f64` rounding (and far below
/// `f32`'s), so one threshold serves both types.
const SMALL: f64 = 1e-4;

/// Hamilton product a ⊗ b of quaternions [x y z w] (scalar last), so that
/// R(a ⊗ b) = R(a)·R(b).
#[inline(always)]
fn quat_mul<T: Real>(a: [T; 4], b: [T; 4]) -> [T; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// The quaternion divided by its norm, or `DegenerateRotation` when the
/// squared norm is zero, NaN or overflows.
#[inline(always)]
fn normalized<T: Real>(q: [T; 4]) -> Result<[T; 4], TickError> {
    let [x, y, z, w] = q;
    let n2 = x * x + y * y + z * z + w * w;
    if n2 > T::zero() && n2.is_finite() {
        let n = n2.sqrt();
        Ok([x / n, y / n, z / n, w / n])
    } else {
        Err(TickError::DegenerateRotation)
    }
}

/// SO(3) logarithm of a quaternion [x y z w]: the rotation vector ω with
/// |ω| ∈ [0, π] and R(q) = exp(ω).
///
/// The quaternion is first flipped to w ≥ 0 (q and −q are the same
/// rotation); then ω = 2·atan2(‖u‖, w)·u/‖u‖ with u = (x, y, z), or the
/// series (2/w)·(1 − ‖u‖²/(3w²))·u when ‖u‖ < 1e-4·w. Both forms are
/// invariant to the quaternion's scale, and atan2 is well conditioned at
/// w → 0 (angle → π), so any finite nonzero quaternion gives a finite
/// result. At exactly w = 0 (angle π) the result is π·u/‖u‖ with u's
/// sign as given (−ω is the same rotation). The zero quaternion gives NaN.
pub fn log_quat<T: Real>(q: [T; 4]) -> [T; 3] {
    let [mut x, mut y, mut z, mut w] = q;
    if w < T::zero() {
        x = -x;
        y = -y;
        z = -z;
        w = -w;
    }
    let n2 = x * x + y * y + z * z;
    let n = n2.sqrt();
    let two = T::from_f64(2.0);
    let f = if n < T::from_f64(SMALL) * w {
        // atan2(n, w)/n = (1/w)·(1 − r²/3 + r⁴/5 − …), r = n/w.
        let r2 = n2 / (w * w);
        (two / w) * (T::one() - r2 / T::from_f64(3.0))
    } else {
        two * n.atan2(w) / n
    };
    [f * x, f * y, f * z]
}

/// SO(3) exponential as a unit quaternion [x y z w] (w ≥ 0 for |ω| ≤ π):
/// [sin(θ/2)·ω/θ, cos(θ/2)] with θ = |ω|, or its series below θ = 1e-4.
pub fn exp_quat<T: Real>(omega: [T; 3]) -> [T; 4] {
    let [wx, wy, wz] = omega;
    let th2 = wx * wx + wy * wy + wz * wz;
    let th = th2.sqrt();
    let (s, c) = if th < T::from_f64(SMALL) {
        // sin(θ/2)/θ = 1/2 − θ²/48 + …, cos(θ/2) = 1 − θ²/8 + …
        (
            T::from_f64(0.5) - th2 / T::from_f64(48.0),
            T::one() - th2 / T::from_f64(8.0),
        )
    } else {
        let h = th * T::from_f64(0.5);
        (h.sin() / th, h.cos())
    };
    [s * wx, s * wy, s * wz, c]
}

/// Splits `N` elements off the front of `s` as an array reference.
#[inline(always)]
fn take<'s, T, const N: usize>(s: &mut &'s [T], what: &'static str) -> Result<&'s [T; N], TickError> {
    let (head, tail) = s.split_at_checked(N).ok_or(TickError::Length {
        what,
        expected: N,
        got: s.len(),
    })?;
    *s = tail;
    head.try_into().map_err(|_| TickError::Length {
        what,
        expected: N,
        got: head.len(),
    })
}

/// Splits `N` elements off the front of a mutable slice as an array.
#[inline(always)]
fn take_mut<'s, T, const N: usize>(s: &mut &'s mut [T], what: &'static str) -> Result<&'s mut [T; N], TickError> {
    let whole = core::mem::take(s);
    let len = whole.len();
    let (head, tail) = whole.split_at_mut_checked(N).ok_or(TickError::Length {
        what,
        expected: N,
        got: len,
    })?;
    *s = tail;
    head.try_into().map_err(|_| TickError::Length {
        what,
        expected: N,
        got: len,
    })
}

/// Δθ = q ⊖ q₀ (dim NV) into `out_dq`: free flyer [R₀ᵀ(p − p₀); log(R₀ᵀR)],
/// `Scalar` q − q₀, `Unit2` atan2(c₀s − s₀c, c₀c + s₀s).
///
/// q's quaternion is normalized by its norm before use (a zero, NaN or
/// overflowing norm is [`TickError::DegenerateRotation`]); q₀'s is assumed
/// unit (its direction is what the logarithm sees, but R₀ᵀ would scale the
/// translation by ‖q₀‖²). `Unit2` pairs need not be unit (atan2 is
/// scale-invariant). Other non-finite inputs propagate to the output.
/// Errors: lengths (q₀ and q: NQ, `out_dq`: NV), degenerate quaternion.
pub fn difference<T: Real>(layout: &[Coord], q0: &[T], q: &[T], out_dq: &mut [T]) -> Result<(), TickError> {
    let (nq, nv) = dims(layout)?;
    check_len("q0", nq, q0.len())?;
    check_len("q", nq, q.len())?;
    check_len("out_dq", nv, out_dq.len())?;
    let (mut q0, mut q, mut out) = (q0, q, out_dq);
    for c in layout {
        match c {
            Coord::FreeFlyer => {
                let &[p0x, p0y, p0z, a0x, a0y, a0z, a0w] = take::<T, 7>(&mut q0, "q0")?;
                let &[px, py, pz, ax, ay, az, aw] = take::<T, 7>(&mut q, "q")?;
                let o = take_mut::<T, 6>(&mut out, "out_dq")?;
                let a = normalized([ax, ay, az, aw])?;
                let r0 = quat_to_rot(a0x, a0y, a0z, a0w);
                let (dx, dy, dz) = (px - p0x, py - p0y, pz - p0z);
                let [c0, c1, c2] = r0;
                // R₀ᵀ·d: row i of R₀ᵀ is column i of R₀.
                let lin = [
                    c0[0] * dx + c1[0] * dy + c2[0] * dz,
                    c0[1] * dx + c1[1] * dy + c2[1] * dz,
                    c0[2] * dx + c1[2] * dy + c2[2] * dz,
                ];
                let rel = quat_mul([-a0x, -a0y, -a0z, a0w], a);
                let [wx, wy, wz] = log_quat(rel);
                *o = [lin[0], lin[1], lin[2], wx, wy, wz];
            }
            Coord::Scalar => {
                let &[a0] = take::<T, 1>(&mut q0, "q0")?;
                let &[a] = take::<T, 1>(&mut q, "q")?;
                let o = take_mut::<T, 1>(&mut out, "out_dq")?;
                *o = [a - a0];
            }
            Coord::Unit2 => {
                let &[c0, s0] = take::<T, 2>(&mut q0, "q0")?;
                let &[c, s] = take::<T, 2>(&mut q, "q")?;
                let o = take_mut::<T, 1>(&mut out, "out_dq")?;
                *o = [(c0 * s - s0 * c).atan2(c0 * c + s0 * s)];
            }
        }
    }
    Ok(())
}

/// q = q₀ ⊕ Δ (dim NQ) into `out_q`, the inverse of [`difference`]: free
/// flyer p = p₀ + R₀·Δp and R = R₀·exp(ω) (quaternion q₀ ⊗ exp(ω),
/// normalized, sign chosen so that qw ≥ 0), `Scalar` q₀ + Δ, `Unit2`
/// (c₀, s₀) rotated by Δ (unit if q₀'s pair is).
///
/// `difference(q₀, integrate_chart(q₀, Δ)) = Δ` to rounding when each
/// rotation angle |ω| and each continuous-joint Δ is below π (beyond, ⊖
/// returns the equivalent rotation of angle ≤ π). Errors: lengths (q₀ and
/// `out_q`: NQ, Δ: NV), degenerate q₀ quaternion.
pub fn integrate_chart<T: Real>(layout: &[Coord], q0: &[T], dq: &[T], out_q: &mut [T]) -> Result<(), TickError> {
    let (nq, nv) = dims(layout)?;
    check_len("q0", nq, q0.len())?;
    check_len("dq", nv, dq.len())?;
    check_len("out_q", nq, out_q.len())?;
    let (mut q0, mut dq, mut out) = (q0, dq, out_q);
    for c in layout {
        match c {
            Coord::FreeFlyer => {
                let &[p0x, p0y, p0z, a0x, a0y, a0z, a0w] = take::<T, 7>(&mut q0, "q0")?;
                let &[dx, dy, dz, wx, wy, wz] = take::<T, 6>(&mut dq, "dq")?;
                let o = take_mut::<T, 7>(&mut out, "out_q")?;
                let [r0, r1, r2] = quat_to_rot(a0x, a0y, a0z, a0w);
                let px = p0x + (r0[0] * dx + r0[1] * dy + r0[2] * dz);
                let py = p0y + (r1[0] * dx + r1[1] * dy + r1[2] * dz);
                let pz = p0z + (r2[0] * dx + r2[1] * dy + r2[2] * dz);
                let [mut x, mut y, mut z, mut w] = normalized(quat_mul([a0x, a0y, a0z, a0w], exp_quat([wx, wy, wz])))?;
                if w < T::zero() {
                    x = -x;
                    y = -y;
                    z = -z;
                    w = -w;
                }
                *o = [px, py, pz, x, y, z, w];
            }
            Coord::Scalar => {
                let &[a0] = take::<T, 1>(&mut q0, "q0")?;
                let &[d] = take::<T, 1>(&mut dq, "dq")?;
                let o = take_mut::<T, 1>(&mut out, "out_q")?;
                *o = [a0 + d];
            }
            Coord::Unit2 => {
                let &[c0, s0] = take::<T, 2>(&mut q0, "q0")?;
                let &[d] = take::<T, 1>(&mut dq, "dq")?;
                let o = take_mut::<T, 2>(&mut out, "out_q")?;
                let (sd, cd) = (d.sin(), d.cos());
                *o = [c0 * cd - s0 * sd, s0 * cd + c0 * sd];
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_rng::Rng;
    use super::*;

    const LAYOUT: [Coord; 5] = [
        Coord::FreeFlyer,
        Coord::Scalar,
        Coord::Unit2,
        Coord::Scalar,
        Coord::Unit2,
    ];
    const NQ: usize = 7 + 1 + 2 + 1 + 2;
    const NV: usize = 6 + 1 + 1 + 1 + 1;
    const ALMOST_PI: f64 = core::f64::consts::PI - 1e-3;

    /// A random unit-rotation configuration.
    fn random_q(rng: &mut Rng) -> [f64; NQ] {
        let a = rng.quat();
        let t1 = rng.range(-ALMOST_PI, ALMOST_PI);
        let t2 = rng.range(-ALMOST_PI, ALMOST_PI);
        [
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            a[0],
            a[1],
            a[2],
            a[3],
            rng.range(-2.0, 2.0),
            libm::cos(t1),
            libm::sin(t1),
            rng.range(-2.0, 2.0),
            libm::cos(t2),
            libm::sin(t2),
        ]
    }

    /// A random Δ with rotation angle and continuous-joint step below π.
    fn random_dq(rng: &mut Rng, max_angle: f64) -> [f64; NV] {
        let axis = loop {
            let u = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
            let n = libm::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
            if n > 0.1 && n <= 1.0 {
                break [u[0] / n, u[1] / n, u[2] / n];
            }
        };
        let th = rng.range(0.0, max_angle);
        [
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            th * axis[0],
            th * axis[1],
            th * axis[2],
            rng.range(-2.0, 2.0),
            rng.range(-max_angle, max_angle),
            rng.range(-2.0, 2.0),
            rng.range(-max_angle, max_angle),
        ]
    }

    fn max_err<T: Real>(a: &[T], b: &[T]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| libm::fabs((*x - *y).to_f64().unwrap_or(f64::NAN)))
            .fold(0.0, f64::max)
    }

    #[test]
    fn difference_roundtrip_random_f64() {
        let mut rng = Rng::new(0x5eed);
        for _ in 0..2000 {
            let q0 = random_q(&mut rng);
            let d = random_dq(&mut rng, core::f64::consts::PI - 1e-5);
            let mut q = [0.0; NQ];
            integrate_chart(&LAYOUT, &q0, &d, &mut q).unwrap();
            assert!(q[6] >= 0.0, "qw ≥ 0: {q:?}");
            let mut d2 = [0.0; NV];
            difference(&LAYOUT, &q0, &q, &mut d2).unwrap();
            assert!(max_err(&d, &d2) < 1e-12, "{d:?}\n{d2:?}");
        }
    }

    #[test]
    fn difference_roundtrip_random_f32() {
        let mut rng = Rng::new(0xf32);
        for _ in 0..2000 {
            let q0 = random_q(&mut rng).map(|x| x as f32);
            let d = random_dq(&mut rng, 3.1).map(|x| x as f32);
            let mut q = [0.0f32; NQ];
            integrate_chart(&LAYOUT, &q0, &d, &mut q).unwrap();
            let mut d2 = [0.0f32; NV];
            difference(&LAYOUT, &q0, &q, &mut d2).unwrap();
            assert!(max_err(&d, &d2) < 1e-5, "{d:?}\n{d2:?}");
        }
    }

    #[test]
    fn difference_roundtrip_small_angles() {
        // Around and below the series threshold.
        let mut rng = Rng::new(7);
        for &th in &[0.0, 1e-12, 1e-8, 0.99e-4, 1.01e-4, 1e-3] {
            let q0 = random_q(&mut rng);
            let mut d = random_dq(&mut rng, 1.0);
            let n = libm::sqrt(d[3] * d[3] + d[4] * d[4] + d[5] * d[5]);
            for w in &mut d[3..6] {
                *w *= th / n;
            }
            let mut q = [0.0; NQ];
            integrate_chart(&LAYOUT, &q0, &d, &mut q).unwrap();
            let mut d2 = [0.0; NV];
            difference(&LAYOUT, &q0, &q, &mut d2).unwrap();
            assert!(max_err(&d, &d2) < 1e-12, "θ = {th}: {d:?}\n{d2:?}");
            // From the identity rotation, the rotation part is accurate
            // relative to θ (from another q₀ the error is absolute, ~1 ulp,
            // from composing with q₀ and back).
            let id = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
            let mut qf = [0.0; 7];
            integrate_chart(&[Coord::FreeFlyer], &id, &d[..6], &mut qf).unwrap();
            let mut df = [0.0; 6];
            difference(&[Coord::FreeFlyer], &id, &qf, &mut df).unwrap();
            for k in 3..6 {
                assert!(libm::fabs(d[k] - df[k]) <= 1e-15 * th, "θ = {th}: {d:?} {df:?}");
            }
        }
    }

    #[test]
    fn difference_identity_is_exactly_zero() {
        let mut rng = Rng::new(11);
        let q0 = random_q(&mut rng);
        let mut d = [1.0; NV];
        difference(&LAYOUT, &q0, &q0, &mut d).unwrap();
        for (k, x) in d.iter().enumerate() {
            assert!(libm::fabs(*x) < 1e-15, "component {k}: {x}");
        }
        let id = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let mut d6 = [1.0; 6];
        difference(&[Coord::FreeFlyer], &id, &id, &mut d6).unwrap();
        assert_eq!(d6, [0.0; 6]);
    }

    #[test]
    fn difference_log_near_zero() {
        for &th in &[0.0f64, 1e-300, 1e-20, 1e-9, 1e-5, 0.99e-4, 1e-4, 1.01e-4, 1e-3] {
            let q = [libm::sin(th / 2.0), 0.0, 0.0, libm::cos(th / 2.0)];
            let w = log_quat(q);
            assert!(libm::fabs(w[0] - th) <= 1e-15 * th, "θ = {th}: {w:?}");
            assert_eq!((w[1], w[2]), (0.0, 0.0));
            let qf = [libm::sinf(th as f32 / 2.0), 0.0, 0.0, libm::cosf(th as f32 / 2.0)];
            let wf = log_quat(qf);
            assert!(libm::fabsf(wf[0] - th as f32) <= 1e-6 * th as f32, "θ = {th}: {wf:?}");
        }
    }

    #[test]
    fn difference_log_near_pi() {
        let pi = core::f64::consts::PI;
        let ax = [0.48, -0.6, 0.64]; // unit
        for &eps in &[0.0, 1e-15, 1e-12, 1e-8, 1e-4, 1e-2] {
            let th = pi - eps;
            for sgn in [1.0, -1.0] {
                // q and −q (w < 0 for sgn = −1 unless eps = 0).
                let s = libm::sin(th / 2.0) * sgn;
                let q = [s * ax[0], s * ax[1], s * ax[2], libm::cos(th / 2.0) * sgn];
                let w = log_quat(q);
                let n = libm::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
                assert!(w.iter().all(|x| x.is_finite()));
                assert!(libm::fabs(n - th) < 1e-14, "eps {eps}: |ω| = {n}");
                assert!(n <= pi);
                // Same rotation: exp(log(q)) = ±q.
                let e = exp_quat(w);
                let dot: f64 = e.iter().zip(&q).map(|(a, b)| a * b).sum();
                assert!(libm::fabs(libm::fabs(dot) - 1.0) < 1e-14, "eps {eps}");
            }
        }
        // Exactly π about an axis, and w = −0.0.
        let w = log_quat([0.0, 1.0, 0.0, -0.0]);
        assert_eq!(w, [0.0, pi, 0.0]);
        let wf = log_quat([0.0f32, 0.0, -1.0, 0.0]);
        assert_eq!(wf, [0.0, 0.0, -core::f32::consts::PI]);
    }

    #[test]
    fn difference_log_is_scale_invariant_and_q_is_normalized() {
        let mut rng = Rng::new(3);
        let q0 = random_q(&mut rng);
        let q = random_q(&mut rng);
        let mut qs = q;
        for x in &mut qs[3..7] {
            *x *= 3.7;
        }
        let (mut d, mut ds) = ([0.0; NV], [0.0; NV]);
        difference(&LAYOUT, &q0, &q, &mut d).unwrap();
        difference(&LAYOUT, &q0, &qs, &mut ds).unwrap();
        assert!(max_err(&d, &ds) < 1e-14);
    }

    #[test]
    fn difference_degenerate_quaternion_is_an_error() {
        let q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let mut d = [0.0; 6];
        for q in [
            [0.0; 7],
            [0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 1e200, 0.0, 0.0, 1.0],
        ] {
            assert_eq!(
                difference(&[Coord::FreeFlyer], &q0, &q, &mut d),
                Err(TickError::DegenerateRotation)
            );
        }
        let mut out = [0.0; 7];
        assert_eq!(
            integrate_chart(&[Coord::FreeFlyer], &[0.0; 7], &[0.0; 6], &mut out),
            Err(TickError::DegenerateRotation)
        );
    }

    #[test]
    fn difference_matches_rotation_matrices() {
        // R(exp(ω)) = R₀ᵀ·R and Δp = R₀ᵀ(p − p₀), checked with matrices.
        let mut rng = Rng::new(99);
        for _ in 0..200 {
            let q0 = random_q(&mut rng);
            let q = random_q(&mut rng);
            let mut d = [0.0; NV];
            difference(&LAYOUT, &q0, &q, &mut d).unwrap();
            let r0 = quat_to_rot(q0[3], q0[4], q0[5], q0[6]);
            let r = quat_to_rot(q[3], q[4], q[5], q[6]);
            let [ex, ey, ez, ew] = exp_quat([d[3], d[4], d[5]]);
            let e = quat_to_rot(ex, ey, ez, ew);
            for i in 0..3 {
                for j in 0..3 {
                    let rtr: f64 = (0..3).map(|k| r0[k][i] * r[k][j]).sum();
                    assert!(libm::fabs(rtr - e[i][j]) < 1e-13);
                }
                let dp: f64 = (0..3).map(|k| r0[k][i] * (q[k] - q0[k])).sum();
                assert!(libm::fabs(dp - d[i]) < 1e-14);
            }
            let n = libm::sqrt(d[3] * d[3] + d[4] * d[4] + d[5] * d[5]);
            assert!(n <= core::f64::consts::PI);
        }
    }

    #[test]
    fn difference_unit2_wraps_across_pi() {
        let l = [Coord::Unit2];
        let (a0, a) = (3.1f64, -3.1f64);
        let mut d = [0.0];
        difference(
            &l,
            &[libm::cos(a0), libm::sin(a0)],
            &[libm::cos(a), libm::sin(a)],
            &mut d,
        )
        .unwrap();
        let expect = 2.0 * core::f64::consts::PI - 6.2;
        assert!(libm::fabs(d[0] - expect) < 1e-14, "{d:?}");
        difference(
            &l,
            &[libm::cos(a), libm::sin(a)],
            &[libm::cos(a0), libm::sin(a0)],
            &mut d,
        )
        .unwrap();
        assert!(libm::fabs(d[0] + expect) < 1e-14, "{d:?}");
        // Integrate across ±π and come back.
        let mut q = [0.0; 2];
        integrate_chart(&l, &[libm::cos(a0), libm::sin(a0)], &[0.2], &mut q).unwrap();
        assert!(libm::fabs(libm::atan2(q[1], q[0]) - (a0 + 0.2 - 2.0 * core::f64::consts::PI)) < 1e-14);
        // f32 too.
        let mut df = [0.0f32];
        difference(
            &l,
            &[libm::cosf(3.1), libm::sinf(3.1)],
            &[libm::cosf(-3.1), libm::sinf(-3.1)],
            &mut df,
        )
        .unwrap();
        assert!(libm::fabsf(df[0] - expect as f32) < 1e-5, "{df:?}");
        // Non-unit and zero pairs stay finite.
        difference(&l, &[1.0, 0.0], &[0.0, 5.0], &mut d).unwrap();
        assert!(libm::fabs(d[0] - core::f64::consts::FRAC_PI_2) < 1e-15);
        difference(&l, &[1.0, 0.0], &[0.0, 0.0], &mut d).unwrap();
        assert_eq!(d[0], 0.0);
    }

    #[test]
    fn difference_scalar_is_subtraction() {
        let mut d = [0.0f32; 2];
        difference(&[Coord::Scalar, Coord::Scalar], &[1.5f32, -2.0], &[0.25, 3.0], &mut d).unwrap();
        assert_eq!(d, [0.25 - 1.5, 3.0 - -2.0]);
    }

    #[test]
    fn difference_length_mismatch_is_an_error() {
        let q0 = [0.0; NQ];
        let mut d = [0.0; NV];
        assert_eq!(
            difference(&LAYOUT, &q0[..NQ - 1], &q0, &mut d),
            Err(TickError::Length {
                what: "q0",
                expected: NQ,
                got: NQ - 1
            })
        );
        assert_eq!(
            difference(&LAYOUT, &q0, &[0.0; NQ + 1], &mut d),
            Err(TickError::Length {
                what: "q",
                expected: NQ,
                got: NQ + 1
            })
        );
        assert_eq!(
            difference(&LAYOUT, &q0, &q0, &mut d[..3]),
            Err(TickError::Length {
                what: "out_dq",
                expected: NV,
                got: 3
            })
        );
        let mut q = [0.0; NQ];
        assert_eq!(
            integrate_chart(&LAYOUT, &q0, &[0.0; NV - 1], &mut q),
            Err(TickError::Length {
                what: "dq",
                expected: NV,
                got: NV - 1
            })
        );
        assert_eq!(
            integrate_chart(&LAYOUT, &q0, &[0.0; NV], &mut q[..2]),
            Err(TickError::Length {
                what: "out_q",
                expected: NQ,
                got: 2
            })
        );
        // Empty layout: empty vectors.
        assert_eq!(difference::<f64>(&[], &[], &[], &mut []), Ok(()));
    }
}
