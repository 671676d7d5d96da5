//! Seeded random numbers, the same on every platform: the draws (uniform,
//! chance, index, normal) written once over a stream of 64-bit words.
//! `mechlab generate` draws its scenes from [`SplitMix64`] (the tests their
//! samples too), the encoder noise of `[sensing]` from [`Pcg32`]; both streams
//! are fixed by the scenes and results they made. A crate of its own, without
//! dependencies: the simulator, the studies and the controller's tests share it.

/// 2^53: a draw's 53 random bits make an f64 in [0, 1) exactly.
const TWO_TO_53: f64 = (1u64 << 53) as f64;

/// A source of random 64-bit words and the draws over them.
pub trait Random {
    fn next_u64(&mut self) -> u64;

    /// Uniform in [0, 1), 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / TWO_TO_53
    }

    /// Uniform in (0, 1], 53 bits: a draw whose logarithm is finite.
    fn unit_above_zero(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / TWO_TO_53
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// True with probability `p`.
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// One of `n` choices, uniformly.
    fn index(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }

    /// Standard normal (Box-Muller, one of the pair).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.unit_above_zero(), self.unit_above_zero());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// SplitMix64 (Steele, Lea and Flood): a 64-bit counter, each word a mix of it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(state: u64) -> SplitMix64 {
        SplitMix64 { state }
    }

    /// Stream `index` of `seed`: streams of one seed start far apart.
    pub fn stream(seed: u64, index: u64) -> SplitMix64 {
        let base = SplitMix64::new(seed).next_u64();
        SplitMix64::new(base ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03))
    }

    /// The counter: [`SplitMix64::new`] of it continues the stream.
    pub fn state(&self) -> u64 {
        self.state
    }
}

impl Random for SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// PCG32 (O'Neill): XSH-RR output of a 64-bit linear congruential state; a
/// word is two outputs, the first in the high half.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcg32 {
    state: u64,
    increment: u64,
}

impl Pcg32 {
    const MULTIPLIER: u64 = 6_364_136_223_846_793_005;

    /// The reference seeding (`pcg32_srandom`): stream `stream` from state `seed`.
    pub fn new(seed: u64, stream: u64) -> Pcg32 {
        let mut rng = Pcg32 {
            state: 0,
            increment: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MULTIPLIER).wrapping_add(self.increment);
        let shifted = (((old >> 18) ^ old) >> 27) as u32;
        shifted.rotate_right((old >> 59) as u32)
    }
}

impl Random for Pcg32 {
    fn next_u64(&mut self) -> u64 {
        (u64::from(self.next_u32()) << 32) | u64::from(self.next_u32())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_streams_are_the_published_ones() {
        // SplitMix64 of seed 0 and PCG32's demo stream (pcg32_srandom(42, 54)).
        let mut mix = SplitMix64::new(0);
        assert_eq!(mix.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(mix.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let mut pcg = Pcg32::new(42, 54);
        let first: Vec<u32> = (0..3).map(|_| pcg.next_u32()).collect();
        assert_eq!(first, [0xa15c_02b7, 0x7b47_f409, 0xba1d_3330]);
    }

    #[test]
    fn draws_stay_in_their_ranges() {
        let mut rng = SplitMix64::stream(5, 3);
        for _ in 0..10_000 {
            let u = rng.uniform(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&u));
            assert!(rng.index(7) < 7);
            let above = rng.unit_above_zero();
            assert!(above > 0.0 && above <= 1.0);
            assert!(rng.normal().is_finite());
        }
        let mut resumed = SplitMix64::new(rng.state());
        assert_eq!(resumed.next_u64(), rng.next_u64());
    }
}
