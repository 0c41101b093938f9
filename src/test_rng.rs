//! The unit tests' random numbers: a fixed-seed linear congruential generator (Numerical
//! Recipes' constants), so every test draws the same cases on every run and machine.

/// Uniform `f32` in `[0, 1)` with 24 random bits each, from `seed`.
pub fn uniform(seed: u32) -> impl FnMut() -> f32 {
    let mut s = seed;
    move || {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (s >> 8) as f32 / (1 << 24) as f32
    }
}
