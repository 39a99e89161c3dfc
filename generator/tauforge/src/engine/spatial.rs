//! Small fixed-size spatial algebra with an operation order we fix.
//!
//! Every function spells out its arithmetic (`a0*b0 + a1*b1 + a2*b2`,
//! summed left to right). No BLAS, no SIMD reductions, no `mul_add`: the
//! symbolic tracer records exactly these operations, and the emitted code
//! must reproduce them bit for bit.
//!
//! Conventions are Pinocchio's: spatial vectors are `[linear; angular]`, a
//! transform [`Se3`] maps child coordinates to parent coordinates
//! (`x_parent = rot · x_child + trans`), `act` moves a quantity from the
//! child frame to the parent frame and `act_inv` the other way.

use crate::model::{BodyInertia, Pose};
use tauforge_runtime::Scalar;

/// A 3-vector.
pub type V3<T> = [T; 3];
/// A row-major 3×3 matrix.
pub type M3<T> = [[T; 3]; 3];

/// `a · b`, summed left to right.
#[inline(always)]
pub fn dot<T: Scalar>(a: &V3<T>, b: &V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
#[inline(always)]
pub fn cross<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a + b`.
#[inline(always)]
pub fn add3<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
#[inline(always)]
pub fn sub3<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s · a`.
#[inline(always)]
pub fn scale3<T: Scalar>(s: T, a: &V3<T>) -> V3<T> {
    [s * a[0], s * a[1], s * a[2]]
}

/// `−a`.
#[inline(always)]
pub fn neg3<T: Scalar>(a: &V3<T>) -> V3<T> {
    [-a[0], -a[1], -a[2]]
}

/// `R · x`.
#[inline(always)]
pub fn mul_mv<T: Scalar>(r: &M3<T>, x: &V3<T>) -> V3<T> {
    [dot(&r[0], x), dot(&r[1], x), dot(&r[2], x)]
}

/// `Rᵀ · x`.
#[inline(always)]
pub fn mul_mtv<T: Scalar>(r: &M3<T>, x: &V3<T>) -> V3<T> {
    [
        r[0][0] * x[0] + r[1][0] * x[1] + r[2][0] * x[2],
        r[0][1] * x[0] + r[1][1] * x[1] + r[2][1] * x[2],
        r[0][2] * x[0] + r[1][2] * x[1] + r[2][2] * x[2],
    ]
}

/// `A · B`.
#[inline(always)]
pub fn mul_mm<T: Scalar>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let mut out = [[T::zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}

/// `Aᵀ · B`.
#[inline(always)]
pub fn mul_mtm<T: Scalar>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let mut out = [[T::zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
    out
}

/// `Aᵀ`.
#[inline(always)]
pub fn transpose<T: Scalar>(a: &M3<T>) -> M3<T> {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}

/// A spatial motion vector (twist or acceleration), `[linear; angular]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<T> {
    /// Linear part (velocity of the point at the frame origin).
    pub lin: V3<T>,
    /// Angular part.
    pub ang: V3<T>,
}

/// A spatial force vector (wrench), `[force; moment about the frame origin]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force<T> {
    /// Linear part (force).
    pub lin: V3<T>,
    /// Angular part (moment about the frame origin).
    pub ang: V3<T>,
}

impl<T: Scalar> Motion<T> {
    /// The zero motion.
    #[inline(always)]
    pub fn zero() -> Self {
        Motion {
            lin: [T::zero(); 3],
            ang: [T::zero(); 3],
        }
    }
    /// `self + o`.
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Motion {
            lin: add3(&self.lin, &o.lin),
            ang: add3(&self.ang, &o.ang),
        }
    }
    /// `self × m`, the motion cross product (Featherstone's `×`).
    #[inline(always)]
    pub fn cross_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            lin: add3(&cross(&self.ang, &m.lin), &cross(&self.lin, &m.ang)),
            ang: cross(&self.ang, &m.ang),
        }
    }
    /// `self ×* f`, the dual cross product acting on forces.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            lin: cross(&self.ang, &f.lin),
            ang: add3(&cross(&self.ang, &f.ang), &cross(&self.lin, &f.lin)),
        }
    }
    /// The six components `[lin; ang]`.
    pub fn to_array(&self) -> [T; 6] {
        [
            self.lin[0],
            self.lin[1],
            self.lin[2],
            self.ang[0],
            self.ang[1],
            self.ang[2],
        ]
    }
}

impl<T: Scalar> Force<T> {
    /// The zero force.
    #[inline(always)]
    pub fn zero() -> Self {
        Force {
            lin: [T::zero(); 3],
            ang: [T::zero(); 3],
        }
    }
    /// `self + o`.
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Force {
            lin: add3(&self.lin, &o.lin),
            ang: add3(&self.ang, &o.ang),
        }
    }
    /// `self − o`.
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        Force {
            lin: sub3(&self.lin, &o.lin),
            ang: sub3(&self.ang, &o.ang),
        }
    }
    /// `mᵀ · self`, the power of a force along a motion.
    #[inline(always)]
    pub fn dot_motion(&self, m: &Motion<T>) -> T {
        dot(&self.lin, &m.lin) + dot(&self.ang, &m.ang)
    }
    /// The six components `[lin; ang]`.
    pub fn to_array(&self) -> [T; 6] {
        [
            self.lin[0],
            self.lin[1],
            self.lin[2],
            self.ang[0],
            self.ang[1],
            self.ang[2],
        ]
    }
}

/// A rigid transform, child → parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3<T> {
    /// Rotation (child axes in the parent).
    pub rot: M3<T>,
    /// Child origin in the parent.
    pub trans: V3<T>,
}

impl<T: Scalar> Se3<T> {
    /// The identity.
    pub fn identity() -> Self {
        let (o, z) = (T::one(), T::zero());
        Se3 {
            rot: [[o, z, z], [z, o, z], [z, z, o]],
            trans: [z; 3],
        }
    }
    /// Casts an `f64` pose: part of the single documented cast point.
    pub fn from_pose(p: &Pose) -> Self {
        let c = |x: f64| T::from_f64(x);
        Se3 {
            rot: [
                [c(p.rot[0][0]), c(p.rot[0][1]), c(p.rot[0][2])],
                [c(p.rot[1][0]), c(p.rot[1][1]), c(p.rot[1][2])],
                [c(p.rot[2][0]), c(p.rot[2][1]), c(p.rot[2][2])],
            ],
            trans: [c(p.trans[0]), c(p.trans[1]), c(p.trans[2])],
        }
    }
    /// `self * o`: (R1 R2, R1 p2 + p1).
    #[inline(always)]
    pub fn compose(&self, o: &Se3<T>) -> Se3<T> {
        Se3 {
            rot: mul_mm(&self.rot, &o.rot),
            trans: add3(&mul_mv(&self.rot, &o.trans), &self.trans),
        }
    }
    /// `self⁻¹ * o`: (R1ᵀ R2, R1ᵀ (p2 − p1)).
    #[inline(always)]
    pub fn inv_compose(&self, o: &Se3<T>) -> Se3<T> {
        Se3 {
            rot: mul_mtm(&self.rot, &o.rot),
            trans: mul_mtv(&self.rot, &sub3(&o.trans, &self.trans)),
        }
    }
    /// A point in the child frame, expressed in the parent frame.
    #[inline(always)]
    pub fn act_point(&self, x: &V3<T>) -> V3<T> {
        add3(&mul_mv(&self.rot, x), &self.trans)
    }
    /// Motion from child to parent coordinates: ω' = Rω, v' = Rv + p × ω'.
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion<T>) -> Motion<T> {
        let ang = mul_mv(&self.rot, &m.ang);
        let lin = add3(&mul_mv(&self.rot, &m.lin), &cross(&self.trans, &ang));
        Motion { lin, ang }
    }
    /// Motion from parent to child coordinates: ω = Rᵀω', v = Rᵀ(v' − p × ω').
    #[inline(always)]
    pub fn act_inv_motion(&self, m: &Motion<T>) -> Motion<T> {
        let ang = mul_mtv(&self.rot, &m.ang);
        let lin = mul_mtv(&self.rot, &sub3(&m.lin, &cross(&self.trans, &m.ang)));
        Motion { lin, ang }
    }
    /// Force from child to parent coordinates: f' = Rf, n' = Rn + p × f'.
    #[inline(always)]
    pub fn act_force(&self, f: &Force<T>) -> Force<T> {
        let lin = mul_mv(&self.rot, &f.lin);
        let ang = add3(&mul_mv(&self.rot, &f.ang), &cross(&self.trans, &lin));
        Force { lin, ang }
    }
    /// Force from parent to child coordinates: f = Rᵀf', n = Rᵀ(n' − p × f').
    #[inline(always)]
    pub fn act_inv_force(&self, f: &Force<T>) -> Force<T> {
        let lin = mul_mtv(&self.rot, &f.lin);
        let ang = mul_mtv(&self.rot, &sub3(&f.ang, &cross(&self.trans, &f.lin)));
        Force { lin, ang }
    }
}

/// Symmetric 3×3 matrix stored as `[xx, xy, xz, yy, yz, zz]`.
pub type Sym3<T> = [T; 6];

/// `S · x` for a symmetric `S`.
#[inline(always)]
pub fn sym_mul<T: Scalar>(s: &Sym3<T>, x: &V3<T>) -> V3<T> {
    [
        s[0] * x[0] + s[1] * x[1] + s[2] * x[2],
        s[1] * x[0] + s[3] * x[1] + s[4] * x[2],
        s[2] * x[0] + s[4] * x[1] + s[5] * x[2],
    ]
}

/// A spatial inertia about the frame origin: (m, h = m·c, I_o).
///
/// This parametrisation (rather than m, c, I_c) makes the sum of two
/// inertias a plain addition, with no division by a total mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia<T> {
    /// Mass.
    pub m: T,
    /// First mass moment m·c.
    pub h: V3<T>,
    /// Rotational inertia about the frame origin.
    pub io: Sym3<T>,
}

impl<T: Scalar> Inertia<T> {
    /// Casts an `f64` body inertia: part of the single documented cast point.
    pub fn from_body(b: &BodyInertia) -> Self {
        let c = |x: f64| T::from_f64(x);
        let i = &b.inertia_o;
        Inertia {
            m: c(b.mass),
            h: [c(b.h[0]), c(b.h[1]), c(b.h[2])],
            io: [c(i[0][0]), c(i[0][1]), c(i[0][2]), c(i[1][1]), c(i[1][2]), c(i[2][2])],
        }
    }
    /// The zero inertia.
    pub fn zero() -> Self {
        Inertia {
            m: T::zero(),
            h: [T::zero(); 3],
            io: [T::zero(); 6],
        }
    }
    /// `I · v`: f = m·v_lin − h × ω, n = I_o·ω + h × v_lin.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion<T>) -> Force<T> {
        let lin = sub3(&scale3(self.m, &v.lin), &cross(&self.h, &v.ang));
        let ang = add3(&sym_mul(&self.io, &v.ang), &cross(&self.h, &v.lin));
        Force { lin, ang }
    }
    /// `self + o`.
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        let mut io = self.io;
        for (k, x) in io.iter_mut().enumerate() {
            *x = *x + o.io[k];
        }
        Inertia {
            m: self.m + o.m,
            h: add3(&self.h, &o.h),
            io,
        }
    }
    /// The inertia expressed in the parent frame of `x` (child → parent):
    /// m' = m, h' = R h + m p,
    /// I' = R I Rᵀ − (p aᵀ + a pᵀ) − m p pᵀ + (2 a·p + m p·p) 1, with a = R h.
    /// (From I_o = I_c − m[c]×², expanding [Rc + p]×².)
    #[inline(always)]
    pub fn act(&self, x: &Se3<T>) -> Inertia<T> {
        let r = &x.rot;
        let p = &x.trans;
        let a = mul_mv(r, &self.h);
        let mp = scale3(self.m, p);
        let h = add3(&a, &mp);
        // R I Rᵀ, via (R I) then · Rᵀ, symmetric entries only.
        let ri = [
            sym_mul(&self.io, &r[0]),
            sym_mul(&self.io, &r[1]),
            sym_mul(&self.io, &r[2]),
        ];
        // ri[i] = I · R_iᵀ-row, so (R I Rᵀ)_ij = R_i · (I R_j) = dot(r[i], ri[j]).
        let rir = |i: usize, j: usize| dot(&r[i], &ri[j]);
        let ap = dot(&a, p);
        let d = (ap + ap) + dot(&mp, p);
        let off = |i: usize, j: usize| (p[i] * a[j] + a[i] * p[j]) + mp[i] * p[j];
        let io = [
            rir(0, 0) - off(0, 0) + d,
            rir(0, 1) - off(0, 1),
            rir(0, 2) - off(0, 2),
            rir(1, 1) - off(1, 1) + d,
            rir(1, 2) - off(1, 2),
            rir(2, 2) - off(2, 2) + d,
        ];
        Inertia { m: self.m, h, io }
    }
}

/// A body inertia in centre-of-mass form, (m, c, I_c), for the RNEA body
/// force: the same inertia as [`Inertia`], parametrised so that
/// `I·a + v ×* (I·v)` costs fewer operations (Newton–Euler about the CoM).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComInertia<T> {
    /// Mass.
    pub m: T,
    /// Centre of mass in the body frame (zero for a massless body).
    pub c: V3<T>,
    /// First mass moment m·c (as in [`Inertia`]).
    pub h: V3<T>,
    /// Rotational inertia about the centre of mass, body axes (I_o for a
    /// massless body, whose h is zero).
    pub ic: Sym3<T>,
}

impl<T: Scalar> ComInertia<T> {
    /// Casts an `f64` body inertia (c and I_c computed in `f64` first):
    /// part of the single documented cast point.
    pub fn from_body(b: &BodyInertia) -> Self {
        let cst = |x: f64| T::from_f64(x);
        let c = b.com().unwrap_or([0.0; 3]);
        let i = b.inertia_com();
        ComInertia {
            m: cst(b.mass),
            c: c.map(cst),
            h: b.h.map(cst),
            ic: [
                cst(i[0][0]),
                cst(i[0][1]),
                cst(i[0][2]),
                cst(i[1][1]),
                cst(i[1][2]),
                cst(i[2][2]),
            ],
        }
    }
    /// The body force `I·a + v ×* (I·v)` about the frame origin:
    /// f = m·(a + α × c + ω × (v + ω × c)) (m times the CoM's classical
    /// acceleration), n = I_c α + ω × I_c ω + h × (f / m), h = m·c.
    #[inline(always)]
    pub fn body_force(&self, v: &Motion<T>, a: &Motion<T>) -> Force<T> {
        let w = &v.ang;
        let vc = add3(&v.lin, &cross(w, &self.c));
        let acc = add3(&add3(&a.lin, &cross(&a.ang, &self.c)), &cross(w, &vc));
        let lin = scale3(self.m, &acc);
        let nc = add3(&sym_mul(&self.ic, &a.ang), &cross(w, &sym_mul(&self.ic, w)));
        let ang = add3(&nc, &cross(&self.h, &acc));
        Force { lin, ang }
    }
}

/// Rotation matrix of a unit quaternion (x, y, z, w), Eigen's formula: the
/// runtime's, the one copy the engine, the tracer and the control chart of
/// the emitted controllers share.
pub use tauforge_runtime::rotation::quat_to_rot;

#[cfg(test)]
mod tests {
    use super::*;

    fn rot(rx: f64, ry: f64, rz: f64) -> M3<f64> {
        // Small helper rotation built from a quaternion.
        let n = libm::sqrt(rx * rx + ry * ry + rz * rz + 1.0);
        quat_to_rot(rx / n, ry / n, rz / n, 1.0 / n)
    }

    #[test]
    fn spatial_act_and_act_inv_are_inverse() {
        let x = Se3 {
            rot: rot(0.3, -0.2, 0.5),
            trans: [0.1, -0.4, 0.7],
        };
        let m = Motion {
            lin: [1.0, 2.0, 3.0],
            ang: [-0.5, 0.2, 0.9],
        };
        let back = x.act_inv_motion(&x.act_motion(&m));
        for k in 0..3 {
            assert!((back.lin[k] - m.lin[k]).abs() < 1e-14);
            assert!((back.ang[k] - m.ang[k]).abs() < 1e-14);
        }
        let f = Force {
            lin: [1.0, -2.0, 0.3],
            ang: [0.5, 0.1, -0.9],
        };
        let back = x.act_inv_force(&x.act_force(&f));
        for k in 0..3 {
            assert!((back.lin[k] - f.lin[k]).abs() < 1e-14);
            assert!((back.ang[k] - f.ang[k]).abs() < 1e-14);
        }
        // Power is frame invariant.
        let p1 = f.dot_motion(&m);
        let p2 = x.act_force(&f).dot_motion(&x.act_motion(&m));
        assert!((p1 - p2).abs() < 1e-13);
    }

    #[test]
    fn spatial_inertia_act_commutes_with_mul_motion() {
        // (X·I)·(X·v) must equal X·(I·v).
        let i = Inertia {
            m: 2.5,
            h: [0.3, -0.1, 0.2],
            io: [0.4, 0.01, -0.02, 0.5, 0.03, 0.35],
        };
        let x = Se3 {
            rot: rot(-0.4, 0.8, 0.1),
            trans: [0.3, 0.2, -0.5],
        };
        let v = Motion {
            lin: [0.2, -1.0, 0.4],
            ang: [1.5, 0.3, -0.7],
        };
        let lhs = i.act(&x).mul_motion(&x.act_motion(&v));
        let rhs = x.act_force(&i.mul_motion(&v));
        for k in 0..3 {
            assert!((lhs.lin[k] - rhs.lin[k]).abs() < 1e-13, "{lhs:?} {rhs:?}");
            assert!((lhs.ang[k] - rhs.ang[k]).abs() < 1e-13, "{lhs:?} {rhs:?}");
        }
    }

    #[test]
    fn spatial_com_inertia_body_force_matches_spatial_form() {
        let b = BodyInertia::from_urdf_inertial(
            2.5,
            [0.12, -0.04, 0.08],
            [0.3, -0.2, 0.1],
            &[[0.4, 0.01, -0.02], [0.01, 0.5, 0.03], [-0.02, 0.03, 0.35]],
        );
        let i = Inertia::<f64>::from_body(&b);
        let ci = ComInertia::<f64>::from_body(&b);
        let v = Motion {
            lin: [0.2, -1.0, 0.4],
            ang: [1.5, 0.3, -0.7],
        };
        let a = Motion {
            lin: [-0.6, 0.9, 9.81],
            ang: [0.8, -1.2, 0.25],
        };
        let expect = i.mul_motion(&a).add(&v.cross_force(&i.mul_motion(&v)));
        let got = ci.body_force(&v, &a);
        for k in 0..3 {
            assert!((got.lin[k] - expect.lin[k]).abs() < 1e-13, "{got:?} {expect:?}");
            assert!((got.ang[k] - expect.ang[k]).abs() < 1e-13, "{got:?} {expect:?}");
        }
    }

    #[test]
    fn spatial_quaternion_is_a_rotation() {
        let r = rot(0.2, 0.7, -0.3);
        let rtr = mul_mtm(&r, &r);
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((rtr[i][j] - e).abs() < 1e-15);
            }
        }
    }
}
