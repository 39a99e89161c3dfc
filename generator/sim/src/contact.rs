//! Compliant ground contact at the sole corners: a unilateral
//! spring-damper along the ground normal and regularized Coulomb friction
//! with a tangential spring-damper anchor (stick/slip).
//!
//! The ground is the plane z = 0 with normal +z. For a corner at world
//! position p with world velocity ṗ and penetration δ = −p_z:
//!
//! - **normal:** f_n = max(0, k·δ − d·ṗ_z) when δ > 0, else 0 (no
//!   adhesion: the damper never pulls);
//! - **tangential:** at touch-down the corner's ground point is stored as
//!   an anchor a; while in contact f_t = −k_t·(p_xy − a) − d_t·ṗ_xy. If
//!   ‖f_t‖ > μ·f_n the corner slips: f_t is scaled onto the friction cone
//!   and the anchor is moved to where the spring alone would give that
//!   force, so sticking resumes without a jump. On lift-off the anchor is
//!   forgotten.
//!
//! [`ContactParams::default`] is what the benchmark uses (see its doc); the
//! test `contact_converges_in_the_time_step` compares runs at dt and dt/2.

/// Contact parameters, per corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Normal stiffness k (N/m).
    pub k: f64,
    /// Normal damping d (N·s/m).
    pub d: f64,
    /// Tangential (anchor) stiffness k_t (N/m).
    pub kt: f64,
    /// Tangential damping d_t (N·s/m).
    pub dt: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
}

impl Default for ContactParams {
    /// k = k_t = 10⁶ N/m and d = d_t = 5·10³ N·s/m per corner, μ = 0.8.
    ///
    /// With 8 corners sharing a 70 kg robot (8.75 kg each) the vertical
    /// mode is ω = √(k/m) ≈ 338 rad/s (54 Hz) with ζ = d/(2√(k·m)) ≈ 0.85,
    /// and the static sink is m·g/k ≈ 0.09 mm. The damper is stiff
    /// compared with the light foot, so the simulator treats the contact
    /// linearly-implicitly (see [`super::integrator`]). Softer ground
    /// (k = 2·10⁵ or 5·10⁴ N/m) destabilizes the whole-body LQR, which was
    /// designed for rigid contacts: the robot starts rocking on its soles
    /// within 50 ms of standing.
    fn default() -> Self {
        ContactParams {
            k: 1.0e6,
            d: 5.0e3,
            kt: 1.0e6,
            dt: 5.0e3,
            mu: 0.8,
        }
    }
}

/// The tangential state of one corner.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CornerState {
    /// The stick anchor on the ground (world x, y), while in contact.
    pub anchor: Option<[f64; 2]>,
}

/// The force on one corner and how it depends on the corner's motion, for
/// the linearly-implicit step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CornerForce {
    /// World force on the robot at the corner (N).
    pub f: [f64; 3],
    /// −∂f/∂ṗ, diagonal (x, y, z) (N·s/m): 0 on directions that are off
    /// (no contact, normal force clamped, slipping).
    pub damping: [f64; 3],
    /// −∂f/∂p, diagonal (N/m), as `damping`.
    pub stiffness: [f64; 3],
    /// True when the corner slips on the friction cone.
    pub slipping: bool,
}

/// The contact force at a corner at world position `p` and velocity `pd`,
/// updating its anchor.
pub fn corner_force(c: &ContactParams, p: &[f64; 3], pd: &[f64; 3], st: &mut CornerState) -> CornerForce {
    let depth = -p[2];
    if depth <= 0.0 {
        st.anchor = None;
        return CornerForce::default();
    }
    let fn_raw = c.k * depth - c.d * pd[2];
    let mut out = CornerForce::default();
    if fn_raw <= 0.0 {
        // In the ground but separating faster than the spring pushes: no pull.
        st.anchor = Some([p[0], p[1]]);
        return out;
    }
    out.f[2] = fn_raw;
    out.damping[2] = c.d;
    out.stiffness[2] = c.k;
    let a = *st.anchor.get_or_insert([p[0], p[1]]);
    let mut ft = [
        -c.kt * (p[0] - a[0]) - c.dt * pd[0],
        -c.kt * (p[1] - a[1]) - c.dt * pd[1],
    ];
    let norm = (ft[0] * ft[0] + ft[1] * ft[1]).sqrt();
    let cap = c.mu * fn_raw;
    if norm > cap {
        let s = cap / norm;
        ft = [ft[0] * s, ft[1] * s];
        // The anchor the spring alone would need for this force.
        if c.kt > 0.0 {
            st.anchor = Some([p[0] + ft[0] / c.kt, p[1] + ft[1] / c.kt]);
        }
        out.slipping = true;
    } else {
        out.damping[0] = c.dt;
        out.damping[1] = c.dt;
        out.stiffness[0] = c.kt;
        out.stiffness[1] = c.kt;
    }
    out.f[0] = ft[0];
    out.f[1] = ft[1];
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_is_unilateral_and_inside_the_friction_cone() {
        let c = ContactParams::default();
        let mut st = CornerState::default();
        // Above the ground: nothing, anchor forgotten.
        let f = corner_force(&c, &[0.0, 0.0, 1e-3], &[0.0; 3], &mut st);
        assert_eq!(f.f, [0.0; 3]);
        assert!(st.anchor.is_none());
        // 1 mm deep, at rest: k·δ up, anchor set here.
        let f = corner_force(&c, &[0.1, 0.2, -1e-3], &[0.0; 3], &mut st);
        assert!((f.f[2] - c.k * 1e-3).abs() < 1e-9);
        assert_eq!(st.anchor, Some([0.1, 0.2]));
        // Separating fast: no pull.
        let f = corner_force(&c, &[0.1, 0.2, -1e-4], &[0.0, 0.0, 1.0], &mut st);
        assert_eq!(f.f, [0.0; 3]);
        // Dragged far: on the cone, slipping, anchor follows.
        let mut st = CornerState {
            anchor: Some([0.0, 0.0]),
        };
        let f = corner_force(&c, &[0.05, 0.0, -1e-3], &[0.0; 3], &mut st);
        assert!(f.slipping);
        let ft = (f.f[0] * f.f[0] + f.f[1] * f.f[1]).sqrt();
        assert!((ft - c.mu * f.f[2]).abs() < 1e-9 && f.f[0] < 0.0);
        let a = st.anchor.unwrap();
        assert!((c.kt * (0.05 - a[0]) - c.mu * f.f[2]).abs() < 1e-6);
        // Small drag: sticks, spring force.
        let mut st = CornerState {
            anchor: Some([0.0, 0.0]),
        };
        let f = corner_force(&c, &[1e-4, 0.0, -1e-3], &[0.0; 3], &mut st);
        assert!(!f.slipping && (f.f[0] + c.kt * 1e-4).abs() < 1e-9);
    }

    /// The CoM trajectory of a settle and a 150 N push-back under the full
    /// LQR, sampled every millisecond, at dt = 0.5, 0.25, 0.125 ms: the
    /// differences shrink with dt (first order) and are sub-millimetre.
    #[test]
    fn contact_converges_in_the_time_step() {
        use crate::scenario::{scenario, tests::bench};
        let s = scenario("push-back-150").unwrap();
        let traces: Vec<Vec<(f64, f64)>> = [5e-4, 2.5e-4, 1.25e-4]
            .iter()
            .map(|&dt| bench("lqr", dt).run(s, s.force).unwrap().com_trace)
            .collect();
        let diff = |a: &[(f64, f64)], b: &[(f64, f64)]| {
            let n = a.len().min(b.len());
            assert!(n > 3000, "{n} samples");
            (0..n)
                .map(|i| {
                    assert!((a[i].0 - b[i].0).abs() < 1e-9);
                    (a[i].1 - b[i].1).abs()
                })
                .fold(0.0f64, f64::max)
        };
        let e1 = diff(&traces[0], &traces[1]);
        let e2 = diff(&traces[1], &traces[2]);
        let peak = traces[2].iter().map(|x| x.1).fold(0.0f64, f64::max);
        println!(
            "CoM error peak {:.2} mm; |dt − dt/2| {:.4} mm, |dt/2 − dt/4| {:.4} mm",
            peak * 1e3,
            e1 * 1e3,
            e2 * 1e3
        );
        assert!(e1 < 0.05 * peak, "e1 {e1:e} vs peak {peak:e}");
        assert!(e2 < 0.75 * e1, "not converging: {e1:e} → {e2:e}");
    }
}
