//! GJK (Gilbert–Johnson–Keerthi) on the Minkowski difference `D = B − A` of two convex cores:
//! the point of `D` nearest the origin is `b − a` for the closest pair `(a, b)`.
//!
//! For polytopes (box, segment) it ends exactly, when the new support point is already in the
//! simplex; for curved cores (cylinder) it stops when the gap between the upper bound `|v|` and
//! the lower bound `v·w / |v|` of the distance is at most [`GJK_TOLERANCE`].

use nalgebra::{Matrix3, Vector3};

use super::closed::CoreResult;
use super::shape::Core;

/// The largest gap between GJK's upper and lower bounds of a separation distance at its end, m.
pub const GJK_TOLERANCE: f64 = 1e-12;
/// Below this distance, m, the cores are treated as touching or overlapping and EPA takes over.
pub(crate) const OVERLAP: f64 = 1e-13;
/// A tetrahedron whose vertex is within this fraction of its size of the opposite face is flat.
pub(crate) const FLAT: f64 = 1e-9;
/// Iterations before GJK gives its best estimate (never reached in the tests: curved pairs need
/// a few tens).
const MAX_ITERATIONS: usize = 128;

/// A point of `D` and the points of `A` and `B` whose difference it is.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Vertex {
    pub w: Vector3<f64>,
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
}

/// The Minkowski difference `B − A`: `A` at the origin of the working frame, `B` at `rot`, `t`,
/// with `B` inflated by a ball of radius `inflate` (0 for the shapes themselves).
pub(crate) struct Difference<'c> {
    pub a: &'c Core,
    pub b: &'c Core,
    pub rot: Matrix3<f64>,
    pub t: Vector3<f64>,
    pub inflate: f64,
}

impl Difference<'_> {
    /// The support point of `D` along `d`: `s_B(d) − s_A(−d)`.
    #[inline]
    pub(crate) fn support(&self, d: &Vector3<f64>) -> Vertex {
        let a = self.a.support(&-d);
        let mut b = self.rot * self.b.support(&self.rot.tr_mul(d)) + self.t;
        if self.inflate > 0.0 {
            let len = d.norm();
            if len > 0.0 {
                b += (self.inflate / len) * d;
            }
        }
        Vertex { w: b - a, a, b }
    }
}

/// Up to four vertices and the barycentric weights of the current closest point.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Simplex {
    pub v: [Vertex; 4],
    pub weights: [f64; 4],
    pub n: usize,
}

impl Simplex {
    pub(crate) fn point(&self) -> Vector3<f64> {
        (0..self.n).fold(Vector3::zeros(), |acc, k| acc + self.weights[k] * self.v[k].w)
    }

    /// Keeps the vertices `keep` (indices into the current ones) with their weights.
    fn reduce(&mut self, keep: &[usize], weights: &[f64]) {
        let old = self.v;
        for (k, (&i, &w)) in keep.iter().zip(weights).enumerate() {
            self.v[k] = old[i];
            self.weights[k] = w;
        }
        self.n = keep.len();
    }
}

/// What GJK found.
// Returned by value once per query and never stored: boxing the simplex would allocate.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Gjk {
    /// Separated cores: the closest pair, in the working frame.
    Separated(CoreResult),
    /// Touching or overlapping cores: the last simplex (its hull holds the origin, to
    /// [`OVERLAP`]), for EPA.
    Overlap(Simplex),
}

/// The nearest point of the segment `ab` to the origin, as a sub-simplex and weights.
fn closest_segment(s: &mut Simplex, i: usize, j: usize) {
    let (a, b) = (s.v[i].w, s.v[j].w);
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { (-a.dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    if t <= 0.0 {
        s.reduce(&[i], &[1.0]);
    } else if t >= 1.0 {
        s.reduce(&[j], &[1.0]);
    } else {
        s.reduce(&[i, j], &[1.0 - t, t]);
    }
}

/// The nearest point of the triangle `ijk` to the origin (Ericson's Voronoi regions, §5.1.5).
pub(crate) fn closest_triangle(s: &mut Simplex, i: usize, j: usize, k: usize) {
    let (a, b, c) = (s.v[i].w, s.v[j].w, s.v[k].w);
    let ab = b - a;
    let ac = c - a;
    let d1 = -ab.dot(&a);
    let d2 = -ac.dot(&a);
    if d1 <= 0.0 && d2 <= 0.0 {
        return s.reduce(&[i], &[1.0]);
    }
    let d3 = -ab.dot(&b);
    let d4 = -ac.dot(&b);
    if d3 >= 0.0 && d4 <= d3 {
        return s.reduce(&[j], &[1.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return s.reduce(&[i, j], &[1.0 - t, t]);
    }
    let d5 = -ab.dot(&c);
    let d6 = -ac.dot(&c);
    if d6 >= 0.0 && d5 <= d6 {
        return s.reduce(&[k], &[1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return s.reduce(&[i, k], &[1.0 - t, t]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return s.reduce(&[j, k], &[1.0 - t, t]);
    }
    let sum = va + vb + vc;
    if !(sum > 0.0) {
        // A flat triangle (collinear vertices): the best of its edges.
        return best_of_edges(s, &[(i, j), (i, k), (j, k)]);
    }
    let (v, w) = (vb / sum, vc / sum);
    s.reduce(&[i, j, k], &[1.0 - v - w, v, w]);
}

/// The best of several edges of a degenerate simplex.
fn best_of_edges(s: &mut Simplex, edges: &[(usize, usize)]) {
    let original = *s;
    let mut best: Option<(f64, Simplex)> = None;
    for &(i, j) in edges {
        let mut trial = original;
        closest_segment(&mut trial, i, j);
        let d = trial.point().norm_squared();
        if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
            best = Some((d, trial));
        }
    }
    if let Some((_, b)) = best {
        *s = b;
    }
}

/// The nearest point of the tetrahedron to the origin; `true` when the origin is inside.
fn closest_tetrahedron(s: &mut Simplex) -> bool {
    let w = [s.v[0].w, s.v[1].w, s.v[2].w, s.v[3].w];
    // Each face with the vertex opposite it.
    const FACES: [(usize, usize, usize, usize); 4] = [(0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0)];
    let original = *s;
    let mut best: Option<(f64, Simplex)> = None;
    let scale = (1..4).map(|k| (w[k] - w[0]).norm()).fold(0.0, f64::max);
    for (i, j, k, o) in FACES {
        let n = (w[j] - w[i]).cross(&(w[k] - w[i]));
        let origin_side = -w[i].dot(&n);
        let other_side = (w[o] - w[i]).dot(&n);
        // A flat tetrahedron (a vertex within rounding of the opposite face's plane) has no
        // inside that its signs could tell: every face is then tried.
        let flat = other_side.abs() <= FLAT * scale * n.norm();
        let outside = flat || origin_side * other_side < 0.0;
        if outside {
            let mut trial = original;
            closest_triangle(&mut trial, i, j, k);
            let d = trial.point().norm_squared();
            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, trial));
            }
        }
    }
    match best {
        Some((_, b)) => {
            *s = b;
            false
        }
        None => true,
    }
}

/// Runs GJK on `diff`.
pub(crate) fn gjk(diff: &Difference<'_>) -> Gjk {
    let start = if diff.t.norm_squared() > 0.0 { -diff.t } else { Vector3::x() };
    let mut s = Simplex::default();
    s.v[0] = diff.support(&start);
    s.weights[0] = 1.0;
    s.n = 1;
    let mut v = s.v[0].w;
    let mut best = s;
    for _ in 0..MAX_ITERATIONS {
        let vv = v.norm_squared();
        if vv <= OVERLAP * OVERLAP {
            return Gjk::Overlap(s);
        }
        let new = diff.support(&-v);
        // |v| is an upper bound of the distance, v·w / |v| a lower bound.
        let gap = vv - v.dot(&new.w);
        let repeated = (0..s.n).any(|k| s.v[k].w == new.w);
        if gap <= GJK_TOLERANCE * vv.sqrt() || repeated {
            break;
        }
        s.v[s.n] = new;
        s.weights[s.n] = 0.0;
        s.n += 1;
        let inside = match s.n {
            2 => {
                closest_segment(&mut s, 0, 1);
                false
            }
            3 => {
                closest_triangle(&mut s, 0, 1, 2);
                false
            }
            _ => closest_tetrahedron(&mut s),
        };
        if inside {
            return Gjk::Overlap(s);
        }
        let next = s.point();
        if next.norm_squared() >= vv {
            // No progress (rounding): the previous simplex is the answer.
            s = best;
            break;
        }
        v = next;
        best = s;
    }
    if s.point().norm_squared() <= OVERLAP * OVERLAP {
        return Gjk::Overlap(s);
    }
    let (pa, pb) =
        (0..s.n).fold((Vector3::zeros(), Vector3::zeros()), |(pa, pb), k| (pa + s.weights[k] * s.v[k].a, pb + s.weights[k] * s.v[k].b));
    let v = pb - pa;
    let d = v.norm();
    Gjk::Separated(CoreResult { d, pa, pb, n: v / d })
}
