//! SplitMix64: a small, well-mixed, seeded generator (Steele, Lea and Flood 2014), enough
//! where the only need is reproducibility: the tuning search, the randomised worlds and the
//! report's bootstrap. (`xtask`'s demonstration generator has its own copy: the xtask must
//! not depend on `bench`, which links MuJoCo.)

/// The generator's state.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn seeded(seed: u64) -> Rng {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi]` (exactly `lo` when the two are equal; one draw either way, so
    /// a zero-width range leaves the draws after it where they were).
    pub fn within(&mut self, [lo, hi]: [f64; 2]) -> f64 {
        let u = self.uniform();
        if hi > lo {
            lo + u * (hi - lo)
        } else {
            lo
        }
    }

    /// Uniform over `0..n` (`n` at least 1).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}
