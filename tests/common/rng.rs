//! The one pseudo-random generator of the integration tests: xorshift64* (Vigna, "An
//! experimental exploration of Marsaglia's xorshift generators, scrambled", ACM TOMS 42(4), 2016).
//! The state steps by `x ^= x >> 12; x ^= x << 25; x ^= x >> 27` (period 2⁶⁴ − 1 over the
//! non-zero states) and each output is `x · 0x2545F4914F6CDD1D`, whose high bits are the good
//! ones. Seeded and dependency-free, so a failing case reproduces from its seed.

/// A xorshift64* generator (module doc).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`, which must not be 0 (the one state xorshift never leaves);
    /// pass `seed | 1` for an arbitrary seed.
    pub fn new(seed: u64) -> Self {
        assert_ne!(seed, 0, "xorshift64* cannot start from 0");
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [0, 1): the top 53 bits over 2⁵³.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [0, 1): the top 24 bits over 2²⁴ (exact in f32).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [a, b): `a + (b − a) · u`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f64()
    }

    /// Uniform over 0, 1, …, n − 1 (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.f64() * n as f64) as usize).min(n - 1)
    }

    /// A point with each coordinate uniform in [a, b), drawn x, y, z in turn.
    pub fn point(&mut self, a: f64, b: f64) -> glam::Vec3 {
        glam::Vec3::new(
            self.range(a, b) as f32,
            self.range(a, b) as f32,
            self.range(a, b) as f32,
        )
    }
}
