//! [`SeededRng`]: SplitMix64 with per-trial streams and uniform draws.

use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng as _, SeedableRng as _};

/// A seedable, deterministic generator: SplitMix64 (Steele, Lea & Flood 2014; `rand_xoshiro`'s),
/// so every trial's random numbers depend only on the seed and the trial's index, not on thread
/// timing. The sequence is the reference one (see the tests), so the figures of
/// `docs/results.md` and of the tests drawn with it are reproducible.
#[derive(Debug, Clone)]
pub struct SeededRng(SplitMix64);

impl SeededRng {
    /// A generator seeded with `seed` (SplitMix64's state is the seed itself).
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64::seed_from_u64(seed))
    }

    /// A generator for stream `stream` of `seed` (e.g. one per trial): the seed and the stream
    /// index are mixed, and the first output of that mix seeds the stream, so neighbouring
    /// streams are uncorrelated.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut g = Self::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        Self::new(g.next_u64())
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1): the top 53 bits of [`next_u64`](Self::next_u64) over 2⁵³.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi): `lo + (hi − lo)·u` with u from [`next_f64`](Self::next_f64).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform in 0..n (n ≥ 1; n = 0 is taken as 1), by `next_u64() % n`: the modulo bias,
    /// below n/2⁶⁴, does not matter for test data.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // SplitMix64 seeded with 1234567, from the authors' C reference code (splitmix64.c).
        let mut g = SeededRng::new(1234567);
        for e in [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
        ] {
            assert_eq!(g.next_u64(), e);
        }
    }

    #[test]
    fn the_first_draws_of_streams_are_pinned() {
        // The streams seed docs/results.md's trials (seed ^ stream·0xD1B54A32D192ED03, then the
        // first output as the stream's seed): values from an independent Python SplitMix64.
        let mut g = SeededRng::stream(7, 3);
        for e in [
            15279880449357748040u64,
            2306056970584711772,
            14679405529615250791,
        ] {
            assert_eq!(g.next_u64(), e);
        }
        let mut g = SeededRng::stream(2026, (2 << 32) | 17);
        for e in [9813457426652432771u64, 7774253474436958651] {
            assert_eq!(g.next_u64(), e);
        }
    }

    #[test]
    fn uniform_draws_have_the_moments_of_a_uniform_distribution() {
        let mut g = SeededRng::stream(7, 3);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| g.uniform(-1.0, 3.0)).collect();
        assert!(xs.iter().all(|x| (-1.0..3.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // U(−1, 3): mean 1, variance 16/12; standard errors ~0.008 and ~0.01.
        assert!((mean - 1.0).abs() < 0.04, "mean {mean}");
        assert!((var - 16.0 / 12.0).abs() < 0.05, "variance {var}");
    }

    #[test]
    fn below_covers_its_range_evenly() {
        let mut g = SeededRng::new(11);
        let mut counts = [0usize; 5];
        for _ in 0..10_000 {
            counts[g.below(5)] += 1;
        }
        // 2000 expected per bin, standard deviation 40.
        assert!(
            counts.iter().all(|&c| (1800..2200).contains(&c)),
            "{counts:?}"
        );
        assert_eq!(g.below(0), 0);
    }

    #[test]
    fn streams_differ_and_repeat() {
        let draw = |seed, stream| {
            let mut g = SeededRng::stream(seed, stream);
            (0..4).map(|_| g.next_u64()).collect::<Vec<_>>()
        };
        assert_ne!(draw(1, 0), draw(1, 1));
        assert_eq!(draw(1, 0), draw(1, 0));
    }
}
