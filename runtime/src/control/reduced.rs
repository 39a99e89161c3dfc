//! The reduced-model tick (Yamane 2012; the lecture's "automatic model
//! reduction"), in factored form so a board pays for k modes, not for the
//! full state:
//!
//! ```text
//! Δθ = q ⊖ q₀                       (the one chart, `difference`)
//! z  = [Ūᵀ·Δθ; Ūᵀ·v]                (2k: state mapping)
//! u  = K̂·z                          (k: the reduced LQR)
//! τ  = τ₀ − (T·u + N·(k_p·Δθ_j + k_d·v_j))
//! ```
//!
//! `T` (NU × k) is the minimum-norm torque map of the redundant input
//! mapping `Ūᵀ·Sᵀ·Δτ = u`, `N` (NU × NU) its null-space projector and
//! `(k_p, k_d)` an optional joint-space term toward the nominal pose that
//! `N` keeps from disturbing `u` (empty `null`: no term). Then saturation and
//! the safe-torque-off policy of [`super::step`]. Sums run left to right in
//! the order written; the engine side calls this same function.

use super::difference::difference;
use super::law::saturate;
use super::real::{all_finite, Real};
use super::{check_len, dims, Coord, Status, TickError};

/// One reduced controller's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReducedGains<'a, T> {
    /// Number of reduced coordinates k.
    pub k: usize,
    /// The nominal configuration (NQ).
    pub q0: &'a [T],
    /// The feed-forward torques (NU).
    pub tau0: &'a [T],
    /// Ūᵀ, row-major k × NV.
    pub u_bar_t: &'a [T],
    /// K̂, row-major k × 2k, on z = [Ūᵀ·Δθ; Ūᵀ·v].
    pub k_hat: &'a [T],
    /// T, row-major NU × k.
    pub t_map: &'a [T],
    /// N, row-major NU × NU, or empty for no joint term.
    pub null: &'a [T],
    /// Joint-term stiffness k_p.
    pub kp: T,
    /// Joint-term damping k_d.
    pub kd: T,
    /// Layout of q and v.
    pub layout: &'a [Coord],
    /// Saturation (NU); ≤ 0 or non-finite: unlimited.
    pub effort_limit: &'a [T],
}

fn dot<T: Real>(row: &[T], x: &[T]) -> T {
    let mut acc = T::zero();
    for (a, b) in row.iter().zip(x) {
        acc = acc + *a * *b;
    }
    acc
}

impl<T: Real> ReducedGains<'_, T> {
    /// Checks every length against the layout (NQ, NV) and NU = `tau0.len()`.
    pub fn check(&self) -> Result<(usize, usize, usize), TickError> {
        let (nq, nv) = dims(self.layout)?;
        let nu = self.tau0.len();
        let k = self.k;
        let mul = |a: usize, b: usize| a.checked_mul(b).ok_or(TickError::Overflow);
        check_len("q0", nq, self.q0.len())?;
        check_len("u_bar_t", mul(k, nv)?, self.u_bar_t.len())?;
        check_len("k_hat", mul(k, mul(2, k)?)?, self.k_hat.len())?;
        check_len("t_map", mul(nu, k)?, self.t_map.len())?;
        if !self.null.is_empty() {
            check_len("null", mul(nu, nu)?, self.null.len())?;
        }
        check_len("effort_limit", nu, self.effort_limit.len())?;
        if nv < nu {
            return Err(TickError::Length {
                what: "NU",
                expected: nv,
                got: nu,
            });
        }
        Ok((nq, nv, nu))
    }

    /// One tick on slices: `scratch` holds Δθ (NV), `z` (2k), `u` (k).
    /// Statuses and errors as [`super::step`]: non-finite input or output
    /// gives all-zero torques and `SafeTorqueOff…`; an `Err` zeroes them too.
    pub fn step(
        &self,
        q: &[T],
        v: &[T],
        scratch: &mut [T],
        z: &mut [T],
        u: &mut [T],
        tau: &mut [T],
    ) -> Result<Status, TickError> {
        let r = self.step_unguarded(q, v, scratch, z, u, tau);
        if !matches!(r, Ok(Status::Ok | Status::Saturated)) {
            for t in tau.iter_mut() {
                *t = T::zero();
            }
        }
        r
    }

    fn step_unguarded(
        &self,
        q: &[T],
        v: &[T],
        scratch: &mut [T],
        z: &mut [T],
        u: &mut [T],
        tau: &mut [T],
    ) -> Result<Status, TickError> {
        let (nq, nv, nu) = self.check()?;
        let k = self.k;
        check_len("q", nq, q.len())?;
        check_len("v", nv, v.len())?;
        check_len("scratch", nv, scratch.len())?;
        check_len("z", k.checked_mul(2).ok_or(TickError::Overflow)?, z.len())?;
        check_len("u", k, u.len())?;
        check_len("tau", nu, tau.len())?;
        if !(all_finite(q) && all_finite(v)) {
            return Ok(Status::SafeTorqueOffInput);
        }
        match difference(self.layout, self.q0, q, scratch) {
            Ok(()) => {}
            Err(TickError::DegenerateRotation) => return Ok(Status::SafeTorqueOffInput),
            Err(e) => return Err(e),
        }
        let (zp, zv) = z.split_at_mut(k);
        if nv > 0 {
            for ((zpi, zvi), row) in zp.iter_mut().zip(zv.iter_mut()).zip(self.u_bar_t.chunks_exact(nv)) {
                *zpi = dot(row, scratch);
                *zvi = dot(row, v);
            }
        }
        if k > 0 {
            for (ui, row) in u.iter_mut().zip(self.k_hat.chunks_exact(2 * k)) {
                *ui = dot(row, z);
            }
        }
        // The joint coordinates are the last NU of Δθ and v (after the base).
        let base = nv - nu;
        let (dj, vj) = (scratch.get(base..).unwrap_or(&[]), v.get(base..).unwrap_or(&[]));
        for (r, (t, t0)) in tau.iter_mut().zip(self.tau0).enumerate() {
            let row = self.t_map.get(r * k..r * k + k).unwrap_or(&[]);
            let mut acc = dot(row, u);
            if !self.null.is_empty() {
                let nrow = self.null.get(r * nu..r * nu + nu).unwrap_or(&[]);
                let mut p = T::zero();
                for ((n, d), w) in nrow.iter().zip(dj).zip(vj) {
                    p = p + *n * (self.kp * *d + self.kd * *w);
                }
                acc = acc + p;
            }
            *t = *t0 - acc;
        }
        if !all_finite(tau) {
            return Ok(Status::SafeTorqueOffOutput);
        }
        Ok(if saturate(tau, self.effort_limit) {
            Status::Saturated
        } else {
            Status::Ok
        })
    }

    /// [`Self::step`] on fixed-size arrays, scratch on the stack (K is k).
    pub fn step_fixed<const NQ: usize, const NV: usize, const NU: usize, const K: usize>(
        &self,
        q: &[T; NQ],
        v: &[T; NV],
        tau: &mut [T; NU],
    ) -> Result<Status, TickError> {
        let mut scratch = [T::zero(); NV];
        // z = [zp; zv] as one contiguous 2K buffer (a `[T; 2 * K]` would
        // need generic_const_exprs).
        let mut z = [[T::zero(); K]; 2];
        let mut u = [T::zero(); K];
        self.step(q, v, &mut scratch, z.as_flattened_mut(), &mut u, tau)
    }

    /// Multiplications + additions of one tick past the chart: 2k·NV
    /// (state map) + 2k·k (K̂) + NU·k (T) + NU (τ₀ −) and, with the joint
    /// term, 3·NU·NU + NU; each product-sum counted as 2.
    pub fn ops_per_tick(&self) -> usize {
        let (nv, nu, k) = (self.u_bar_t.len() / self.k.max(1), self.tau0.len(), self.k);
        let base = 2 * (2 * k * nv) + 2 * (2 * k * k) + 2 * (nu * k) + nu;
        if self.null.is_empty() {
            base
        } else {
            base + 4 * nu * nu + nu
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy: layout [Scalar, Scalar] (NQ = NV = 2), NU = 1 (the last
    /// coordinate is actuated), k = 1.
    fn gains<'a>(null: &'a [f64]) -> ReducedGains<'a, f64> {
        ReducedGains {
            k: 1,
            q0: &[0.0, 0.5],
            tau0: &[2.0],
            u_bar_t: &[0.6, 0.8],
            k_hat: &[3.0, 0.5],
            t_map: &[1.5],
            null,
            kp: 10.0,
            kd: 1.0,
            layout: &[Coord::Scalar, Coord::Scalar],
            effort_limit: &[0.0],
        }
    }

    #[test]
    fn reduced_tick_is_the_factored_law() {
        let g = gains(&[]);
        let (q, v) = ([0.1, 0.7], [0.2, -0.3]);
        let mut tau = [0.0];
        assert_eq!(g.step_fixed::<2, 2, 1, 1>(&q, &v, &mut tau), Ok(Status::Ok));
        let d = [0.1 - 0.0, 0.7 - 0.5];
        let z = [0.6 * d[0] + 0.8 * d[1], 0.6 * v[0] + 0.8 * v[1]];
        let u = 3.0 * z[0] + 0.5 * z[1];
        assert_eq!(tau[0].to_bits(), (2.0 - 1.5 * u).to_bits());
        // With the joint term (NU = 1: the last coordinate).
        let g = gains(&[0.25]);
        assert_eq!(g.step_fixed::<2, 2, 1, 1>(&q, &v, &mut tau), Ok(Status::Ok));
        let p = 0.25 * (10.0 * d[1] + 1.0 * v[1]);
        assert_eq!(tau[0].to_bits(), (2.0 - (1.5 * u + p)).to_bits());
        assert_eq!(g.ops_per_tick(), 2 * 4 + 2 * 2 + 2 + 1 + 4 + 1);
    }

    #[test]
    fn reduced_tick_safety() {
        let g = gains(&[]);
        let mut tau = [5.0];
        assert_eq!(
            g.step_fixed::<2, 2, 1, 1>(&[f64::NAN, 0.0], &[0.0, 0.0], &mut tau),
            Ok(Status::SafeTorqueOffInput)
        );
        assert_eq!(tau, [0.0]);
        let big = ReducedGains {
            tau0: &[f64::MAX],
            k_hat: &[-1e308, 0.0],
            ..g
        };
        assert_eq!(
            big.step_fixed::<2, 2, 1, 1>(&[1e10, 0.0], &[0.0, 0.0], &mut tau),
            Ok(Status::SafeTorqueOffOutput)
        );
        assert_eq!(tau, [0.0]);
        let lim = ReducedGains {
            effort_limit: &[0.1],
            ..g
        };
        assert_eq!(
            lim.step_fixed::<2, 2, 1, 1>(&[0.0, 0.5], &[0.0, 0.0], &mut tau),
            Ok(Status::Saturated)
        );
        assert_eq!(tau, [0.1]);
        let bad = ReducedGains { u_bar_t: &[1.0], ..g };
        assert!(bad
            .step_fixed::<2, 2, 1, 1>(&[0.0, 0.5], &[0.0, 0.0], &mut tau)
            .is_err());
        assert_eq!(tau, [0.0]);
        let mut wrong = [0.0; 2];
        assert!(g
            .step_fixed::<2, 2, 2, 1>(&[0.0, 0.5], &[0.0, 0.0], &mut wrong)
            .is_err());
    }

    #[test]
    fn reduced_tick_f32() {
        let g = ReducedGains::<f32> {
            k: 1,
            q0: &[0.0, 0.5],
            tau0: &[2.0],
            u_bar_t: &[0.6, 0.8],
            k_hat: &[3.0, 0.5],
            t_map: &[1.5],
            null: &[],
            kp: 0.0,
            kd: 0.0,
            layout: &[Coord::Scalar, Coord::Scalar],
            effort_limit: &[0.0],
        };
        let mut tau = [0.0f32];
        assert_eq!(
            g.step_fixed::<2, 2, 1, 1>(&[0.1, 0.7], &[0.2, -0.3], &mut tau),
            Ok(Status::Ok)
        );
        assert!((tau[0] - 1.1).abs() < 1e-6, "{}", tau[0]);
    }
}
