//! SplitMix64: a tiny, seedable, deterministic generator (Steele, Lea & Flood 2014), so every
//! trial's random numbers depend only on the seed and the trial's index, not on thread timing.

/// The SplitMix64 generator.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// A generator for stream `stream` of `seed` (e.g. one per trial): the seed and the stream
    /// index are mixed so neighbouring streams are uncorrelated.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut g = Self::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        let s = g.next_u64();
        Self::new(s)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // Reference values of SplitMix64 seeded with 1234567 (from the C reference code).
        let mut g = SplitMix64::new(1234567);
        let expected: [u64; 3] = [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
        ];
        for e in expected {
            assert_eq!(g.next_u64(), e);
        }
    }

    #[test]
    fn uniform_draws_have_the_moments_of_a_uniform_distribution() {
        let mut g = SplitMix64::stream(7, 3);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| g.uniform(-1.0, 3.0)).collect();
        assert!(xs.iter().all(|x| (-1.0..3.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // U(-1, 3): mean 1, variance 16/12; standard errors ~0.008 and ~0.01
        assert!((mean - 1.0).abs() < 0.04, "mean {mean}");
        assert!((var - 16.0 / 12.0).abs() < 0.05, "variance {var}");
    }

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<u64> = {
            let mut g = SplitMix64::stream(1, 0);
            (0..4).map(|_| g.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut g = SplitMix64::stream(1, 1);
            (0..4).map(|_| g.next_u64()).collect()
        };
        let a2: Vec<u64> = {
            let mut g = SplitMix64::stream(1, 0);
            (0..4).map(|_| g.next_u64()).collect()
        };
        assert_ne!(a, b);
        assert_eq!(a, a2);
    }
}
