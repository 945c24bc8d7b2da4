//! What the modules of this binary share beyond the test kit.

/// xorshift64 ([`footstrike_testkit::random::xorshift`]) with the draws these tests use.
pub struct Rng(pub u64);

impl Rng {
    pub fn bits(&mut self) -> u64 {
        footstrike_testkit::random::xorshift(&mut self.0)
    }
    pub fn unit(&mut self) -> f64 {
        (self.bits() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.bits() % n
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}
