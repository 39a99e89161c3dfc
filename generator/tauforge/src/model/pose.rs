//! Rigid transforms and rigid-body inertia algebra in `f64`, for building
//! and checking a [`super::Model`].
//!
//! The engine has its own generic (scalar-typed) spatial algebra; this module
//! is the loader's: it runs once, in `f64`, on values straight from the URDF.
//!
//! Why two (the engine's cannot serve here, checked): (1) layering: the
//! engine is built on the model (`engine::spatial` casts [`Pose`] and
//! [`BodyInertia`], every algorithm takes a `Model`), so the model using it
//! would be a module cycle (`tests/layering.rs`); (2) bits:
//! [`Pose::transform_inertia`], whose results are model constants (the
//! inertia of merged fixed links, hence emitted constants), forms `R I_o Rᵀ`
//! as two full 3×3 products, subtracts `[Rh]×[p]× + [p]×[Rh]×` and
//! `m[p]×[p]×` and symmetrizes, while `engine::spatial::Inertia::act` forms
//! the six symmetric entries with `sym_mul`/`dot` and writes `−[p]×²` as
//! `−(p aᵀ + a pᵀ) − m p pᵀ + (2a·p + m p·p)·1`: another rounding (988 of
//! 1000 random placements differ in some bit), so switching would change
//! emitted constants; (3) the mass-matrix check's 6×6 pass (`Mat6`)
//! carries articulated inertias `I_a − u uᵀ/d`, which after the rank-one
//! projection are general symmetric 6×6 matrices, not rigid-body inertias:
//! the engine has no 6×6 type for them (it works on motion and force
//! vectors and `(m, h, I_o)` inertias). The 3×3 helpers (`mat_mul`,
//! `mat_vec`, `transpose`, `cross`, `dot`) do the engine's arithmetic in
//! the engine's order, but nothing requires the two to agree: the loader's
//! `f64` results are inputs of the engine, never compared with its output.
//! Conventions are Pinocchio's: a [`Pose`] maps child coordinates to parent
//! coordinates, `x_parent = rot · x_child + trans`, and URDF angles are
//! roll-pitch-yaw about fixed axes, `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.

use super::{BodyInertia, Pose};

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A row-major 3×3 matrix.
pub type Mat3 = [[f64; 3]; 3];

/// The 3×3 identity.
pub const MAT3_IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Rotation matrix of URDF roll-pitch-yaw angles:
/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (urdfdom's and Pinocchio's convention).
///
/// `rpy = [0, 0, 0]` gives the identity exactly, which the engine relies on
/// to skip identity placements, and quarter turns give exact 0 and ±1
/// ([`quarter_turn_sin_cos`]).
pub fn rpy_to_rot(rpy: [f64; 3]) -> Mat3 {
    let (sr, cr) = quarter_turn_sin_cos(rpy[0]);
    let (sp, cp) = quarter_turn_sin_cos(rpy[1]);
    let (sy, cy) = quarter_turn_sin_cos(rpy[2]);
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// How close (rad) a URDF angle must be to a multiple of π/2 to count as
/// that multiple. URDFs write π/2 with 11 or 12 decimals (`1.57079632679`
/// is 4.9e-12 short), so `cos` comes out as 4.9e-12 instead of 0.
pub const QUARTER_TURN_TOL: f64 = 1e-11;

/// `(sin a, cos a)`, with exact 0 and ±1 when `a` is within
/// [`QUARTER_TURN_TOL`] of a multiple of π/2.
///
/// Why: a rotation by a quarter turn (or a product of them, as Talos' right
/// wrist frames are: −π/2 twice) is then an exact signed permutation, and the
/// tracer drops its zero products from the generated code (a 1e-12 entry is
/// a full multiplication for every vector it rotates). A deviation from
/// Pinocchio, which keeps the residuals: the model moves by < 1e-11 rad.
pub fn quarter_turn_sin_cos(a: f64) -> (f64, f64) {
    let k = libm::round(a / core::f64::consts::FRAC_PI_2);
    if (a - k * core::f64::consts::FRAC_PI_2).abs() <= QUARTER_TURN_TOL && k.abs() < 1e6 {
        match (k as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        (libm::sin(a), libm::cos(a))
    }
}

/// `a · b`.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

/// `a · v`.
pub fn mat_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

/// `aᵀ`.
pub fn transpose(a: &Mat3) -> Mat3 {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}

/// `a + b`.
pub fn mat_add(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = *a;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += b[i][j];
        }
    }
    r
}

/// `a − b`.
pub fn mat_sub(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = *a;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] -= b[i][j];
        }
    }
    r
}

/// `s · a`.
pub fn mat_scale(s: f64, a: &Mat3) -> Mat3 {
    a.map(|row| row.map(|x| s * x))
}

/// Trace of `a`.
pub fn trace(a: &Mat3) -> f64 {
    a[0][0] + a[1][1] + a[2][2]
}

/// The cross-product matrix `[v]×`, with `[v]× w = v × w`.
pub fn skew(v: &Vec3) -> Mat3 {
    [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]
}

/// `a × b`.
pub fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a · b`.
pub fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn all_finite3(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn all_finite33(m: &Mat3) -> bool {
    m.iter().all(all_finite3)
}

impl Pose {
    /// The pose of a URDF `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        Pose {
            rot: rpy_to_rot(rpy),
            trans: xyz,
        }
    }

    /// `self ∘ other`: `other` maps C → B, `self` maps B → A; the result
    /// maps C → A: `(R₁R₂, R₁p₂ + p₁)`.
    pub fn compose(&self, other: &Pose) -> Pose {
        let t = mat_vec(&self.rot, &other.trans);
        Pose {
            rot: mat_mul(&self.rot, &other.rot),
            trans: [t[0] + self.trans[0], t[1] + self.trans[1], t[2] + self.trans[2]],
        }
    }

    /// The inverse transform `(Rᵀ, −Rᵀp)`.
    pub fn inverse(&self) -> Pose {
        let rt = transpose(&self.rot);
        let t = mat_vec(&rt, &self.trans);
        Pose {
            rot: rt,
            trans: [-t[0], -t[1], -t[2]],
        }
    }

    /// A point given in the child frame, expressed in the parent frame.
    pub fn act_point(&self, p: &Vec3) -> Vec3 {
        let r = mat_vec(&self.rot, p);
        [r[0] + self.trans[0], r[1] + self.trans[1], r[2] + self.trans[2]]
    }

    /// A free vector (direction) given in the child frame, in the parent frame.
    pub fn act_vector(&self, v: &Vec3) -> Vec3 {
        mat_vec(&self.rot, v)
    }

    /// A body inertia given about the child frame origin in child axes,
    /// expressed about the parent frame origin in parent axes:
    /// `m' = m`, `h' = R h + m p`,
    /// `I_o' = R I_o Rᵀ − ([Rh]×[p]× + [p]×[Rh]×) − m [p]×[p]×`.
    pub fn transform_inertia(&self, b: &BodyInertia) -> BodyInertia {
        let m = b.mass;
        let p = &self.trans;
        let rh = mat_vec(&self.rot, &b.h);
        let h = [rh[0] + m * p[0], rh[1] + m * p[1], rh[2] + m * p[2]];
        let rirt = mat_mul(&mat_mul(&self.rot, &b.inertia_o), &transpose(&self.rot));
        let (srh, sp) = (skew(&rh), skew(p));
        let cross_terms = mat_add(&mat_mul(&srh, &sp), &mat_mul(&sp, &srh));
        let pp = mat_scale(m, &mat_mul(&sp, &sp));
        let inertia_o = mat_sub(&mat_sub(&rirt, &cross_terms), &pp);
        BodyInertia {
            mass: m,
            h,
            inertia_o: symmetrize(&inertia_o),
        }
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        all_finite33(&self.rot) && all_finite3(&self.trans)
    }
}

/// `(a + aᵀ)/2`: keeps stored tensors exactly symmetric after products
/// that are symmetric only up to rounding.
fn symmetrize(a: &Mat3) -> Mat3 {
    let mut r = *a;
    for i in 0..3 {
        for j in (i + 1)..3 {
            let s = 0.5 * (a[i][j] + a[j][i]);
            r[i][j] = s;
            r[j][i] = s;
        }
    }
    r
}

/// The symmetric tensor of URDF `<inertia ixx ixy ixz iyy iyz izz>`.
pub fn inertia_tensor(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Mat3 {
    [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
}

impl BodyInertia {
    /// Converts a URDF `<inertial>`: mass `m`, centre of mass at `com_xyz`
    /// in the link frame, inertia tensor `i_c` about the centre of mass in
    /// the inertial frame rotated by `com_rpy`.
    ///
    /// `I_o = R I_c Rᵀ − m [c]×[c]×` and `h = m c`, the parallel-axis theorem
    /// written so that a massless link stays exactly zero.
    pub fn from_urdf_inertial(mass: f64, com_xyz: Vec3, com_rpy: Vec3, i_c: &Mat3) -> BodyInertia {
        let r = rpy_to_rot(com_rpy);
        let ic_link = mat_mul(&mat_mul(&r, i_c), &transpose(&r));
        let sc = skew(&com_xyz);
        let inertia_o = mat_sub(&ic_link, &mat_scale(mass, &mat_mul(&sc, &sc)));
        BodyInertia {
            mass,
            h: [mass * com_xyz[0], mass * com_xyz[1], mass * com_xyz[2]],
            inertia_o: symmetrize(&inertia_o),
        }
    }

    /// The sum of two inertias about the same origin in the same axes (plain
    /// addition of `m`, `h`, `I_o`: why the model stores this form).
    pub fn add(&self, o: &BodyInertia) -> BodyInertia {
        BodyInertia {
            mass: self.mass + o.mass,
            h: [self.h[0] + o.h[0], self.h[1] + o.h[1], self.h[2] + o.h[2]],
            inertia_o: mat_add(&self.inertia_o, &o.inertia_o),
        }
    }

    /// Centre of mass in the body frame, `None` for a massless body.
    pub fn com(&self) -> Option<Vec3> {
        if self.mass > 0.0 {
            Some(self.h.map(|x| x / self.mass))
        } else {
            None
        }
    }

    /// Rotational inertia about the centre of mass, body axes:
    /// `I_c = I_o + [h]×[h]× / m` (for a massless body, `I_o` itself).
    pub fn inertia_com(&self) -> Mat3 {
        if self.mass > 0.0 {
            let sh = skew(&self.h);
            symmetrize(&mat_add(
                &self.inertia_o,
                &mat_scale(1.0 / self.mass, &mat_mul(&sh, &sh)),
            ))
        } else {
            self.inertia_o
        }
    }

    /// Moment of inertia about the line through the body origin along the
    /// unit vector `axis`: `aᵀ I_o a`.
    pub fn about_axis(&self, axis: &Vec3) -> f64 {
        dot(axis, &mat_vec(&self.inertia_o, axis))
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.mass.is_finite() && all_finite3(&self.h) && all_finite33(&self.inertia_o)
    }
}

impl core::ops::Add for BodyInertia {
    type Output = BodyInertia;
    fn add(self, o: BodyInertia) -> BodyInertia {
        BodyInertia::add(&self, &o)
    }
}

impl core::ops::AddAssign for BodyInertia {
    fn add_assign(&mut self, o: BodyInertia) {
        *self = BodyInertia::add(self, &o);
    }
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending.
///
/// Cyclic Jacobi on a copy scaled to unit max-norm: no overflow for huge
/// entries, bounded work (at most 64 sweeps; it converges in about 6), and
/// no panics. Non-finite input gives non-finite output.
pub fn sym3_eigenvalues(m: &Mat3) -> [f64; 3] {
    if !m.iter().flatten().all(|x| x.is_finite()) {
        return [f64::NAN; 3];
    }
    let scale = m.iter().flatten().fold(0.0_f64, |s, x| s.max(x.abs()));
    if scale == 0.0 {
        return [0.0; 3];
    }
    let mut a = symmetrize(&mat_scale(1.0 / scale, m));
    for _ in 0..64 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off <= 1e-36 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // Rotation in the (p, q) plane that zeroes a[p][q].
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = if theta.abs() > 1e150 {
                0.5 / theta
            } else {
                let s = if theta >= 0.0 { 1.0 } else { -1.0 };
                s / (theta.abs() + libm::sqrt(theta * theta + 1.0))
            };
            let c = 1.0 / libm::sqrt(t * t + 1.0);
            let s = t * c;
            let mut j = MAT3_IDENTITY;
            j[p][p] = c;
            j[q][q] = c;
            j[p][q] = s;
            j[q][p] = -s;
            a = symmetrize(&mat_mul(&mat_mul(&transpose(&j), &a), &j));
        }
    }
    let mut ev = [a[0][0] * scale, a[1][1] * scale, a[2][2] * scale];
    ev.sort_by(|x, y| x.total_cmp(y));
    ev
}

/// How far a rotational inertia about the centre of mass is from being
/// physically realisable, from its principal moments `λ₀ ≤ λ₁ ≤ λ₂`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertiaDefects {
    /// Principal moments, ascending.
    pub principal: [f64; 3],
    /// `max(0, −λ₀)`: how negative the smallest moment is (not PSD).
    pub not_psd: f64,
    /// `max(0, λ₂ − λ₀ − λ₁)`: how much the triangle inequality is broken.
    pub triangle: f64,
    /// `λ₀ + λ₁ + λ₂`, the scale the relative tolerances refer to.
    pub trace: f64,
}

impl InertiaDefects {
    /// Measures the defects of the symmetric tensor `i_c`.
    pub fn of(i_c: &Mat3) -> InertiaDefects {
        let principal = sym3_eigenvalues(i_c);
        let [l0, l1, l2] = principal;
        InertiaDefects {
            principal,
            not_psd: (-l0).max(0.0),
            triangle: (l2 - l0 - l1).max(0.0),
            trace: trace(i_c),
        }
    }
}

/// A 6×6 matrix, in `[angular; linear]` ordering (private to the loader's
/// mass-matrix checks; the engine has no 6×6 type, see the module doc for
/// why this pass cannot use `engine::spatial`).
pub(crate) type Mat6 = [[f64; 6]; 6];

/// Spatial inertia of `b` about its frame origin, `[ω; v]` ordering:
/// `[[I_o, [h]×], [[h]×ᵀ, m·1]]`.
pub(crate) fn spatial_inertia(b: &BodyInertia) -> Mat6 {
    let mut r = [[0.0; 6]; 6];
    let sh = skew(&b.h);
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = b.inertia_o[i][j];
            r[i][j + 3] = sh[i][j];
            r[i + 3][j] = sh[j][i];
        }
        r[i + 3][i + 3] = b.mass;
    }
    r
}

/// Force transform child → parent of `pose`, `[n; f]` ordering:
/// `[[R, [p]×R], [0, R]]`. A spatial inertia maps as `X* I X*ᵀ`.
pub(crate) fn force_transform(pose: &Pose) -> Mat6 {
    let mut x = [[0.0; 6]; 6];
    let pr = mat_mul(&skew(&pose.trans), &pose.rot);
    for i in 0..3 {
        for j in 0..3 {
            x[i][j] = pose.rot[i][j];
            x[i][j + 3] = pr[i][j];
            x[i + 3][j + 3] = pose.rot[i][j];
        }
    }
    x
}

/// `x · a · xᵀ`.
pub(crate) fn congruence6(x: &Mat6, a: &Mat6) -> Mat6 {
    let mut xa = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut s = 0.0;
            for k in 0..6 {
                s += x[i][k] * a[k][j];
            }
            xa[i][j] = s;
        }
    }
    let mut r = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut s = 0.0;
            for k in 0..6 {
                s += xa[i][k] * x[j][k];
            }
            r[i][j] = s;
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Angles within 1e-11 rad of a multiple of π/2 give exact 0 and ±1
    /// (as URDFs write them: 11 decimals, either sign, past a full turn);
    /// anything farther off keeps libm's values, bit for bit.
    #[test]
    fn quarter_turn_sin_cos() {
        use core::f64::consts::{FRAC_PI_2, PI};
        let exact: [(f64, (f64, f64)); 10] = [
            (0.0, (0.0, 1.0)),
            (1.57079632679, (1.0, 0.0)),
            (FRAC_PI_2, (1.0, 0.0)),
            (3.14159265359, (0.0, -1.0)),
            (PI, (0.0, -1.0)),
            (-1.57079632679, (-1.0, 0.0)),
            (4.71238898038, (-1.0, 0.0)),
            (-4.71238898038, (1.0, 0.0)),
            (2.0 * PI, (0.0, 1.0)),
            (5.0 * FRAC_PI_2, (1.0, 0.0)),
        ];
        for (a, (s, c)) in exact {
            let (gs, gc) = super::quarter_turn_sin_cos(a);
            assert_eq!((gs.to_bits(), gc.to_bits()), (s.to_bits(), c.to_bits()), "angle {a}");
        }
        // 1.5708 is 3.7e-6 off π/2 and 1.570796325 1.8e-9 off: real angles.
        for a in [1.5708, 1.570796325, FRAC_PI_2 + 2e-11, 0.3, -2.0, 1e7 * FRAC_PI_2] {
            let (gs, gc) = super::quarter_turn_sin_cos(a);
            assert_eq!(
                (gs.to_bits(), gc.to_bits()),
                (libm::sin(a).to_bits(), libm::cos(a).to_bits()),
                "angle {a}"
            );
        }
        // Talos' wrist frames: yaw −3π/2 then +3π/2 (left) make the exact
        // identity (they did before too: cos is even), and −π/2 twice
        // (right) an exact half turn (before: 9.8e-12 off the diagonal).
        let r = mat_mul(
            &rpy_to_rot([0.0, 0.0, -4.71238898038]),
            &rpy_to_rot([0.0, 0.0, 4.71238898038]),
        );
        assert_eq!(r, MAT3_IDENTITY);
        let r = mat_mul(
            &rpy_to_rot([0.0, 0.0, -1.57079632679]),
            &rpy_to_rot([0.0, 0.0, -1.57079632679]),
        );
        assert_eq!(r, [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    fn mat_close(a: &Mat3, b: &Mat3, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| close(a[i][j], b[i][j], tol)))
    }

    fn rx(a: f64) -> Mat3 {
        let (s, c) = (a.sin(), a.cos());
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }
    fn ry(a: f64) -> Mat3 {
        let (s, c) = (a.sin(), a.cos());
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }
    fn rz(a: f64) -> Mat3 {
        let (s, c) = (a.sin(), a.cos());
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }

    #[test]
    fn rpy_is_rz_ry_rx() {
        let (r, p, y) = (0.3, -0.7, 1.9);
        let expect = mat_mul(&mat_mul(&rz(y), &ry(p)), &rx(r));
        assert!(mat_close(&rpy_to_rot([r, p, y]), &expect, 1e-15));
        assert_eq!(rpy_to_rot([0.0; 3]), MAT3_IDENTITY);
        // Pure yaw of 90°: x axis of the child is the y axis of the parent.
        let r = rpy_to_rot([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!(close(mat_vec(&r, &[1.0, 0.0, 0.0])[1], 1.0, 1e-15));
    }

    #[test]
    fn compose_and_inverse() {
        let a = Pose::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, 0.5, -0.6]);
        let b = Pose::from_xyz_rpy([-1.0, 2.0, 0.5], [-0.1, 0.2, 0.9]);
        let p = [0.3, 0.7, -1.1];
        let ab = a.compose(&b);
        let direct = a.act_point(&b.act_point(&p));
        let via = ab.act_point(&p);
        assert!((0..3).all(|i| close(direct[i], via[i], 1e-14)));
        let id = ab.compose(&ab.inverse());
        assert!(mat_close(&id.rot, &MAT3_IDENTITY, 1e-14));
        assert!(id.trans.iter().all(|x| x.abs() < 1e-14));
    }

    #[test]
    fn transform_inertia_matches_parallel_axis() {
        // A body with com c, I_c, moved by pose X: the result must equal the
        // URDF conversion done directly with the composed com and rotation.
        let i_c = inertia_tensor(0.3, 0.01, -0.02, 0.4, 0.03, 0.5);
        let b = BodyInertia::from_urdf_inertial(2.0, [0.1, 0.2, -0.3], [0.2, -0.1, 0.4], &i_c);
        let x = Pose::from_xyz_rpy([1.0, -0.5, 0.25], [0.7, 0.1, -0.3]);
        let moved = x.transform_inertia(&b);
        // Direct: com' = X c, I_c' = R_x R_in I_c R_inᵀ R_xᵀ.
        let c2 = x.act_point(&[0.1, 0.2, -0.3]);
        let r_in = rpy_to_rot([0.2, -0.1, 0.4]);
        let r = mat_mul(&x.rot, &r_in);
        let ic2 = mat_mul(&mat_mul(&r, &i_c), &transpose(&r));
        let sc = skew(&c2);
        let io2 = mat_sub(&ic2, &mat_scale(2.0, &mat_mul(&sc, &sc)));
        assert!(close(moved.mass, 2.0, 0.0));
        assert!((0..3).all(|i| close(moved.h[i], 2.0 * c2[i], 1e-14)));
        assert!(mat_close(&moved.inertia_o, &io2, 1e-13));
        // And back about the com, the tensor is the rotated I_c.
        assert!(mat_close(&moved.inertia_com(), &ic2, 1e-13));
    }

    #[test]
    fn eigenvalues_and_defects() {
        let ev = sym3_eigenvalues(&inertia_tensor(2.0, 1.0, 0.0, 2.0, 0.0, 5.0));
        assert!(close(ev[0], 1.0, 1e-14) && close(ev[1], 3.0, 1e-14) && close(ev[2], 5.0, 1e-14));
        // hyq's "1e-6 everywhere" tensor: PSD (3e-6, 0, 0) but breaks the
        // triangle inequality by its whole trace.
        let d = InertiaDefects::of(&inertia_tensor(1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6));
        assert!(d.not_psd < 1e-20, "{d:?}");
        assert!(close(d.triangle, 3e-6, 1e-18), "{d:?}");
        let d = InertiaDefects::of(&inertia_tensor(1.0, 0.0, 0.0, -0.5, 0.0, 1.0));
        assert!(close(d.not_psd, 0.5, 1e-15));
        assert_eq!(sym3_eigenvalues(&[[0.0; 3]; 3]), [0.0; 3]);
        assert!(sym3_eigenvalues(&inertia_tensor(f64::NAN, 0.0, 0.0, 1.0, 0.0, 1.0))[0].is_nan());
        // Huge entries do not overflow.
        let ev = sym3_eigenvalues(&inertia_tensor(1e300, 1e300, 0.0, 1e300, 0.0, 1e300));
        assert!(ev.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn spatial_congruence_matches_body_transform() {
        let i_c = inertia_tensor(0.3, 0.01, -0.02, 0.4, 0.03, 0.5);
        let b = BodyInertia::from_urdf_inertial(2.0, [0.1, 0.2, -0.3], [0.2, -0.1, 0.4], &i_c);
        let x = Pose::from_xyz_rpy([1.0, -0.5, 0.25], [0.7, 0.1, -0.3]);
        let via6 = congruence6(&force_transform(&x), &spatial_inertia(&b));
        let direct = spatial_inertia(&x.transform_inertia(&b));
        for i in 0..6 {
            for j in 0..6 {
                assert!(close(via6[i][j], direct[i][j], 1e-13), "{i} {j}");
            }
        }
    }
}
