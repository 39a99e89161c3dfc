//! Gain table entries, the one-time table check and the scheduled lookup
//! (clamp, bracket, weight).

use super::real::{all_finite, Real};
use super::{dims, Coord, TickError};

/// One linear law of a gain table: τ = τ₀ − K·[q ⊖ q₀; v].
///
/// All fields are public so an emitted crate can build a table in `const`
/// context from slice literals:
///
/// ```
/// use tauforge_runtime::control::GainEntry;
/// const TABLE: &[GainEntry<'static, f32>] = &[
///     GainEntry { set: 0, schedule: 0.0, q0: &[0.1], tau0: &[1.0], k: &[2.0, 0.5] },
///     GainEntry { set: 0, schedule: 1.0, q0: &[0.2], tau0: &[1.5], k: &[2.5, 0.6] },
/// ];
/// # assert_eq!(TABLE.len(), 2);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainEntry<'a, T> {
    /// Which family of laws (e.g. contact mode) this entry belongs to.
    pub set: u16,
    /// Scheduling value of this entry; strictly ascending within a set.
    pub schedule: T,
    /// Nominal configuration q₀ (NQ), unit rotations.
    pub q0: &'a [T],
    /// Feed-forward torque τ₀ (NU).
    pub tau0: &'a [T],
    /// Gain K, row-major NU × 2·NV, on x = [q ⊖ q₀; v].
    pub k: &'a [T],
}

/// Result of [`lookup`]: the law is (1 − w)·law(`lo`) + w·law(`hi`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bracket<T> {
    /// Table index of the entry with the largest schedule ≤ the clamped
    /// scheduling value.
    pub lo: usize,
    /// Table index of the next entry of the set (the smallest schedule
    /// above it); equal to `lo` when `w` is zero.
    pub hi: usize,
    /// Weight of `hi`, in [0, 1]; exactly zero at a schedule point and for
    /// a single-entry set.
    pub w: T,
    /// The scheduling value after clamping to the set's [min, max].
    pub clamped: T,
}

/// Checks an entry's slice lengths: q0 NQ, tau0 NU, k NU·width
/// (width = 2·NV).
pub(crate) fn check_entry_lengths<T>(
    index: usize,
    e: &GainEntry<'_, T>,
    nq: usize,
    nu: usize,
    width: usize,
) -> Result<(), TickError> {
    let klen = nu.checked_mul(width).ok_or(TickError::Overflow)?;
    for (what, expected, got) in [
        ("q0", nq, e.q0.len()),
        ("tau0", nu, e.tau0.len()),
        ("k", klen, e.k.len()),
    ] {
        if expected != got {
            return Err(TickError::EntryLength {
                index,
                what,
                expected,
                got,
            });
        }
    }
    Ok(())
}

/// True when every rotation in a (length-checked) q₀ is unit to 1e-4 in
/// squared norm.
fn rotations_are_unit<T: Real>(layout: &[Coord], q0: &[T]) -> bool {
    let tol = T::from_f64(1e-4);
    let near_one = |n2: T| (n2 - T::one()).abs() <= tol;
    let mut rest = q0;
    for c in layout {
        let Some((head, tail)) = rest.split_at_checked(c.nq()) else {
            return false;
        };
        rest = tail;
        match (c, head) {
            (Coord::FreeFlyer, &[_, _, _, x, y, z, w]) => {
                if !near_one(x * x + y * y + z * z + w * w) {
                    return false;
                }
            }
            (Coord::Unit2, &[co, si]) => {
                if !near_one(co * co + si * si) {
                    return false;
                }
            }
            (Coord::Scalar, &[_]) => {}
            _ => return false,
        }
    }
    true
}

/// Validates a table once (at start-up, or in the emitted crate's tests)
/// against a layout and NU:
/// - non-empty ([`TickError::EmptyTable`]);
/// - each entry has q0 of NQ, tau0 of NU, k of NU·2·NV
///   ([`TickError::EntryLength`]);
/// - every value is finite ([`TickError::NonFiniteEntry`]);
/// - nominal quaternions and continuous-joint pairs are unit,
///   |‖·‖² − 1| ≤ 1e-4 ([`TickError::NotUnit`]);
/// - within each set, schedules are strictly ascending in table order
///   (unsorted or duplicate: [`TickError::Unsorted`]). Sets may interleave.
///
/// [`step`](super::step) re-checks the lengths of the entries it uses, and
/// its lookup does not rely on the ordering, so skipping this check cannot
/// cause a panic; it turns bad tables into errors instead of wrong torques.
pub fn check_table<T: Real>(table: &[GainEntry<'_, T>], layout: &[Coord], nu: usize) -> Result<(), TickError> {
    if table.is_empty() {
        return Err(TickError::EmptyTable);
    }
    let (nq, nv) = dims(layout)?;
    let width = nv.checked_mul(2).ok_or(TickError::Overflow)?;
    for (index, e) in table.iter().enumerate() {
        check_entry_lengths(index, e, nq, nu, width)?;
        if !(e.schedule.is_finite() && all_finite(e.q0) && all_finite(e.tau0) && all_finite(e.k)) {
            return Err(TickError::NonFiniteEntry { index });
        }
        if !rotations_are_unit(layout, e.q0) {
            return Err(TickError::NotUnit { index });
        }
        let earlier = table.get(..index).unwrap_or(&[]);
        if let Some(prev) = earlier.iter().rev().find(|p| p.set == e.set) {
            if prev.schedule >= e.schedule {
                return Err(TickError::Unsorted { index });
            }
        }
    }
    Ok(())
}

/// Finds the bracketing pair of entries of `set` for scheduling value `s`.
///
/// s is clamped to [min, max] of the set's schedules; `lo` is the entry
/// with the largest schedule ≤ s (the first such in table order), `hi` the
/// one with the smallest schedule > s, and w = (s − s_lo)/(s_hi − s_lo). If
/// s equals a schedule (in particular at the clamped ends, and always for a
/// single entry), w = 0 and `hi = lo`. Two linear scans over the table: the
/// result does not depend on the ordering [`check_table`] enforces, and
/// s_hi > s > s_lo guarantees a positive denominator even for a table with
/// duplicates.
///
/// Errors: [`TickError::NonFiniteSchedule`] for a NaN/±∞ `s`,
/// [`TickError::UnknownSet`] when no entry has `set`,
/// [`TickError::NonFiniteEntry`] for an entry of the set with a non-finite
/// schedule.
pub fn lookup<T: Real>(table: &[GainEntry<'_, T>], set: u16, s: T) -> Result<Bracket<T>, TickError> {
    if !s.is_finite() {
        return Err(TickError::NonFiniteSchedule);
    }
    let mut range: Option<(T, T)> = None;
    for (index, e) in table.iter().enumerate().filter(|(_, e)| e.set == set) {
        if !e.schedule.is_finite() {
            return Err(TickError::NonFiniteEntry { index });
        }
        range = Some(match range {
            None => (e.schedule, e.schedule),
            Some((lo, hi)) => (lo.min(e.schedule), hi.max(e.schedule)),
        });
    }
    let (min, max) = range.ok_or(TickError::UnknownSet(set))?;
    let clamped = if s < min {
        min
    } else if s > max {
        max
    } else {
        s
    };
    let mut lo: Option<(usize, T)> = None;
    let mut hi: Option<(usize, T)> = None;
    for (index, e) in table.iter().enumerate().filter(|(_, e)| e.set == set) {
        let si = e.schedule;
        if si <= clamped {
            if !matches!(lo, Some((_, best)) if si <= best) {
                lo = Some((index, si));
            }
        } else if !matches!(hi, Some((_, best)) if si >= best) {
            hi = Some((index, si));
        }
    }
    // `clamped ≥ min` and min is some entry's schedule, so `lo` exists.
    let (lo, s_lo) = lo.ok_or(TickError::UnknownSet(set))?;
    match hi {
        Some((hi, s_hi)) if s_lo < clamped => Ok(Bracket {
            lo,
            hi,
            w: (clamped - s_lo) / (s_hi - s_lo),
            clamped,
        }),
        _ => Ok(Bracket {
            lo,
            hi: lo,
            w: T::zero(),
            clamped,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: [Coord; 2] = [Coord::Scalar, Coord::Unit2];
    // NQ = 3, NV = 2, NU = 1: k has 4 columns.
    const E: &[f64] = &[0.0; 4];
    const Q0: &[f64] = &[0.0, 1.0, 0.0];
    const T0: &[f64] = &[0.0];
    const TABLE: &[GainEntry<'static, f64>] = &[
        GainEntry {
            set: 1,
            schedule: 0.0,
            q0: Q0,
            tau0: T0,
            k: E,
        },
        GainEntry {
            set: 2,
            schedule: 5.0,
            q0: Q0,
            tau0: T0,
            k: E,
        },
        GainEntry {
            set: 1,
            schedule: 1.0,
            q0: Q0,
            tau0: T0,
            k: E,
        },
        GainEntry {
            set: 1,
            schedule: 3.0,
            q0: Q0,
            tau0: T0,
            k: E,
        },
    ];

    #[test]
    fn lookup_const_table_checks() {
        assert_eq!(check_table(TABLE, &L, 1), Ok(()));
        const F32: &[GainEntry<'static, f32>] = &[GainEntry {
            set: 0,
            schedule: 0.5,
            q0: &[0.0, 0.6, 0.8],
            tau0: &[1.0],
            k: &[1.0, 2.0, 3.0, 4.0],
        }];
        assert_eq!(check_table(F32, &L, 1), Ok(()));
    }

    #[test]
    fn lookup_clamps_below_and_above() {
        let b = lookup(TABLE, 1, -7.0).unwrap();
        assert_eq!(
            b,
            Bracket {
                lo: 0,
                hi: 0,
                w: 0.0,
                clamped: 0.0
            }
        );
        let b = lookup(TABLE, 1, 1e300).unwrap();
        assert_eq!(
            b,
            Bracket {
                lo: 3,
                hi: 3,
                w: 0.0,
                clamped: 3.0
            }
        );
    }

    #[test]
    fn lookup_brackets_interior() {
        let b = lookup(TABLE, 1, 0.25).unwrap();
        assert_eq!(
            b,
            Bracket {
                lo: 0,
                hi: 2,
                w: 0.25,
                clamped: 0.25
            }
        );
        let b = lookup(TABLE, 1, 2.5).unwrap();
        assert_eq!(
            b,
            Bracket {
                lo: 2,
                hi: 3,
                w: 0.75,
                clamped: 2.5
            }
        );
    }

    #[test]
    fn lookup_exact_points_give_w_zero() {
        for (s, i) in [(0.0, 0), (1.0, 2), (3.0, 3)] {
            assert_eq!(
                lookup(TABLE, 1, s).unwrap(),
                Bracket {
                    lo: i,
                    hi: i,
                    w: 0.0,
                    clamped: s
                }
            );
        }
    }

    #[test]
    fn lookup_single_entry_and_other_sets() {
        for s in [-1.0, 5.0, 9.0] {
            assert_eq!(
                lookup(TABLE, 2, s).unwrap(),
                Bracket {
                    lo: 1,
                    hi: 1,
                    w: 0.0,
                    clamped: 5.0
                }
            );
        }
    }

    #[test]
    fn lookup_unknown_set_and_bad_schedule() {
        assert_eq!(lookup(TABLE, 9, 0.0), Err(TickError::UnknownSet(9)));
        assert_eq!(lookup::<f64>(&[], 0, 0.0), Err(TickError::UnknownSet(0)));
        assert_eq!(lookup(TABLE, 1, f64::NAN), Err(TickError::NonFiniteSchedule));
        assert_eq!(lookup(TABLE, 1, f64::INFINITY), Err(TickError::NonFiniteSchedule));
        let bad = [GainEntry {
            set: 0,
            schedule: f32::NAN,
            q0: &[],
            tau0: &[],
            k: &[],
        }];
        assert_eq!(lookup(&bad, 0, 0.0), Err(TickError::NonFiniteEntry { index: 0 }));
    }

    #[test]
    fn lookup_duplicates_do_not_divide_by_zero() {
        let t = [
            GainEntry {
                set: 0,
                schedule: 1.0f32,
                q0: &[0.0, 1.0, 0.0],
                tau0: &[0.0],
                k: &[0.0; 4],
            },
            GainEntry {
                set: 0,
                schedule: 1.0f32,
                q0: &[0.0, 1.0, 0.0],
                tau0: &[0.0],
                k: &[0.0; 4],
            },
            GainEntry {
                set: 0,
                schedule: 2.0f32,
                q0: &[0.0, 1.0, 0.0],
                tau0: &[0.0],
                k: &[0.0; 4],
            },
        ];
        assert_eq!(check_table(&t, &L, 1), Err(TickError::Unsorted { index: 1 }));
        let b = lookup(&t, 0, 1.5).unwrap();
        assert_eq!((b.lo, b.hi, b.w), (0, 2, 0.5));
        assert_eq!(lookup(&t, 0, 1.0).unwrap().w, 0.0);
    }

    #[test]
    fn lookup_check_table_rejects_bad_tables() {
        let mut t = TABLE.to_vec();
        assert_eq!(check_table::<f64>(&[], &L, 1), Err(TickError::EmptyTable));
        t.swap(2, 3);
        assert_eq!(check_table(&t, &L, 1), Err(TickError::Unsorted { index: 3 }));
        let mut t = TABLE.to_vec();
        t[3].schedule = 1.0;
        assert_eq!(check_table(&t, &L, 1), Err(TickError::Unsorted { index: 3 }));
        let mut t = TABLE.to_vec();
        t[2].k = &[0.0; 3];
        assert_eq!(
            check_table(&t, &L, 1),
            Err(TickError::EntryLength {
                index: 2,
                what: "k",
                expected: 4,
                got: 3
            })
        );
        assert_eq!(
            check_table(TABLE, &L, 2),
            Err(TickError::EntryLength {
                index: 0,
                what: "tau0",
                expected: 2,
                got: 1
            })
        );
        assert_eq!(
            check_table(TABLE, &[Coord::Scalar], 1),
            Err(TickError::EntryLength {
                index: 0,
                what: "q0",
                expected: 1,
                got: 3
            })
        );
        let mut t = TABLE.to_vec();
        t[1].tau0 = &[f64::INFINITY];
        assert_eq!(check_table(&t, &L, 1), Err(TickError::NonFiniteEntry { index: 1 }));
        let mut t = TABLE.to_vec();
        t[1].schedule = f64::NAN;
        assert_eq!(check_table(&t, &L, 1), Err(TickError::NonFiniteEntry { index: 1 }));
        let mut t = TABLE.to_vec();
        t[3].q0 = &[0.0, 0.9, 0.0];
        assert_eq!(check_table(&t, &L, 1), Err(TickError::NotUnit { index: 3 }));
        let ff = [GainEntry {
            set: 0,
            schedule: 0.0,
            q0: &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5],
            tau0: &[],
            k: &[0.0; 0],
        }];
        assert_eq!(
            check_table(&ff, &[Coord::FreeFlyer], 0),
            Err(TickError::NotUnit { index: 0 })
        );
        let ff = [GainEntry {
            set: 0,
            schedule: 0.0,
            q0: &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            tau0: &[],
            k: &[0.0; 0],
        }];
        assert_eq!(check_table(&ff, &[Coord::FreeFlyer], 0), Ok(()));
    }
}
