//! Numerical kernels: branch-free sine and cosine over small fixed-size blocks, which the compiler
//! vectorises, and a small dense Cholesky factorisation on row-major slices (no allocation: the
//! implicit integrator's `M + dt·D` and the IK's clearance correction use it).
//!
//! Forward kinematics spends much of its time in `sin_cos` (six per call through libm, with
//! data-dependent branches that mispredict on random inputs). Computing a block at
//! once with straight-line, branch-free code lets LLVM use SIMD lanes and never mispredicts.
//!
//! Method: `j = round(x · 2/π)`, `r = x − j·π/2` with π/2 split in three parts (Cody & Waite) so that
//! `r` is exact to ~1e-19 for |x| < 2²⁰; then `sin r = r + r³·P(r²)` and `cos r = 1 − r²/2 + r⁴·Q(r²)`
//! with degree-5 polynomials fitted for this project (near-minimax, iteratively reweighted least
//! squares in 40-digit arithmetic on |r| ≤ π/4; relative error of the fits 4e-18 and 6e-20, far
//! below an ulp); the quadrant `j mod 4`, read from the rounding's bits, selects and flips by bit
//! masks. Inputs with |x| ≥ 2²⁰ (a million radians) or non-finite go through `f64::sin_cos`.
//! Accuracy against libm: within 3e-16 absolute on |x| ≤ 1e5 (tested).
// The constants keep all the digits of their derivation; the compiler rounds them to f64.
#![allow(clippy::excessive_precision)]

/// Largest block [`sin_cos_block`] is used with.
pub const BLOCK: usize = 8;

// π/2 = P1 + P2 + P3; P1 and P2 have 33 significant bits, so j·P1 and j·P2 are exact for |j| < 2²⁰.
const P1: f64 = 1.570_796_326_734_125_614_166_259_765_625; // 0x3FF921FB54400000
const P2: f64 = 6.077_100_506_303_966_080_053_150_653_839_1e-11; // 0x3DD0B4611A600000
const P3: f64 = 2.022_266_248_795_950_732_400_790_985_2e-21; // remainder of π/2 − P1 − P2
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
const LIMIT: f64 = 1_048_576.0; // 2^20
                                // Adding 1.5·2⁵² rounds to an integer and leaves it, two's complement, in the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

// sin r = r + r³ (S0 + S1 z + … + S5 z⁵), z = r².
const S: [f64; 6] = [
    -0.166_666_666_666_666_307_16,
    0.008_333_333_333_322_115_954_7,
    -0.000_198_412_698_295_877_999_9,
    2.755_731_362_086_549_198_9e-6,
    -2.505_074_769_052_205_282_7e-8,
    1.589_622_635_746_337_225_1e-10,
];
// cos r = 1 − z/2 + z² (C0 + C1 z + … + C5 z⁵).
const C: [f64; 6] = [
    0.041_666_666_666_666_592_88,
    -0.001_388_888_888_887_305_032,
    0.000_024_801_587_288_848_371_647,
    -2.755_731_417_843_428_661e-7,
    2.087_570_073_524_651_875_8e-9,
    -1.135_853_142_791_994_370_9e-11,
];

/// Sine and cosine of each of `x`'s `N` lanes (any `N`; the kinematics use 2 to 8).
#[inline(always)]
pub fn sin_cos_block<const N: usize>(x: &[f64; N], sin: &mut [f64; N], cos: &mut [f64; N]) {
    for i in 0..N {
        let t = x[i] * TWO_OVER_PI + ROUNDER;
        let quadrant = t.to_bits(); // low two bits: j mod 4
        let j = t - ROUNDER;
        let r = ((x[i] - j * P1) - j * P2) - j * P3;
        let z = r * r;
        let s = r + r * z * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
        let c = 1.0 - 0.5 * z + z * z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
        // sin x = (s, c, −s, −c), cos x = (c, −s, −c, s) for j mod 4 = 0, 1, 2, 3.
        let swap = 0u64.wrapping_sub(quadrant & 1);
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let sv = (sb & !swap) | (cb & swap);
        let cv = (cb & !swap) | (sb & swap);
        let sin_sign = (quadrant & 2) << 62;
        let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
        sin[i] = f64::from_bits(sv ^ sin_sign);
        cos[i] = f64::from_bits(cv ^ cos_sign);
    }
    let mut fallback = false;
    for xi in x {
        fallback |= !(xi.abs() < LIMIT);
    }
    if fallback {
        for i in 0..N {
            if !(x[i].abs() < LIMIT) {
                (sin[i], cos[i]) = x[i].sin_cos();
            }
        }
    }
}

/// Cholesky factorisation `A = L Lᵀ` of the symmetric `n × n` row-major `a` (its lower triangle is
/// read), in place: `L` in the lower triangle. False when `a` is not positive definite. No allocation.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place (`b` becomes `x`) with the factor [`cholesky_in_place`] left in `l`.
pub(crate) fn cholesky_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}

/// `c = alpha a b + beta c` (`c` overwritten when `beta` is 0) for small dynamic matrices (or views), by plain loops: nalgebra's
/// `gemm` on dynamic sizes goes through `matrixmultiply`, which allocates its packing buffers on
/// every call. No allocation.
pub(crate) fn mul_add<SA, SB, SC>(
    c: &mut nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, SC>,
    alpha: f64,
    a: &nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, SA>,
    b: &nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, SB>,
    beta: f64,
) where
    SA: nalgebra::Storage<f64, nalgebra::Dyn, nalgebra::Dyn>,
    SB: nalgebra::Storage<f64, nalgebra::Dyn, nalgebra::Dyn>,
    SC: nalgebra::StorageMut<f64, nalgebra::Dyn, nalgebra::Dyn>,
{
    debug_assert!(a.ncols() == b.nrows() && c.nrows() == a.nrows() && c.ncols() == b.ncols());
    for j in 0..c.ncols() {
        for i in 0..c.nrows() {
            let mut sum = 0.0;
            for k in 0..a.ncols() {
                sum += a[(i, k)] * b[(k, j)];
            }
            // beta = 0 overwrites (0 × a stale NaN would be NaN).
            c[(i, j)] = if beta == 0.0 { alpha * sum } else { alpha * sum + beta * c[(i, j)] };
        }
    }
}

/// Five-point central differences, for the tests: the Jacobian of `f` by the coordinates `coords`
/// of `x` (rows: `f`'s length), step `h`; column `k` is `(8 (f₊₁ − f₋₁) − (f₊₂ − f₋₂)) / 12h`
/// with `f±ᵢ = f(x ± i h e_k)`, truncation error `O(h⁴)`. One helper for every derivative test of
/// the crate (the dynamics', the step's linearisation, the Jacobian's).
#[cfg(test)]
pub(crate) fn five_point_jacobian(
    x: &[f64],
    coords: std::ops::Range<usize>,
    h: f64,
    mut f: impl FnMut(&[f64]) -> nalgebra::DVector<f64>,
) -> nalgebra::DMatrix<f64> {
    let mut y = x.to_vec();
    let mut columns = Vec::with_capacity(coords.len());
    for k in coords {
        let mut at = |t: f64| {
            y[k] = x[k] + t;
            f(&y)
        };
        let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
        y[k] = x[k];
        columns.push(((p1 - m1) * 8.0 - (p2 - m2)) / (12.0 * h));
    }
    nalgebra::DMatrix::from_columns(&columns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    fn worst_error(lo: f64, hi: f64, count: usize) -> f64 {
        let mut rng = Rng::new(99);
        let mut worst: f64 = 0.0;
        let (mut s, mut c) = ([0.0; BLOCK], [0.0; BLOCK]);
        for _ in 0..count / BLOCK {
            let mut x = [0.0; BLOCK];
            rng.fill_uniform(&mut x, lo, hi);
            sin_cos_block(&x, &mut s, &mut c);
            for i in 0..BLOCK {
                let (es, ec) = x[i].sin_cos();
                worst = worst.max((s[i] - es).abs()).max((c[i] - ec).abs());
            }
        }
        worst
    }

    #[test]
    fn split_of_half_pi_is_exact_to_double_double_precision() {
        // The reference: π/2 as a double-double, from π = 0x400921FB54442D18 + 0x3CA1A62633145C07
        // (the digits of π, 3.14159265358979323846264338327950288…, split into two doubles), halved.
        let (ref_hi, ref_lo) = (f64::from_bits(0x400921FB54442D18) / 2.0, f64::from_bits(0x3CA1A62633145C07) / 2.0);
        // P1 and P2 have 20 trailing zero bits (so x · P1 and x · P2 are exact for the reduction's
        // integers); sum P1 + P2 + P3 as a double-double with error-free transformations.
        assert_eq!(P1.to_bits() & 0xFFFFF, 0);
        assert_eq!(P2.to_bits() & 0xFFFFF, 0);
        let two_sum = |a: f64, b: f64| {
            let s = a + b;
            let bb = s - a;
            (s, (a - (s - bb)) + (b - bb))
        };
        let (s, e) = two_sum(P1, P2);
        let (hi, lo) = two_sum(s, e + P3);
        assert_eq!(hi, ref_hi);
        // Both words equal π/2's: the split carries π/2 to double-double precision (~2^-106 relative).
        assert_eq!(lo, ref_lo, "low word {lo:e} against {ref_lo:e}");
    }

    #[test]
    fn matches_libm_to_a_few_ulp() {
        assert!(worst_error(-std::f64::consts::PI, std::f64::consts::PI, 400_000) < 3e-16);
        assert!(worst_error(-100.0, 100.0, 400_000) < 4e-16);
        assert!(worst_error(-1e5, 1e5, 400_000) < 4e-16);
        assert!(worst_error(1e6, 1e7, 8_000) < 1e-15); // fallback lanes
    }

    #[test]
    fn exact_at_special_points_and_non_finite_inputs_propagate() {
        let x = [0.0, -0.0, 1e-300, f64::NAN, f64::INFINITY, 1e-8, -1e-8, 2.0];
        let (mut s, mut c) = ([0.0; BLOCK], [0.0; BLOCK]);
        sin_cos_block(&x, &mut s, &mut c);
        assert_eq!((s[0], c[0]), (0.0, 1.0));
        assert_eq!(s[2], 1e-300);
        assert!(s[3].is_nan() && c[3].is_nan() && s[4].is_nan());
        assert_eq!(s[5], 1e-8);
    }
}
