//! Reproducible pseudo-random numbers for tests and benches, without a dependency: xorshift64
//! (Marsaglia's shifts 13, 7, 17), so a test's inputs are the same on every run and machine.

/// The next state of xorshift64 after `state` (never 0 for a nonzero seed), stored back.
pub fn xorshift(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

/// Numbers in `[0, 1)` from xorshift64 seeded with `seed` (nonzero): the top 53 bits of each
/// state over `2^53`.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || (xorshift(&mut state) >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sequence_is_marsaglias_xorshift64_in_the_unit_interval() {
        let mut s = 1u64;
        // Marsaglia (2003), xorshift64 with (13, 7, 17), from 1.
        assert_eq!(xorshift(&mut s), 1_082_269_761);
        assert_eq!(s, 1_082_269_761);
        let mut u = uniform(0x2545_F491_4F6C_DD1D);
        for _ in 0..10_000 {
            let x = u();
            assert!((0.0..1.0).contains(&x), "{x}");
        }
    }
}
