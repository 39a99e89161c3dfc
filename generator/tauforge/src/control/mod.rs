//! Whole-body LQR design (Mason, Righetti & Schaal 2014, "Full Dynamics
//! LQR Control of a Humanoid Robot: An Experimental Study on Balancing and
//! Squatting", eqs. (8)–(27)).
//!
//! The robot's constraint-consistent dynamics, linearized about a pose,
//! give `ẋ = Ax + Bu` (eq. (12)/(14)). Because of the contact constraints
//! the pair has uncontrollable modes at zero, so the design first extracts
//! the controllable part (`tauforge_linalg::realization`), then solves the
//! algebraic Riccati equation, giving the gain `K` of `τ = τ₀ − Kx`
//! (eq. (16)). The generic linear algebra lives in [`tauforge_linalg`];
//! this module holds what is specific to the robot. One algorithm per file:
//!
//! | file | algorithm |
//! | --- | --- |
//! | [`linearize`] | nominal pose, feed-forward `τ₀`, eq. (8)–(12) by central differences, projection eq. (13)–(14) |
//! | [`nominal`] | nominal pose with every contact flat: anchor placement + damped Gauss–Newton IK of the other legs |
//! | [`cop`] | centre of pressure of each flat contact from the static wrench, support-polygon check |
//! | [`costs`] | task-space cost `TᵀQ̂T` (eqs. (17)–(18)) and the LQR-momentum cost (eqs. (19)–(27)) |
//! | [`wrench`] | linearized contact wrench `Δf_c ≈ Cx + Du` and the cost on the sole moments / tangential forces (`Q += CᵀWC`, `R += DᵀWD`, cross term `N`) |
//! | [`design`] | the whole-body pipeline: linearize, project, realize, LQR |
//! | [`resolved`] | the design's inputs: contacts, contact sets and poses resolved against the model |
//! | [`schedule`] | one design per pose: the gain schedule |
//! | [`law`] | the control law on the host (the emitted crate's, through `tauforge-runtime`) |
//!
//! No function panics on bad input; all return errors.

pub mod cop;
pub mod costs;
pub mod design;
pub mod law;
pub mod linearize;
pub mod nominal;
pub mod resolved;
pub mod schedule;
pub mod wrench;

pub use tauforge_linalg::LinalgError;
