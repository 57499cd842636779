//! EPA (the expanding polytope algorithm) for overlapping cores, in fixed-capacity arrays: the
//! face of `D = B − A`'s boundary nearest the origin gives the penetration depth and its normal.
//!
//! Exact in finite steps for polytopes; for curved cores it stops when the support point along the
//! nearest face's normal is within [`EPA_TOLERANCE`] of the face, or when the polytope is full
//! ([`MAX_VERTICES`]; then the depth is a lower bound off by at most the last gap).

use nalgebra::Vector3;

use super::closed::{perpendicular, CoreResult};
use super::gjk::{closest_triangle, Difference, Simplex, Vertex, FLAT};

/// The largest gap between the support point and the nearest face at EPA's end, m. Tighter, the
/// normals of small faces on a curved core carry rounding that keeps the gap from closing.
pub const EPA_TOLERANCE: f64 = 1e-10;
/// How far in front of a face, m, a new point must be to remove it.
const VISIBLE: f64 = 0.0;
/// Faces this close to the nearest one's distance, m, tie with it (coplanar faces).
const TIE: f64 = 1e-12;
/// Vertices of the expanding polytope.
pub const MAX_VERTICES: usize = 128;
/// A closed triangulated polytope of V vertices has 2V − 4 faces.
const MAX_FACES: usize = 2 * MAX_VERTICES;
/// Horizon edges of one expansion: at most one per vertex.
const MAX_EDGES: usize = MAX_VERTICES;

#[derive(Debug, Clone, Copy, Default)]
struct Face {
    /// Vertices, counter-clockwise seen from outside.
    v: [usize; 3],
    /// The face across edge `k` (from `v[k]` to `v[(k + 1) % 3]`).
    adj: [usize; 3],
    n: Vector3<f64>,
    d: f64,
    alive: bool,
}

/// The horizon seen from a new point: edges `(from, to)` of the removed faces, in order around the
/// hole, each with the kept face across it and that face's edge index.
struct Horizon {
    edges: [(usize, usize, usize, usize); MAX_EDGES],
    n: usize,
    overflow: bool,
    /// The faces removed, to put back if the expansion is given up.
    removed: [usize; MAX_FACES],
    nr: usize,
}

struct Polytope {
    vertices: [Vertex; MAX_VERTICES],
    nv: usize,
    faces: [Face; MAX_FACES],
    /// Slots `top..` have never been used: the scans stop there.
    top: usize,
}

impl Polytope {
    /// Adds the face `v` (wound so that its normal points away from `inner`, when given) in a free
    /// slot; its adjacency is set by the caller. `None` when there is no free slot.
    fn add_face(&mut self, mut v: [usize; 3], inner: Option<&Vector3<f64>>) -> Option<usize> {
        let [a, b, c] = v.map(|k| self.vertices[k].w);
        let mut n = (b - a).cross(&(c - a));
        if let Some(inner) = inner {
            if n.dot(&(a - inner)) < 0.0 {
                v.swap(1, 2);
                n = -n;
            }
        }
        let len = n.norm();
        let (n, d) = if len > 0.0 {
            let n = n / len;
            (n, n.dot(&a))
        } else {
            // A sliver: never the nearest, never seen (it goes with its neighbours).
            (Vector3::zeros(), f64::INFINITY)
        };
        let slot = match self.faces[..self.top].iter().position(|f| !f.alive) {
            Some(slot) => slot,
            None if self.top < MAX_FACES => {
                self.top += 1;
                self.top - 1
            }
            None => return None,
        };
        self.faces[slot] = Face { v, adj: [usize::MAX; 3], n, d, alive: true };
        Some(slot)
    }

    /// Links the faces `ids` of a closed polytope by matching their edges (for the first polytope).
    fn link(&mut self, ids: &[usize]) {
        for &f in ids {
            for k in 0..3 {
                let (i, j) = (self.faces[f].v[k], self.faces[f].v[(k + 1) % 3]);
                for &g in ids {
                    for m in 0..3 {
                        if (self.faces[g].v[m], self.faces[g].v[(m + 1) % 3]) == (j, i) {
                            self.faces[f].adj[k] = g;
                        }
                    }
                }
            }
        }
    }

    fn sees(&self, f: usize, w: &Vector3<f64>) -> bool {
        let face = &self.faces[f];
        // Strictly in front: a point on a face's plane (coplanar faces of box and segment
        // differences) leaves that face in place rather than tearing the hole open by rounding.
        face.n.dot(&(w - self.vertices[face.v[0]].w)) > VISIBLE
    }

    /// Removes the faces seen from `w` reachable from face `f` (entered across its edge `entry`),
    /// collecting the horizon in order (a depth-first walk around each face's edges).
    fn silhouette(&mut self, f: usize, entry: usize, w: &Vector3<f64>, horizon: &mut Horizon) {
        if f >= MAX_FACES {
            // An unlinked edge (a first polytope that was not closed): give up the expansion.
            horizon.overflow = true;
            return;
        }
        if !self.faces[f].alive {
            return;
        }
        if !self.sees(f, w) {
            // The edge as wound in the removed face it borders: the reverse of f's edge `entry`.
            let (i, j) = (self.faces[f].v[(entry + 1) % 3], self.faces[f].v[entry]);
            if horizon.n < MAX_EDGES {
                horizon.edges[horizon.n] = (i, j, f, entry);
                horizon.n += 1;
            } else {
                horizon.overflow = true;
            }
            return;
        }
        self.faces[f].alive = false;
        horizon.removed[horizon.nr] = f;
        horizon.nr += 1;
        for step in 1..3 {
            let k = (entry + step) % 3;
            let g = self.faces[f].adj[k];
            let back = self.edge_towards(g, f);
            self.silhouette(g, back, w, horizon);
        }
    }

    /// The index of the edge of face `g` that borders face `f`.
    fn edge_towards(&self, g: usize, f: usize) -> usize {
        if g >= MAX_FACES {
            return 0;
        }
        (0..3).find(|&m| self.faces[g].adj[m] == f).unwrap_or(0)
    }
}

/// The penetration of overlapping cores from GJK's last simplex (whose hull holds the origin):
/// `d = −depth`, normal from `A` towards `B`.
pub(crate) fn epa(diff: &Difference<'_>, simplex: &Simplex) -> CoreResult {
    let mut p = Polytope { vertices: [Vertex::default(); MAX_VERTICES], nv: 0, faces: [Face::default(); MAX_FACES], top: 0 };
    for k in 0..simplex.n {
        p.vertices[k] = simplex.v[k];
    }
    p.nv = simplex.n;
    start(diff, &mut p);

    let mut horizon = Horizon { edges: [(0, 0, 0, 0); MAX_EDGES], n: 0, overflow: false, removed: [0; MAX_FACES], nr: 0 };
    let nearest = loop {
        let (fi, face) = match p.faces[..p.top].iter().enumerate().filter(|(_, f)| f.alive).min_by(|x, y| x.1.d.total_cmp(&y.1.d)) {
            Some((i, f)) => (i, *f),
            None => unreachable!("the polytope always has faces"),
        };
        if p.nv == MAX_VERTICES {
            break face;
        }
        let new = diff.support(&face.n);
        if new.w.dot(&face.n) - face.d <= EPA_TOLERANCE {
            break face;
        }
        // Remove the connected faces that see the new point; their border is the horizon.
        horizon.n = 0;
        horizon.overflow = false;
        p.faces[fi].alive = false;
        horizon.removed[0] = fi;
        horizon.nr = 1;
        for k in 0..3 {
            let g = face.adj[k];
            let back = p.edge_towards(g, fi);
            p.silhouette(g, back, &new.w, &mut horizon);
        }
        let edges = &horizon.edges[..horizon.n];
        // A hole bounded by one closed loop of edges, else (rounding on a nearly flat patch) stop
        // with the polytope as it was.
        let closed = horizon.n >= 3 && (0..horizon.n).all(|t| edges[t].1 == edges[(t + 1) % horizon.n].0);
        if horizon.overflow || !closed {
            for &f in &horizon.removed[..horizon.nr] {
                p.faces[f].alive = true;
            }
            break face;
        }
        let iw = p.nv;
        p.vertices[iw] = new;
        p.nv += 1;
        let mut ids = [0usize; MAX_EDGES];
        let mut full = false;
        for (t, &(i, j, _, _)) in edges.iter().enumerate() {
            // The new face keeps the removed face's winding along the edge, so it points outwards.
            match p.add_face([i, j, iw], None) {
                Some(id) => ids[t] = id,
                None => full = true,
            }
        }
        if full {
            // Cannot happen: a closed polytope of V ≤ MAX_VERTICES vertices has 2V − 4 < MAX_FACES
            // faces. Stop with the last nearest face.
            break face;
        }
        let m = horizon.n;
        for t in 0..m {
            let (_, _, g, ge) = horizon.edges[t];
            let id = ids[t];
            p.faces[id].adj = [g, ids[(t + 1) % m], ids[(t + m - 1) % m]];
            p.faces[g].adj[ge] = id;
        }
    };

    // The face's point nearest the origin (its projection, clamped into the triangle by Voronoi
    // regions: no ill-conditioned barycentric solve on the thin faces of curved cores), split
    // back into the points of A and B. Coplanar faces (box and segment differences) tie on the
    // distance: the one that holds the projection is taken.
    let mut best: Option<(f64, Face, Vector3<f64>, Vector3<f64>)> = None;
    for f in p.faces[..p.top].iter().filter(|f| f.alive && f.d <= nearest.d + TIE) {
        let mut s = Simplex { n: 3, ..Simplex::default() };
        for (k, &v) in f.v.iter().enumerate() {
            s.v[k] = p.vertices[v];
        }
        closest_triangle(&mut s, 0, 1, 2);
        let (pa, pb) =
            (0..s.n).fold((Vector3::zeros(), Vector3::zeros()), |(pa, pb), k| (pa + s.weights[k] * s.v[k].a, pb + s.weights[k] * s.v[k].b));
        let miss = ((pb - pa) - f.d * f.n).norm();
        if best.as_ref().is_none_or(|b| miss < b.0) {
            best = Some((miss, *f, pa, pb));
        }
    }
    let (_, nearest, mut pa, mut pb) = best.unwrap_or((0.0, nearest, Vector3::zeros(), Vector3::zeros()));
    // The depth and normal are the face's; the residual of the witness points (rounding, or the
    // clamp) is shared between them so that p_b − p_a = d n holds.
    let residual = (pb - pa) - nearest.d * nearest.n;
    pa += 0.5 * residual;
    pb -= 0.5 * residual;
    CoreResult { d: -nearest.d, pa, pb, n: -nearest.n }
}

/// Builds the first polytope around the origin: GJK's tetrahedron when it has one, else its
/// simplex grown to a triangle through the origin and closed by a support point off its plane.
fn start(diff: &Difference<'_>, p: &mut Polytope) {
    let w = |p: &Polytope, k: usize| p.vertices[k].w;
    if p.nv == 4 {
        // Not flat: each vertex clear of the opposite face's plane (else the orientation of the
        // faces, taken from the centre, cannot be trusted).
        let scale = (1..4).map(|k| (w(p, k) - w(p, 0)).norm()).fold(0.0, f64::max);
        let solid = [(0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0)].iter().all(|&(i, j, k, o)| {
            let n = (w(p, j) - w(p, i)).cross(&(w(p, k) - w(p, i)));
            (w(p, o) - w(p, i)).dot(&n).abs() > FLAT * scale * n.norm()
        });
        if solid {
            let centre = (w(p, 0) + w(p, 1) + w(p, 2) + w(p, 3)) / 4.0;
            let mut ids = [0; 4];
            for (k, f) in [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]].into_iter().enumerate() {
                ids[k] = p.add_face(f, Some(&centre)).unwrap_or(0);
            }
            p.link(&ids);
            return;
        }
        p.nv = 3;
    }
    // Grow to a point, then a segment, then a triangle of non-zero area.
    if p.nv == 3 {
        let area = (w(p, 1) - w(p, 0)).cross(&(w(p, 2) - w(p, 0))).norm();
        if !(area > 1e-24) {
            p.nv = 2;
        }
    }
    if p.nv == 2 && !((w(p, 1) - w(p, 0)).norm() > 1e-12) {
        p.nv = 1;
    }
    if p.nv == 1 {
        let mut best = (0.0, p.vertices[0]);
        for d in [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()] {
            let s = diff.support(&d);
            let far = (s.w - w(p, 0)).norm();
            if far > best.0 {
                best = (far, s);
            }
        }
        p.vertices[1] = best.1;
        p.nv = 2;
    }
    if p.nv == 2 {
        let axis = (w(p, 1) - w(p, 0)).normalize();
        let e1 = perpendicular(&axis);
        let e2 = axis.cross(&e1);
        let mut best = (0.0, p.vertices[0]);
        for d in [e1, -e1, e2, -e2] {
            let s = diff.support(&d);
            let off = (s.w - w(p, 0)).cross(&axis).norm();
            if off > best.0 {
                best = (off, s);
            }
        }
        p.vertices[2] = best.1;
        p.nv = 3;
    }
    // The origin lies in the triangle (GJK's closest point): with the support point on the side
    // farther from its plane, a tetrahedron (convex, so consistently wound) that holds the origin
    // on its boundary; EPA then pushes that face out.
    let normal = (w(p, 1) - w(p, 0)).cross(&(w(p, 2) - w(p, 0))).normalize();
    let (up, down) = (diff.support(&normal), diff.support(&-normal));
    p.vertices[3] = if (up.w - w(p, 0)).dot(&normal) >= (w(p, 0) - down.w).dot(&normal) { up } else { down };
    p.nv = 4;
    let centre = (0..4).fold(Vector3::zeros(), |acc, k| acc + w(p, k)) / 4.0;
    let mut ids = [0; 4];
    for (k, f) in [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]].into_iter().enumerate() {
        ids[k] = p.add_face(f, Some(&centre)).unwrap_or(0);
    }
    p.link(&ids);
}
