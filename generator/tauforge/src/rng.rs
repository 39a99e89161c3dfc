//! The one seeded pseudo-random generator of the generator side:
//! SplitMix64 (Steele, Lea & Flood 2014), with the uniform and Gaussian
//! draws its users need, so no crate needs a `rand` dependency for them.
//!
//! Users: the random loads of [`crate::reduce::stiffness`], the sensor
//! noise of `tauforge-sim`'s integrator and the synthetic robots, trials
//! and logs of `tauforge-identify`. Their results (identification figures,
//! simulated noise, the stiffness fit) depend on the exact sequences, so
//! every draw here is the arithmetic those crates had, operation for
//! operation; the unit test pins them to outputs of the former copies.
//!
//! It lives here rather than in `tauforge-runtime` because the Gaussian
//! draws use `std`'s `ln`, `sin` and `cos` (as the former copies did; the
//! runtime is `no_std` and takes its transcendentals from `libm`, which can
//! differ by an ulp). Not the same generator as the board-run inputs
//! (`targets/inputs.rs`, Marsaglia's xorshift64) or the emitted crates'
//! test states (xorshift64*), which have their own pinned sequences.

/// The SplitMix64 increment γ (2⁶⁴/φ, odd).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// 2⁵³ as `f64`: a 53-bit integer divided by it is exactly in `[0, 1)`.
const TWO_POW_53: f64 = (1u64 << 53) as f64;

/// SplitMix64: a 64-bit state advanced by γ and hashed.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator of `seed`, with the state `seed ^ γ` (the convention
    /// of the synthetic identification data).
    pub const fn new(seed: u64) -> Self {
        SplitMix64(seed ^ GAMMA)
    }

    /// The generator whose state is `state` itself (as the reduction's
    /// stiffness fit and the simulator's noise seed it).
    pub const fn from_state(state: u64) -> Self {
        SplitMix64(state)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GAMMA);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`: `lo + (hi − lo)·u` with `u` the top 53 bits
    /// over 2⁵³. (`uniform(-1.0, 1.0)` is `2u − 1` bit for bit: `2u` is
    /// exact and IEEE addition commutes.)
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / TWO_POW_53;
        lo + (hi - lo) * u
    }

    /// Uniform in the open interval `(0, 1)`: the top 53 bits plus ½, over
    /// 2⁵³ (never 0, so its logarithm is finite).
    pub fn unit_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / TWO_POW_53
    }

    /// One standard normal from two uniform draws (Box–Muller, cosine
    /// branch only): `√(−2 ln u₁)·cos(2π u₂)`, `u₁` in `[2⁻¹⁰²², 1)`.
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform(f64::MIN_POSITIVE, 1.0);
        let u2 = self.uniform(0.0, 1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }

    /// Two independent standard normals from two [`unit_open`](Self::unit_open)
    /// draws (Box–Muller, both branches): `(r·cos θ, r·sin θ)` with
    /// `r = √(−2 ln u₁)`, `θ = 2π u₂`.
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let (u1, u2) = (self.unit_open(), self.unit_open());
        let r = (-2.0 * u1.ln()).sqrt();
        let th = 2.0 * core::f64::consts::PI * u2;
        (r * th.cos(), r * th.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::SplitMix64;

    fn bits(xs: impl IntoIterator<Item = f64>) -> Vec<u64> {
        xs.into_iter().map(f64::to_bits).collect()
    }

    /// The outputs below were printed by the three former copies (in
    /// tauforge-identify's `synthetic`, `reduce::stiffness` and
    /// tauforge-sim's integrator), run before they were deleted.
    #[test]
    fn sequences_are_those_of_the_former_copies() {
        // identify: `SplitMix::new(7)`: raw bits, uniform in [1.2, 1.8), normals.
        let mut g = SplitMix64::new(7);
        let raw = [0xEC779C3693F88501, 0xFED9EEB4936DE39D, 0x6F9FB04B092BD30A];
        assert_eq!((0..3).map(|_| g.next_u64()).collect::<Vec<_>>(), raw);
        let mut g = SplitMix64::new(7);
        let uniform = [0x3FFC11490ED8BFB8, 0x3FFCC1C5C05F20EC, 0x3FF762C9CF9D24D8];
        assert_eq!(bits((0..3).map(|_| g.uniform(1.2, 1.8))), uniform);
        let mut g = SplitMix64::new(7);
        let normal = [
            0x3FD97D0F764687EA,
            0x3FE882914AF36FBB,
            0xC004CBCB593E1FED,
            0xBFCBACD89DF9149F,
        ];
        assert_eq!(bits((0..4).map(|_| g.normal())), normal);
        // reduce::stiffness: `SplitMix(1)`, `next()` uniform in [−1, 1).
        let mut g = SplitMix64::from_state(1);
        let signed = [
            0x3FC10A2DEC890258,
            0x3FDF75C6D0B2C774,
            0x3FEE24E8BBBECC94,
            0xBFBC7CF2DE237A70,
        ];
        assert_eq!(bits((0..4).map(|_| g.uniform(-1.0, 1.0))), signed);
        // sim: `Rng(42, None)`, `normal()` returning the cosine branch and
        // then the cached sine branch.
        let mut g = SplitMix64::from_state(42);
        let mut sim = Vec::new();
        while sim.len() < 5 {
            let (c, s) = g.normal_pair();
            sim.extend([c, s]);
        }
        let pairs = [
            0x3FDA8AC4B546F505,
            0x3FE4E2C3BAFB6393,
            0xBFEC8A54F4E91A80,
            0x3FF53AB5D4785913,
            0x3FFBAC69CD4142C4,
        ];
        assert_eq!(bits(sim.into_iter().take(5)), pairs);
    }

    /// 10,000 rounds of every draw kind, folded into one FNV-1a digest that
    /// the former copies printed for the same interleaving.
    #[test]
    fn long_sequences_are_those_of_the_former_copies() {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: f64| h = (h ^ x.to_bits()).wrapping_mul(0x0100_0000_01b3);
        let (mut a, mut b, mut c) = (SplitMix64::new(3), SplitMix64::from_state(3), SplitMix64::from_state(3));
        let mut spare = None;
        for _ in 0..10_000 {
            eat(a.uniform(-0.25, 0.75));
            eat(a.normal());
            eat(b.uniform(-1.0, 1.0));
            let n = match spare.take() {
                Some(x) => x,
                None => {
                    let (x, y) = c.normal_pair();
                    spare = Some(y);
                    x
                }
            };
            eat(n);
        }
        assert_eq!(h, 0x0CC8D8E2430F33A3);
    }
}
