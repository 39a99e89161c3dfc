//! The board's side of the tick: what the firmware reads and writes each
//! period. The drivers (encoders, IMU, state estimator, motor drives, bus
//! protocol) are the user's: implement these two traits for them and pass
//! them to the `tick` task's locals in `main.rs`.

use crate::dynamics::controller::{self, NU};
use crate::dynamics::{Real, NQ, NV};

/// One period's measured state, the input of `controller::step`.
pub struct Measurement {
    /// Contact-set index (`controller::set::*`), e.g. from foot switches.
    pub set: u16,
    /// Scheduling value (here the squat depth the gain table is indexed by).
    pub schedule: Real,
    /// Configuration, base first (position, then the unit quaternion x, y, z, w), then the joints.
    pub q: [Real; NQ],
    /// Generalized velocity, base twist first, then the joints.
    pub v: [Real; NV],
}

/// Reads the robot's state at the start of a tick.
pub trait Sensors {
    /// Fills `m` with this period's state. `false` means no valid reading
    /// (bus error, stale data): the tick then commands zero torque.
    fn read(&mut self, m: &mut Measurement) -> bool;
}

/// Sends the torques at the end of a tick.
pub trait Actuators {
    /// Commands `tau` (N·m or N, in `v` order after the base). All zeros
    /// on a safe torque off (non-finite input or output, sensor fault).
    fn write(&mut self, tau: &[Real; NU]);
}

/// A do-nothing sensor: reports the first gain-table entry's nominal pose
/// at rest, every tick. Lets the firmware build and run the real tick path
/// (lookup, K·x, saturation) without any hardware attached; replace it.
pub struct NominalPose;

impl Sensors for NominalPose {
    fn read(&mut self, m: &mut Measurement) -> bool {
        let Some(entry) = controller::TABLE.first() else {
            return false;
        };
        m.set = entry.set;
        m.schedule = entry.schedule;
        for (q, q0) in m.q.iter_mut().zip(entry.q0) {
            *q = *q0;
        }
        m.v = [0.0; NV];
        true
    }
}

/// A do-nothing actuator: drops the torques. Replace it.
pub struct NoActuators;

impl Actuators for NoActuators {
    fn write(&mut self, _tau: &[Real; NU]) {}
}
