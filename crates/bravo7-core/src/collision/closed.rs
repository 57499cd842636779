//! Closed forms: point/segment against point/segment, point against box and cylinder, any bounded
//! shape against the half-space and the tank wall.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::shape::Core;

/// A signed distance between two cores (or shapes), all in one frame: `pb - pa = d * n`, `n` unit
/// from the first towards the second.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CoreResult {
    pub d: f64,
    pub pa: Vector3<f64>,
    pub pb: Vector3<f64>,
    pub n: Vector3<f64>,
}

impl CoreResult {
    /// The same result seen from the other shape.
    pub(crate) fn swapped(self) -> CoreResult {
        CoreResult { d: self.d, pa: self.pb, pb: self.pa, n: -self.n }
    }

    /// The result of the cores inflated by balls of radii `ra` and `rb`: the witness points move
    /// out along the normal, the distance drops by both radii.
    pub(crate) fn inflated(self, ra: f64, rb: f64) -> CoreResult {
        CoreResult { d: self.d - ra - rb, pa: self.pa + ra * self.n, pb: self.pb - rb * self.n, n: self.n }
    }

    /// From two closest points `pa`, `pb` of separated cores, or coincident ones with a normal
    /// `fallback` for that case.
    fn from_points(pa: Vector3<f64>, pb: Vector3<f64>, fallback: Vector3<f64>) -> CoreResult {
        let v = pb - pa;
        let d = v.norm();
        let n = if d > 0.0 { v / d } else { fallback };
        CoreResult { d, pa, pb, n }
    }
}

/// A unit vector perpendicular to `u` (any, deterministic).
pub(crate) fn perpendicular(u: &Vector3<f64>) -> Vector3<f64> {
    let other = if u.x.abs() <= u.y.abs() && u.x.abs() <= u.z.abs() {
        Vector3::x()
    } else if u.y.abs() <= u.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let p = u.cross(&other);
    let n = p.norm();
    if n > 0.0 {
        p / n
    } else {
        Vector3::x()
    }
}

/// Closest points of the segments `p1 + s d1` and `p2 + t d2`, `s, t ∈ [0, 1]` (either may be a
/// point, `d = 0`). Parallel segments get one of their closest pairs. When they touch or cross,
/// the normal is the one that separates them fastest: `d1 × d2` for crossing segments, a
/// perpendicular of the axis for collinear ones, `z` for two coincident points.
pub(crate) fn segment_segment(p1: Vector3<f64>, d1: Vector3<f64>, p2: Vector3<f64>, d2: Vector3<f64>) -> CoreResult {
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let clamp = |x: f64| x.clamp(0.0, 1.0);
    let (s, t) = if a == 0.0 && e == 0.0 {
        (0.0, 0.0)
    } else if a == 0.0 {
        (0.0, clamp(f / e))
    } else {
        let c = d1.dot(&r);
        if e == 0.0 {
            (clamp(-c / a), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            // Parallel (to rounding): any s gives a closest pair; start from s = 0.
            let s = if denom > 1e-14 * a * e { clamp((b * f - c * e) / denom) } else { 0.0 };
            let t = (b * s + f) / e;
            if t < 0.0 {
                (clamp(-c / a), 0.0)
            } else if t > 1.0 {
                (clamp((b - c) / a), 1.0)
            } else {
                (s, t)
            }
        }
    };
    let pa = p1 + s * d1;
    let pb = p2 + t * d2;
    let cross = d1.cross(&d2);
    let fallback = if cross.norm() > 1e-12 * (a * e).sqrt() {
        cross.normalize()
    } else if a > 0.0 {
        perpendicular(&d1)
    } else if e > 0.0 {
        perpendicular(&d2)
    } else {
        Vector3::z()
    };
    CoreResult::from_points(pa, pb, fallback)
}

/// A point `c` (the second shape) against a box of half side lengths `h` centred at the origin
/// (the first), in the box's frame. Inside, the nearest face gives the depth and the normal.
pub(crate) fn box_point(h: &Vector3<f64>, c: &Vector3<f64>) -> CoreResult {
    let q = Vector3::new(c.x.clamp(-h.x, h.x), c.y.clamp(-h.y, h.y), c.z.clamp(-h.z, h.z));
    if q != *c {
        return CoreResult::from_points(q, *c, Vector3::z());
    }
    let mut k = 0;
    for i in 1..3 {
        if h[i] - c[i].abs() < h[k] - c[k].abs() {
            k = i;
        }
    }
    let side = if c[k] >= 0.0 { 1.0 } else { -1.0 };
    let mut pa = *c;
    pa[k] = side * h[k];
    let mut n = Vector3::zeros();
    n[k] = side;
    CoreResult { d: -(h[k] - c[k].abs()), pa, pb: *c, n }
}

/// A point `c` (the second shape) against a solid cylinder of `radius` and half length `half`
/// about z (the first), in the cylinder's frame.
pub(crate) fn cylinder_point(radius: f64, half: f64, c: &Vector3<f64>) -> CoreResult {
    let rho = c.x.hypot(c.y);
    // The solid cylinder is a disc times an interval: its nearest point clamps each factor.
    if rho > radius || c.z.abs() > half {
        let s = if rho > radius { radius / rho } else { 1.0 };
        let q = Vector3::new(c.x * s, c.y * s, c.z.clamp(-half, half));
        return CoreResult::from_points(q, *c, Vector3::z());
    }
    let radial = radius - rho;
    let axial = half - c.z.abs();
    if radial <= axial {
        let u = if rho > 0.0 { Vector3::new(c.x / rho, c.y / rho, 0.0) } else { Vector3::x() };
        CoreResult { d: -radial, pa: Vector3::new(radius * u.x, radius * u.y, c.z), pb: *c, n: u }
    } else {
        let side = if c.z >= 0.0 { 1.0 } else { -1.0 };
        CoreResult { d: -axial, pa: Vector3::new(c.x, c.y, side * half), pb: *c, n: Vector3::new(0.0, 0.0, side) }
    }
}

/// The half-space `z <= 0` (first) against a core with inflation `r` at rotation `rot` and
/// translation `t` in the half-space's frame (second): the deepest point of the shape, along `-z`,
/// gives the signed distance `z`, normal `+z`.
pub(crate) fn half_space_shape(core: &Core, r: f64, rot: &Matrix3<f64>, t: &Vector3<f64>) -> CoreResult {
    let local = rot.tr_mul(&-Vector3::z());
    let deepest = rot * core.support(&local) + t - Vector3::new(0.0, 0.0, r);
    CoreResult { d: deepest.z, pa: Vector3::new(deepest.x, deepest.y, 0.0), pb: deepest, n: Vector3::z() }
}

/// The largest `|x + radius (cos θ e1 + sin θ e2)|²` over θ, in the plane (`g`, `m1`, `m2` are the
/// xy parts of a rim's centre and axes). A trigonometric polynomial of degree 2 has at most two
/// local maxima: each sample that beats its neighbours is refined by safeguarded Newton steps.
fn rim_farthest(g: Vector2<f64>, m1: Vector2<f64>, m2: Vector2<f64>, radius: f64) -> (f64, f64) {
    const SAMPLES: usize = 16;
    let f = |th: f64| (g + radius * (th.cos() * m1 + th.sin() * m2)).norm_squared();
    let step = std::f64::consts::TAU / SAMPLES as f64;
    let mut values = [0.0; SAMPLES];
    for (k, v) in values.iter_mut().enumerate() {
        *v = f(k as f64 * step);
    }
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in 0..SAMPLES {
        let (prev, next) = (values[(k + SAMPLES - 1) % SAMPLES], values[(k + 1) % SAMPLES]);
        if values[k] < prev || values[k] < next {
            continue;
        }
        let mut th = k as f64 * step;
        let mut value = values[k];
        for _ in 0..30 {
            let (s, c) = th.sin_cos();
            let p = g + radius * (c * m1 + s * m2);
            let dp = radius * (-s * m1 + c * m2);
            let d1 = 2.0 * p.dot(&dp);
            let d2 = 2.0 * dp.norm_squared() - 2.0 * radius * p.dot(&(c * m1 + s * m2));
            // Newton where the function is concave, else a bounded climb; never past half a sample.
            let mut delta = if d2 < 0.0 { -d1 / d2 } else { d1.signum() * step * 0.25 };
            delta = delta.clamp(-0.5 * step, 0.5 * step);
            let candidate = f(th + delta);
            if candidate < value {
                // No improvement: a shorter step, or the maximum to rounding.
                delta *= 0.5;
                let shorter = f(th + delta);
                if shorter <= value {
                    break;
                }
                th += delta;
                value = shorter;
                continue;
            }
            th += delta;
            let done = (candidate - value).abs() <= 1e-17 * candidate.max(1e-300) && delta.abs() < 1e-9;
            value = candidate;
            if done {
                break;
            }
        }
        if value > best.0 {
            best = (value, th);
        }
    }
    best
}

/// The tank wall of radius `wall` about z (first) against a core with inflation `r` at `rot`, `t`
/// in the wall's frame (second): `d = wall - max ρ` with ρ the distance from the axis, attained at
/// an extreme point of the core (a convex function's maximum over a convex set) pushed out by `r`;
/// the normal points inwards, `-u` with `u` the radial direction of that point.
pub(crate) fn tank_wall_shape(wall: f64, core: &Core, r: f64, rot: &Matrix3<f64>, t: &Vector3<f64>) -> CoreResult {
    // The extreme points that can be farthest from the axis: the point, the segment's ends, the
    // box's corners; for a cylinder, the farthest point of each rim circle.
    let mut candidates = [*t; 8];
    let count = match *core {
        Core::Point => 1,
        Core::Segment { half } => {
            let axis = rot.column(2) * half;
            candidates[0] = t + axis;
            candidates[1] = t - axis;
            2
        }
        Core::Cuboid { half } => {
            for (k, c) in candidates.iter_mut().enumerate() {
                let s = Vector3::new(
                    if k & 1 == 0 { half.x } else { -half.x },
                    if k & 2 == 0 { half.y } else { -half.y },
                    if k & 4 == 0 { half.z } else { -half.z },
                );
                *c = t + rot * s;
            }
            8
        }
        Core::Cylinder { radius, half } => {
            let (e1, e2, axis) = (rot.column(0).into_owned(), rot.column(1).into_owned(), rot.column(2).into_owned());
            let xy = |v: &Vector3<f64>| Vector2::new(v.x, v.y);
            for (k, side) in [1.0, -1.0].into_iter().enumerate() {
                let centre = t + side * half * axis;
                let (_, th) = rim_farthest(xy(&centre), xy(&e1), xy(&e2), radius);
                candidates[k] = centre + radius * (th.cos() * e1 + th.sin() * e2);
            }
            2
        }
    };
    let rho2 = |p: &Vector3<f64>| p.x * p.x + p.y * p.y;
    let mut far = candidates[0];
    for c in &candidates[1..count] {
        if rho2(c) > rho2(&far) {
            far = *c;
        }
    }
    let rho = far.x.hypot(far.y);
    let u = if rho > 0.0 { Vector3::new(far.x / rho, far.y / rho, 0.0) } else { Vector3::x() };
    let pb = far + r * u;
    let outer = rho + r;
    CoreResult { d: wall - outer, pa: Vector3::new(wall * u.x, wall * u.y, pb.z), pb, n: -u }
}
