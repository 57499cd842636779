//! A small, seeded pseudo-random generator (xoshiro256++ seeded by SplitMix64).
//!
//! bravo7 uses it wherever reproducibility matters: random test states, benchmark inputs and the
//! starts of `ik::solve_all`; the IK restarts hash their target with its SplitMix64. It is fast,
//! allocation-free and deterministic for a given seed on every platform; it is not for
//! cryptography.

/// SplitMix64's increment, 2⁶⁴ / φ rounded to odd.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The output of SplitMix64 (Steele, Lea & Flood, 2014) whose state was `z` before the step: `z`
/// advanced by the golden gamma, then mixed. Successive outputs come from states `z`, `z + γ`,
/// `z + 2γ`, ...; applied to `h ^ word` it also hashes a stream of words (the IK restarts hash
/// their target this way).
pub(crate) fn splitmix64(z: u64) -> u64 {
    let mut z = z.wrapping_add(GOLDEN_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256++ generator (Blackman & Vigna, 2019).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose whole sequence is determined by `seed`.
    pub fn new(seed: u64) -> Self {
        // SplitMix64 spreads the seed over the 256-bit state (never all zero).
        let mut x = seed;
        let mut next = || {
            let z = splitmix64(x);
            x = x.wrapping_add(GOLDEN_GAMMA);
            z
        };
        Rng { s: [next(), next(), next(), next()] }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Fills `out` with values uniform in `[lo, hi)`.
    pub fn fill_uniform(&mut self, out: &mut [f64], lo: f64, hi: f64) {
        for v in out {
            *v = self.uniform(lo, hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_and_values_in_range() {
        let (mut a, mut b, mut c) = (Rng::new(7), Rng::new(7), Rng::new(8));
        let mut differs = false;
        for _ in 0..1000 {
            let x = a.uniform(-2.0, 3.0);
            assert_eq!(x, b.uniform(-2.0, 3.0));
            assert!((-2.0..3.0).contains(&x));
            differs |= x != c.uniform(-2.0, 3.0);
        }
        assert!(differs);
    }

    /// SplitMix64 from seed 1234567, against the published sequence (the Rosetta Code task
    /// "Pseudo-random numbers/Splitmix64"), not against this code's own output.
    #[test]
    fn splitmix64_matches_the_published_sequence() {
        let expected = [6457827717110365317, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821];
        let mut x: u64 = 1234567;
        for e in expected {
            assert_eq!(splitmix64(x), e);
            x = x.wrapping_add(GOLDEN_GAMMA);
        }
    }

    #[test]
    fn mean_and_variance_of_unit_uniform() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = r.next_f64();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "variance {var}");
    }
}
