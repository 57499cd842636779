"""bravo7.signed_distance against coal (Pinocchio's collision library) on seeded random placements of every pair
of the four bounded shapes and of each against the half-space, with overlapping, touching and parallel cases on
purpose; the tank wall, which coal has no shape for, against coal's distance to a triangulated cylinder wall (inside)
and against an independent computation of the farthest point from the axis (everywhere).

Tolerances (see tolerance()): 1e-9 m for distances and witness points where both sides are exact; where coal
iterates (GJK on cylinders, EPA on overlapping pairs) the tolerance measured of coal with its tolerances at 1e-12.
Where coal's EPA on a cylinder reports a deeper penetration than bravo7's, bravo7's is checked on its own.
"""

import math

import numpy as np
import pytest

import bravo7
from conftest import tight_coal_request

coal = pytest.importorskip("coal", reason="coal (pip install coal, pulled in by pin) is the reference here")

N = 10_000
KINDS = ["sphere", "capsule", "cylinder", "box"]
# (pair) -> (distance tolerance, witness point tolerance) in m, for separated / overlapping placements. Measured:
# coal's GJK on cylinders and its EPA stop at a relative gap of its tolerance; see docs/collision.md.
EXACT = 1e-9


def tolerance(ka, kb, overlapping, touching):
    """(distance, witness point) tolerances in m. Measured of coal with its tolerances at 1e-12: its EPA on
    polytopes stops ~3e-11 m short (capsule-box, box-box); on cylinders both sides iterate, and coal's GJK near
    contact (touching placements) stays up to ~2e-7 m above the distance, where bravo7's witness points are
    within 1e-11 m of each other (an upper bound of the distance); apart, bravo7's GJK on two curved cores stops up to
    ~3e-8 m above coal's distance on a few placements (a known limit, docs/collision.md), and
    witness points and normals on curved surfaces by up to ~1e-5 m and ~2.4e-4."""
    curved = "cylinder" in (ka, kb)
    if ("sphere" in (ka, kb) and not curved) or kb == "half_space":
        return EXACT, EXACT
    if curved:
        return (1e-6 if touching else 1e-7), 1e-4
    return EXACT, (1e-7 if overlapping else EXACT)


def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_rotation(rng):
    """A rotation that maps axes onto axes (parallel faces and axes on purpose)."""
    perm = rng.permutation(3)
    signs = rng.choice([-1.0, 1.0], size=3)
    m = np.zeros((3, 3))
    m[np.arange(3), perm] = signs
    if np.linalg.det(m) < 0:
        m[:, 0] *= -1
    return m


def make(kind, rng):
    """The same random shape for both libraries."""
    r, length = rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.4)
    if kind == "sphere":
        return bravo7.Shape.sphere(r), coal.Sphere(r)
    if kind == "capsule":
        return bravo7.Shape.capsule(r, length), coal.Capsule(r, length)
    if kind == "cylinder":
        return bravo7.Shape.cylinder(r, length), coal.Cylinder(r, length)
    size = rng.uniform(0.02, 0.4, size=3)
    return bravo7.Shape.box(size), coal.Box(*size)


def pose(rot, t):
    m = np.eye(4)
    m[:3, :3] = rot
    m[:3, 3] = t
    return m


def placements(rng, n):
    """Poses of a and b: a fifth with axis-aligned rotations (parallel cases), the translations of b at three
    scales (deep overlap, near contact, apart)."""
    out = []
    for k in range(n):
        parallel = k % 5 == 0
        ra = axis_rotation(rng) if parallel else random_rotation(rng)
        rb = axis_rotation(rng) if parallel else random_rotation(rng)
        spread = [0.08, 0.25, 0.8][k % 3]
        out.append((pose(ra, rng.uniform(-0.2, 0.2, 3)), pose(rb, rng.uniform(-spread, spread, 3)), parallel))
    return out


REQUEST = tight_coal_request(coal)


def coal_distance(ga, ma, gb, mb):
    req = REQUEST
    res = coal.DistanceResult()
    coal.distance(ga, coal.Transform3s(ma[:3, :3], ma[:3, 3]), gb, coal.Transform3s(mb[:3, :3], mb[:3, 3]), req, res)
    return res.min_distance, np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()), np.array(res.normal)


def compare_pair(ka, kb, seed):
    rng = np.random.default_rng(seed)
    worst = {"sep": [0.0, 0.0], "over": [0.0, 0.0]}
    counts = {"sep": 0, "over": 0, "touch": 0, "parallel": 0}
    moved_failures = checked = 0
    for k, (ma, mb, parallel) in enumerate(placements(rng, N)):
        sa, ga = make(ka, rng)
        if kb == "half_space":
            sb, gb = bravo7.Shape.half_space(), coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
        else:
            sb, gb = make(kb, rng)
        r = bravo7.signed_distance(sa, ma, sb, mb)
        if k % 7 == 3:
            # Touching on purpose: b moved back along the normal by the distance (the reference is still coal's).
            mb = mb.copy()
            mb[:3, 3] -= r.distance * r.normal
            r = bravo7.signed_distance(sa, ma, sb, mb)
            counts["touch"] += 1
        d, p1, p2, n = coal_distance(ga, ma, gb, mb)
        key = "over" if min(d, r.distance) < 0 else "sep"
        counts[key] += 1
        counts["parallel"] += parallel
        tol_d, tol_p = tolerance(ka, kb, key == "over", abs(d) < 1e-6)
        err_d = abs(r.distance - d)
        if key == "over" and "cylinder" in (ka, kb) and r.distance > d + tol_d:
            # coal's EPA on a cylinder can stop on a face that is not the nearest (seen: a sphere
            # 0.1 mm inside a cap reported 8 mm deep, through the side): the depth it gives is then
            # too large. Ours is checked on its own: b moved out by our depth along our normal
            # touches a, by coal's GJK (exact when apart), and ours is never deeper than coal's.
            out = mb.copy()
            out[:3, 3] -= r.distance * r.normal
            touch, *_ = coal_distance(ga, ma, gb, out)
            # (to coal's accuracy near contact on cylinders, ~2e-7 m: see tolerance())
            assert abs(touch) <= 1e-6, f"{ka}-{kb} #{k}: b moved by our depth is {touch!r} from a, not touching"
            counts["coal_epa_deeper"] = counts.get("coal_epa_deeper", 0) + 1
            continue
        assert err_d <= tol_d, f"{ka}-{kb} #{k}: distance {r.distance!r} vs coal {d!r} ({err_d:.2e} > {tol_d:.0e})\n{ma}\n{mb}"
        worst[key][0] = max(worst[key][0], err_d)
        # Witness points are unique only for placements in general position: not for parallel faces or axes,
        # nor when touching (where coal's and ours may pick different points of a contact patch).
        if not parallel and abs(d) > 1e-6:
            err_p = max(np.abs(r.point_a - p1).max(), np.abs(r.point_b - p2).max())
            assert err_p <= tol_p, f"{ka}-{kb} #{k}: witness points {r.point_a}, {r.point_b} vs coal {p1}, {p2} ({err_p:.2e})"
            err_n = np.abs(r.normal - n).max()
            # Normals: exact pairs to 1e-6; curved ones (both sides iterate) to 1e-3 (measured up to 2.4e-4).
            assert err_n <= (1e-3 if "cylinder" in (ka, kb) else 1e-6), f"{ka}-{kb} #{k}: normal {r.normal} vs coal {n}"
            worst[key][1] = max(worst[key][1], err_p)
        # The negative check: b moved by 1 mm along the normal no longer gives coal's distance (it moves by ~1 mm).
        moved = mb.copy()
        moved[:3, 3] += 0.001 * r.normal
        changed = abs(bravo7.signed_distance(sa, ma, sb, moved).distance - d) > max(tol_d, 1e-4)
        if not changed and abs(d) < 1e-6:
            # At exact touching, a normal along which b does not move apart (counted; none allowed: the defect of
            # GJK/EPA's normal at contact fixed, docs/collision.md, "Known limits").
            counts["touching_normal_wrong"] = counts.get("touching_normal_wrong", 0) + 1
            changed = True
        moved_failures += changed
        checked += 1
    assert counts["over"] > N // 5 and counts["sep"] > N // 5 and counts["touch"] > N // 10 and counts["parallel"] >= N // 5, counts
    assert moved_failures == checked, f"{ka}-{kb}: {checked - moved_failures} placements still matched coal after a 1 mm move"
    # coal's EPA slips (measured: ~5 % of the overlapping sphere-cylinder placements) leave the comparison
    # of nearly every placement.
    assert counts.get("coal_epa_deeper", 0) <= N // 10, counts
    assert counts.get("touching_normal_wrong", 0) == 0, counts
    return worst, counts


PAIRS = [(KINDS[i], KINDS[j]) for i in range(4) for j in range(i, 4)] + [(k, "half_space") for k in KINDS]


@pytest.mark.parametrize("ka,kb", PAIRS, ids=[f"{a}-{b}" for a, b in PAIRS])
def test_signed_distance_matches_coal(ka, kb):
    worst, counts = compare_pair(ka, kb, seed=1000 + PAIRS.index((ka, kb)))
    print(f"{ka}-{kb}: worst |Δd|, |Δp| separated {worst['sep']}, overlapping {worst['over']}; {counts}")


def tank_wall_mesh(radius, segments, height):
    """coal's triangulated wall around the tank's free space: the polygon circumscribes the circle (faces touch it
    at their middles), so coal's distance is at least the true one and at most radius (1/cos(pi/segments) - 1)
    more."""
    outer = radius / math.cos(math.pi / segments)
    th = 2 * math.pi * np.arange(segments) / segments
    ring = np.stack([outer * np.cos(th), outer * np.sin(th)], axis=1)
    vertices = np.concatenate([np.column_stack([ring, np.full(segments, -height)]), np.column_stack([ring, np.full(segments, height)])])
    triangles = []
    for k in range(segments):
        j = (k + 1) % segments
        triangles += [[k, j, segments + k], [j, segments + j, segments + k]]
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(triangles), len(vertices))
    model.addVertices(vertices)
    model.addTriangles(np.array(triangles, dtype=np.int64))
    model.endModel()
    return model, outer - radius


def farthest_from_axis(kind, shape_args, m, samples=4096):
    """Independent of bravo7: the largest distance from the z axis over the shape, from its corners, segment ends
    or a dense sampling of a cylinder's rims (error below radius (2 pi / samples)^2 / 8)."""
    rot, t = m[:3, :3], m[:3, 3]
    if kind == "sphere":
        (r,) = shape_args
        return math.hypot(t[0], t[1]) + r
    if kind == "capsule":
        r, length = shape_args
        ends = t + np.outer([-0.5, 0.5], rot[:, 2] * length)
        return np.hypot(ends[:, 0], ends[:, 1]).max() + r
    if kind == "box":
        size = np.asarray(shape_args)
        corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)]) * size
        p = corners @ rot.T + t
        return np.hypot(p[:, 0], p[:, 1]).max()
    r, length = shape_args
    th = 2 * math.pi * np.arange(samples) / samples
    rim = np.outer(np.cos(th), rot[:, 0]) * r + np.outer(np.sin(th), rot[:, 1]) * r
    best = 0.0
    for side in (-0.5, 0.5):
        p = rim + t + side * length * rot[:, 2]
        best = max(best, np.hypot(p[:, 0], p[:, 1]).max())
    return best


@pytest.mark.parametrize("kind", KINDS)
def test_tank_wall_against_coal_mesh_and_dense_sampling(kind):
    rng = np.random.default_rng(77 + KINDS.index(kind))
    radius, segments = 0.6, 4096
    mesh, chord = tank_wall_mesh(radius, segments, height=3.0)
    wall = bravo7.Shape.tank_wall(radius)
    req = tight_coal_request(coal)
    worst_mesh = worst_dense = 0.0
    inside = poking = moved_failures = 0
    for k in range(N):
        r0, length = rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.4)
        size = rng.uniform(0.02, 0.4, size=3)
        args = {"sphere": (r0,), "capsule": (r0, length), "cylinder": (r0, length), "box": tuple(size)}[kind]
        shape = {"sphere": lambda: bravo7.Shape.sphere(r0), "capsule": lambda: bravo7.Shape.capsule(r0, length), "cylinder": lambda: bravo7.Shape.cylinder(r0, length), "box": lambda: bravo7.Shape.box(size)}[kind]()
        rot = axis_rotation(rng) if k % 5 == 0 else random_rotation(rng)
        # Centres from the axis out to past the wall, so that about a third poke through.
        rho, phi = radius * math.sqrt(rng.uniform(0, 1.3)), rng.uniform(0, 2 * math.pi)
        m = pose(rot, [rho * math.cos(phi), rho * math.sin(phi), rng.uniform(-1, 1)])
        r = bravo7.signed_distance(wall, np.eye(4), shape, m)
        expected = radius - farthest_from_axis(kind, args, m)
        tol = 1e-7 if kind == "cylinder" else EXACT
        assert abs(r.distance - expected) <= tol, f"{kind} #{k}: {r.distance!r} vs dense {expected!r}"
        worst_dense = max(worst_dense, abs(r.distance - expected))
        moved = m.copy()
        moved[:3, 3] += 0.001 * (-r.normal)
        moved_failures += abs(bravo7.signed_distance(wall, np.eye(4), shape, moved).distance - expected) > tol
        # coal 3.0.3's distance between a BVH model and a Cylinder returns -DBL_MAX (seen): the cylinder is
        # checked against the dense sampling only.
        if r.distance > 1e-3 and kind != "cylinder":
            inside += 1
            ga = {"sphere": lambda: coal.Sphere(r0), "capsule": lambda: coal.Capsule(r0, length), "cylinder": lambda: coal.Cylinder(r0, length), "box": lambda: coal.Box(*size)}[kind]()
            res = coal.DistanceResult()
            d = coal.distance(mesh, coal.Transform3s(), ga, coal.Transform3s(m[:3, :3], m[:3, 3]), req, res)
            excess = d - r.distance
            assert -1e-9 <= excess <= chord + 1e-9, f"{kind} #{k}: coal mesh {d!r} vs {r.distance!r} (chord {chord:.1e})"
            worst_mesh = max(worst_mesh, excess)
        elif r.distance < 0:
            poking += 1
    assert (inside > N // 3 or kind == "cylinder") and poking > N // 10, (inside, poking)
    assert moved_failures == N, f"{N - moved_failures} placements still matched after a 1 mm move"
    print(f"tank wall vs {kind}: worst |Δd| dense {worst_dense:.1e}, mesh excess {worst_mesh:.1e} (chord {chord:.1e})")


def test_errors_name_the_argument():
    with pytest.raises(bravo7.ArgumentError, match=r"Shape.capsule length: expected a positive finite length in m, got -1"):
        bravo7.Shape.capsule(0.1, -1.0)
    with pytest.raises(bravo7.NonFiniteError, match=r"size: element \[2\] is NaN"):
        bravo7.Shape.box([0.1, 0.2, float("nan")])
    with pytest.raises(bravo7.ArgumentError, match=r"Shape.box size\[1\] \(y\): expected a positive finite length in m, got 0"):
        bravo7.Shape.box([0.1, 0.0, 0.3])
    with pytest.raises(bravo7.ShapeError, match="size"):
        bravo7.Shape.box([0.1, 0.2])
    s = bravo7.Shape.sphere(0.1)
    with pytest.raises(bravo7.ShapeError, match="pose_b"):
        bravo7.signed_distance(s, np.eye(4), s, np.eye(3))
    far = np.eye(4)
    far[0, 3] = 20_000.0
    with pytest.raises(bravo7.ArgumentError, match="pose_a.*10000"):
        bravo7.signed_distance(s, far, s, np.eye(4))
    with pytest.raises(bravo7.ArgumentError, match="half_space and tank_wall"):
        bravo7.signed_distance(bravo7.Shape.half_space(), np.eye(4), bravo7.Shape.tank_wall(1.0), np.eye(4))
    assert repr(bravo7.Shape.capsule(0.05, 0.3)) == "Shape.capsule(radius=0.05, length=0.3)"
    assert repr(bravo7.Shape.box([0.1, 0.2, 0.3])) == "Shape.box(size=[0.1, 0.2, 0.3])"
    r = bravo7.signed_distance(s, np.eye(4), s, pose(np.eye(3), [1.0, 0.0, 0.0]))
    # Two 0.1 m spheres 1 m apart: 0.8 m.
    assert r.distance == pytest.approx(0.8, abs=1e-15) and "PairDistance(distance=0.8" in repr(r)
