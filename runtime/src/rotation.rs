//! The one quaternion → rotation matrix of the workspace, generic over
//! [`Scalar`]: the engine (`tauforge::engine::spatial` re-exports it), the
//! symbolic tracer through the engine, and the control chart of
//! [`crate::control`] all run this code, so the emitted dynamics, the
//! engine and the emitted controllers agree on every rounding.

use crate::Scalar;

/// Rotation matrix (row-major) of a unit quaternion (x, y, z, w), Eigen's
/// formula. The operation order is part of the bit-for-bit contract:
/// emitted code is a recording of it.
#[inline(always)]
pub fn quat_to_rot<T: Scalar>(x: T, y: T, z: T, w: T) -> [[T; 3]; 3] {
    let tx = x + x;
    let ty = y + y;
    let tz = z + z;
    let twx = tx * w;
    let twy = ty * w;
    let twz = tz * w;
    let txx = tx * x;
    let txy = ty * x;
    let txz = tz * x;
    let tyy = ty * y;
    let tyz = tz * y;
    let tzz = tz * z;
    let one = T::one();
    [
        [one - (tyy + tzz), txy - twz, txz + twy],
        [txy + twz, one - (txx + tzz), tyz - twx],
        [txz - twy, tyz + twx, one - (txx + tyy)],
    ]
}
