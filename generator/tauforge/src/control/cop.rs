//! Centre of pressure of each flat contact from the static contact wrench
//! of the feed-forward (the contact force `f_c` of eq. (2) of Mason,
//! Righetti & Schaal 2014 at the static pose `θ₀`, as computed by
//! [`super::linearize::static_feedforward`]).
//!
//! For a [`Contact::Flat6D`] the contact rows are the frame's LOCAL
//! spatial velocity `[v; ω]` ([`crate::engine::contact`]), so its six
//! force entries are the wrench `[f; τ]` the ground exerts on the robot, in
//! sole axes, about the sole origin. A pressure distribution on the sole
//! plane `z = 0` with resultant `f_z` at `p = (p_x, p_y, 0)` has
//! `τ_x = p_y f_z`, `τ_y = −p_x f_z`, so
//!
//! ```text
//! p_x = −τ_y / f_z,   p_y = τ_x / f_z.
//! ```
//!
//! The CoP is checked against the convex hull of the sole's corner points
//! ([`SoleGeometry`]); `f_z > 0` is the unilateral condition.

use crate::engine::contact::Contact;
use crate::model::Model;

/// The support polygon of a sole: corner points in the sole frame (only
/// `x, y` are used; any order, their convex hull is taken).
#[derive(Clone, Debug, PartialEq)]
pub struct SoleGeometry {
    /// Corner points `[x, y, z]` in the sole frame (≥ 3, not collinear).
    pub corners: Vec<[f64; 3]>,
}

impl SoleGeometry {
    /// A centred rectangle `length × width` (x × y).
    pub fn rectangle(length: f64, width: f64) -> SoleGeometry {
        let (a, b) = (0.5 * length, 0.5 * width);
        SoleGeometry {
            corners: vec![[a, b, 0.0], [a, -b, 0.0], [-a, -b, 0.0], [-a, b, 0.0]],
        }
    }

    /// The corners from model frames rigidly attached to the sole's body
    /// (e.g. humanoid38's `l_sole_fl`, …), expressed in the sole frame.
    pub fn from_frames(model: &Model, sole: usize, corners: &[usize]) -> Result<Self, CopError> {
        let s = model.frames.get(sole).ok_or(CopError::BadFrame(sole))?;
        let mut out = Vec::with_capacity(corners.len());
        for &c in corners {
            let f = model.frames.get(c).ok_or(CopError::BadFrame(c))?;
            if f.body != s.body {
                return Err(CopError::NotOnSoleBody {
                    corner: f.name.clone(),
                    sole: s.name.clone(),
                });
            }
            // p_sole = R_sᵀ (p_c − t_s), both placements in the body frame.
            let d = [
                f.placement.trans[0] - s.placement.trans[0],
                f.placement.trans[1] - s.placement.trans[1],
                f.placement.trans[2] - s.placement.trans[2],
            ];
            let r = &s.placement.rot;
            out.push([0, 1, 2].map(|j| r[0][j] * d[0] + r[1][j] * d[1] + r[2][j] * d[2]));
        }
        Ok(SoleGeometry { corners: out })
    }
}

/// Why [`centers_of_pressure`] failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CopError {
    /// The force vector's length is not the sum of the contact dimensions.
    #[error("force has length {got}, the contacts need {expected}")]
    ForceLength {
        /// Σ contact dims.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// One sole geometry is needed per flat contact.
    #[error("{got} sole geometries for {expected} flat contacts")]
    SoleCount {
        /// Number of Flat6D contacts.
        expected: usize,
        /// Number of geometries.
        got: usize,
    },
    /// The corners do not span a polygon.
    #[error("sole geometry #{index}: {reason}")]
    BadSole {
        /// Index among the geometries.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// A non-finite force entry.
    #[error("force has a non-finite entry")]
    NonFinite,
    /// A frame index is out of range.
    #[error("frame index {0} is out of range")]
    BadFrame(usize),
    /// A corner frame is on another body than the sole.
    #[error("corner frame {corner} is not on the body of sole {sole}")]
    NotOnSoleBody {
        /// Corner frame name.
        corner: String,
        /// Sole frame name.
        sole: String,
    },
}

/// The CoP of one flat contact.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CenterOfPressure {
    /// Index of the contact in the contact list.
    pub contact: usize,
    /// Its frame.
    pub frame: usize,
    /// The wrench `[f; τ]` on the robot in sole axes about the sole origin.
    pub wrench: [f64; 6],
    /// Normal force `f_z` (N).
    pub fz: f64,
    /// `f_z > 0`: the ground pushes (unilateral contact holds).
    pub unilateral: bool,
    /// The CoP `(p_x, p_y)` in the sole frame (m); NaN if `f_z = 0`.
    pub cop: [f64; 2],
    /// Signed distance of the CoP from the polygon's boundary (m), positive
    /// inside.
    pub margin: f64,
    /// `margin ≥ 0` (and `f_z > 0`).
    pub inside: bool,
}

/// Convex hull (counter-clockwise, no collinear points) by Andrew's
/// monotone chain.
fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross =
        |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for x in iter {
            while hull.len() >= start + 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], x) <= 0.0 {
                hull.pop();
            }
            hull.push(*x);
        }
        hull.pop();
    }
    hull
}

/// Signed distance of `p` from the boundary of the CCW convex polygon
/// `hull` (positive inside).
fn signed_margin(hull: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = hull.len();
    (0..n)
        .map(|i| {
            let a = hull[i];
            let b = hull[(i + 1) % n];
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
            // Inward normal of a CCW edge is (−e_y, e_x).
            ((p[0] - a[0]) * (-e[1]) + (p[1] - a[1]) * e[0]) / len
        })
        .fold(f64::INFINITY, f64::min)
}

/// The CoP of every [`Contact::Flat6D`] in `contacts` from the stacked
/// contact force `force` (rows as in the contact Jacobian, e.g.
/// [`super::linearize::FeedForward::force`]); `soles[k]` is the polygon of
/// the k-th flat contact. Point contacts are skipped.
pub fn centers_of_pressure(
    contacts: &[Contact],
    force: &[f64],
    soles: &[SoleGeometry],
) -> Result<Vec<CenterOfPressure>, CopError> {
    let m: usize = contacts.iter().map(|c| c.dim()).sum();
    if force.len() != m {
        return Err(CopError::ForceLength {
            expected: m,
            got: force.len(),
        });
    }
    if !force.iter().all(|x| x.is_finite()) {
        return Err(CopError::NonFinite);
    }
    let nflat = contacts.iter().filter(|c| matches!(c, Contact::Flat6D { .. })).count();
    if soles.len() != nflat {
        return Err(CopError::SoleCount {
            expected: nflat,
            got: soles.len(),
        });
    }
    let mut hulls = Vec::with_capacity(soles.len());
    for (index, s) in soles.iter().enumerate() {
        if !s.corners.iter().flatten().all(|x| x.is_finite()) {
            return Err(CopError::BadSole {
                index,
                reason: "non-finite corner".into(),
            });
        }
        let pts: Vec<[f64; 2]> = s.corners.iter().map(|c| [c[0], c[1]]).collect();
        let hull = convex_hull(&pts);
        if hull.len() < 3 {
            return Err(CopError::BadSole {
                index,
                reason: format!("{} corners span no polygon (need ≥ 3 not collinear)", s.corners.len()),
            });
        }
        hulls.push(hull);
    }
    let mut out = Vec::with_capacity(nflat);
    let mut row = 0;
    let mut k = 0;
    for (i, c) in contacts.iter().enumerate() {
        if let Contact::Flat6D { frame } = *c {
            let mut w = [0.0; 6];
            w.copy_from_slice(&force[row..row + 6]);
            let fz = w[2];
            let cop = [-w[4] / fz, w[3] / fz];
            let margin = if fz != 0.0 {
                signed_margin(&hulls[k], cop)
            } else {
                f64::NAN
            };
            out.push(CenterOfPressure {
                contact: i,
                frame,
                wrench: w,
                fz,
                unilateral: fz > 0.0,
                cop,
                margin,
                inside: fz > 0.0 && margin >= 0.0,
            });
            k += 1;
        }
        row += c.dim();
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::control::linearize::static_feedforward;
    use crate::control::linearize::tests::{double_support, humanoid};
    use crate::engine::data::Data;

    pub(crate) fn humanoid_soles(model: &Model) -> Vec<SoleGeometry> {
        ["l_sole", "r_sole"]
            .iter()
            .map(|s| {
                let sole = model.frame_id(s).unwrap();
                let corners: Vec<usize> = ["fl", "fr", "rl", "rr"]
                    .iter()
                    .map(|c| model.frame_id(&format!("{s}_{c}")).unwrap())
                    .collect();
                SoleGeometry::from_frames(model, sole, &corners).unwrap()
            })
            .collect()
    }

    #[test]
    fn cop_humanoid38_symmetric_pose() {
        let (model, q0, contacts) = double_support();
        let soles = humanoid_soles(&model);
        println!("left sole corners {:?}", soles[0].corners);
        let rect = SoleGeometry::rectangle(0.246971883, 0.0935);
        for b in &rect.corners {
            assert!(
                soles[0]
                    .corners
                    .iter()
                    .any(|a| (0..3).all(|j| (a[j] - b[j]).abs() < 1e-9)),
                "{b:?}"
            );
        }
        let mut data = Data::<f64>::new(&model);
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        let cops = centers_of_pressure(&contacts, ff.force.as_slice(), &soles).unwrap();
        for c in &cops {
            println!(
                "frame {}: fz {:.4} N, CoP ({:+.6e}, {:+.6e}) m, margin {:.4e} m, inside {}",
                model.frames[c.frame].name, c.fz, c.cop[0], c.cop[1], c.margin, c.inside
            );
            assert!(c.unilateral && c.inside);
        }
        let w = model.total_mass() * 9.81;
        assert!((cops[0].fz + cops[1].fz - w).abs() < 1e-6 * w);
        // Mirror symmetry about the sagittal plane: equal fz and p_x,
        // opposite p_y.
        assert!((cops[0].fz - cops[1].fz).abs() < 1e-6 * w);
        assert!((cops[0].cop[0] - cops[1].cop[0]).abs() < 1e-9);
        assert!((cops[0].cop[1] + cops[1].cop[1]).abs() < 1e-9);
        // A wrench with the CoP outside the sole, and negative fz.
        let (_, l, _) = humanoid();
        let one = [Contact::Flat6D { frame: l }];
        let f = [0.0, 0.0, 100.0, 0.0, -20.0, 0.0]; // p_x = 0.2 m
        let c = &centers_of_pressure(&one, &f, &soles[..1]).unwrap()[0];
        assert!((c.cop[0] - 0.2).abs() < 1e-15 && !c.inside);
        assert!((c.margin + (0.2 - 0.123485941)).abs() < 1e-12);
        let f = [0.0, 0.0, -100.0, 0.0, 0.0, 0.0];
        let c = &centers_of_pressure(&one, &f, &soles[..1]).unwrap()[0];
        assert!(!c.unilateral && !c.inside);
        // Bad input.
        assert!(centers_of_pressure(&one, &f[..5], &soles[..1]).is_err());
        assert!(centers_of_pressure(&one, &f, &soles).is_err());
        let line = SoleGeometry {
            corners: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        };
        assert!(centers_of_pressure(&one, &f, &[line]).is_err());
    }
}
