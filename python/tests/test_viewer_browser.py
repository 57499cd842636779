"""The 3-D view in a real browser: Debian's Chromium (software WebGL, SwiftShader) driven by
Playwright's Python package through ``executable_path``. Where the tool is on the screen is
computed here from FK and the camera (a pinhole projection written below, not the viewer's);
the screenshot must show the tool marker's magenta there, and not where another pose would put it.

Without Chromium or Playwright these tests skip, saying how to install them; with
``BRAVO7_REQUIRE_BROWSER=1`` (CI sets it) their absence fails instead."""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest

import bravo7
from bravo7.reach import Arm
from bravo7.reach import VirtualArm

from conftest import wait_until

WIDTH, HEIGHT = 1000, 700
FOV = 0.7  # rad, vertical
CAMERA = np.array([1.2, -1.3, 0.9])
LOOK_AT = np.array([0.6, 0.4, 0.0])  # the arm left of the control panel


def _browser_or_skip():
    why = None
    try:
        from playwright.sync_api import sync_playwright  # noqa: F401
    except ImportError:
        why = "Playwright's Python package is not installed (pip install playwright)"
    executable = os.environ.get("BRAVO7_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    if why is None and executable is None:
        why = "no Chromium found (Debian: apt-get install chromium; or set BRAVO7_CHROMIUM to its path)"
    if why is None:
        try:
            import viser  # noqa: F401
        except ImportError:
            why = 'viser is not installed (pip install "bravo7[view]")'
    if why is not None:
        if os.environ.get("BRAVO7_REQUIRE_BROWSER") == "1":
            pytest.fail(f"BRAVO7_REQUIRE_BROWSER=1 but {why}")
        pytest.skip(why)
    return executable


@pytest.fixture(scope="module")
def browser():
    executable = _browser_or_skip()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, args=["--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--no-sandbox"])
        yield b
        b.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
    p = context.new_page()
    p.requests = []  # every URL the page asks for, HTTP and websocket
    p.on("request", lambda r: p.requests.append(r.url))
    p.on("websocket", lambda ws: p.requests.append(ws.url))
    yield p
    context.close()


def project(points, width=WIDTH, height=HEIGHT, camera=CAMERA, look_at=LOOK_AT, fov=FOV):
    """Pixel (column, row) of world points (..., 3) seen by a pinhole camera at ``camera`` looking at
    ``look_at`` with +z up and vertical field of view ``fov``, on a ``width`` × ``height`` canvas."""
    forward = look_at - camera
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(points, float) - camera
    x, y, z = d @ right, d @ up, d @ forward
    f = (height / 2) / np.tan(fov / 2)
    return np.stack([width / 2 + f * x / z, height / 2 - f * y / z], axis=-1)


def screenshot(page) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)


def magenta(image: np.ndarray) -> np.ndarray:
    """Pixels of the tool marker's colour (magenta, lit: red and blue high, green far below both)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 140) & (b > 140) & (g < 0.55 * np.minimum(r, b))


def marker_centre(page, timeout=25.0, near=None):
    """The centroid (column, row) of the magenta pixels of the page's canvas, polled until there are
    some (and, with ``near``, until they are within 12 px of it): the first frames of software WebGL
    take seconds. None if they never appear."""
    deadline = time.monotonic() + timeout
    centre = None
    while time.monotonic() < deadline:
        mask = magenta(screenshot(page))
        mask[:, int(0.62 * WIDTH) :] = False  # the control panel's side: the arm is kept left of it
        rows, cols = np.nonzero(mask)
        if len(rows) >= 12:
            centre = np.array([cols.mean(), rows.mean()])
            if near is None or np.linalg.norm(centre - near) < 12:
                return centre
        page.wait_for_timeout(300)
    return centre


def loopback(url: str) -> bool:
    return url.startswith(("http://127.0.0.1:", "ws://127.0.0.1:", "data:", "blob:"))


def open_view(robot, **kwargs):
    from bravo7.viewer import View

    view = View(robot, **kwargs)
    view.set_camera(CAMERA, LOOK_AT, fov=FOV)
    # The tool marker is drawn at the jaw tip, among the jaws' boxes: hidden, so that nothing hides it.
    view.show("jaws", False)
    return view


def test_the_page_loads_from_loopback_only_and_shows_the_tool_where_fk_says(page):
    robot = bravo7.Robot.bravo7_mk2()
    q = np.array([3.0, 1.2, 2.0, 3.1, 1.0, 0.3])
    with open_view(robot, q=q) as view:
        page.goto(view.url)
        expected = project(robot.fk(q)[:3, 3])
        centre = marker_centre(page, near=expected)
        assert centre is not None, "no tool marker drawn"
        assert np.linalg.norm(centre - expected) < 12, f"the tool is drawn at {centre}, FK projects it to {expected}"
        # Negative: another pose puts the tool elsewhere on the screen, where the marker is not.
        other = project(robot.fk(q + np.array([0.5, 0.3, 0, 0, 0, 0]))[:3, 3])
        assert np.linalg.norm(centre - other) > 40
        # An empty corner (bottom middle: no arm, no panel, no axes gizmo) has none of the arm's colours.
        image = screenshot(page)
        corner = image[int(0.85 * HEIGHT) :, int(0.3 * WIDTH) : int(0.55 * WIDTH)]
        assert not magenta(corner).any()
        assert (np.abs(corner - corner.mean(axis=(0, 1))).max(axis=2) < 30).all(), "the empty corner is not one plain colour"
    assert page.requests, "the page made no request at all"
    outside = [u for u in page.requests if not loopback(u)]
    assert not outside, f"requests left 127.0.0.1: {outside[:5]}"


def test_the_request_check_sees_a_request_that_would_leave(page):
    """The negative of the loopback check: a page that asks for an outside address is caught (the
    request is aborted by the route before it leaves the machine)."""
    page.route("**/*", lambda route: route.abort() if not loopback(route.request.url) else route.continue_())
    page.set_content('<img src="http://192.0.2.1/pixel.png">')
    page.wait_for_timeout(300)
    assert any(not loopback(u) for u in page.requests)


def test_a_joint_slider_moves_the_arm_in_the_next_screenshot(page):
    robot = bravo7.Robot.bravo7_mk2()
    q = np.array([3.0, 1.2, 2.0, 3.1, 1.0, 0.3])
    with open_view(robot, q=q) as view:
        page.goto(view.url)
        before = marker_centre(page, near=project(robot.fk(q)[:3, 3]))
        assert before is not None
        joint = 4  # axis_c, the wrist's bend: Home takes it to its lower limit, the tool stays in view
        page.get_by_role("slider").nth(joint).focus()  # the keyboard, not a click: a click is a drag to where it lands
        page.keyboard.press("Home")
        assert wait_until(lambda: abs(view.q[joint] - robot.lower[joint]) < 1e-6, 5.0), f"the slider did not reach the view: q = {view.q}"
        moved = view.q
        expected = project(robot.fk(moved)[:3, 3])
        after = marker_centre(page, near=expected)
        assert after is not None and np.linalg.norm(after - expected) < 12, f"tool drawn at {after}, FK of the slider's q at {expected}"
        assert np.linalg.norm(after - before) > 30, "the arm did not move on the screen"


def test_a_replay_shows_its_first_and_last_poses(page):
    robot = bravo7.Robot.bravo7_mk2()
    start = np.array([3.0, 1.2, 2.0, 3.1, 1.0, 0.3])
    goal = start + np.array([-0.6, 0.4, -0.3, 0.0, 0.5, 0.0])
    t = np.linspace(0.0, 2.0, 201)
    q = start + (goal - start) * (t / t[-1])[:, None]
    with open_view(robot, q=goal) as view:
        view.replay((t, q), play=False)
        page.goto(view.url)
        first = project(robot.fk(start)[:3, 3])
        last = project(robot.fk(goal)[:3, 3])
        assert np.linalg.norm(first - last) > 40
        at_start = marker_centre(page, near=first)
        assert at_start is not None and np.linalg.norm(at_start - first) < 12, f"t = 0 shows the tool at {at_start}, FK at {first}"
        time_slider = page.get_by_role("slider").nth(robot.dof)  # after the joints' sliders
        time_slider.focus()
        page.keyboard.press("End")
        assert wait_until(lambda: abs(view.time - 2.0) < 1e-6, 5.0), f"the time slider did not reach the end: t = {view.time}"
        at_end = marker_centre(page, near=last)
        assert at_end is not None and np.linalg.norm(at_end - last) < 12, f"t = end shows the tool at {at_end}, FK at {last}"
        assert np.linalg.norm(at_end - first) > 30


def test_the_live_view_follows_a_virtual_arm_that_a_client_commands(page):
    robot = bravo7.Robot.bravo7()
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as viewer_link, Arm(sim.url, robot) as client:
        start = client.read().q
        with open_view(robot, q=start) as view:
            view.follow(viewer_link)
            page.goto(view.url)
            first = marker_centre(page, near=project(robot.fk(start)[:3, 3]))
            assert first is not None and np.linalg.norm(first - project(robot.fk(start)[:3, 3])) < 12
            goal = start + np.array([0.5, -0.3, 0.3, 0.0, 0.0, 0.0])
            client.command_position(goal)
            assert wait_until(lambda: np.abs(client.read().q - goal).max() < 0.01, 15.0), "the virtual arm did not reach the goal"
            time.sleep(0.2)
            shown = view.q
            assert np.abs(shown - goal).max() < 0.02, f"the view shows q = {shown}, the arm is at {goal}"
            expected = project(robot.fk(goal)[:3, 3])
            after = marker_centre(page, near=expected)
            assert after is not None and np.linalg.norm(after - expected) < 12, f"the live view draws the tool at {after}, FK of the arm's q at {expected}"
            assert np.linalg.norm(after - first) > 30, "the live view did not move"
            assert view.live_frames > 10


def test_a_recording_opens_from_a_file_with_no_server(page, tmp_path):
    robot = bravo7.Robot.bravo7_mk2()
    start = np.array([3.0, 1.2, 2.0, 3.1, 1.0, 0.3])
    goal = start + np.array([-0.6, 0.4, -0.3, 0.0, 0.5, 0.0])
    t = np.linspace(0.0, 1.0, 101)
    q = start + (goal - start) * t[:, None]
    with open_view(robot, q=start) as view:
        path = view.save_html(tmp_path / "replay.html", (t, q))
    assert path.stat().st_size > 100_000  # viser's client is inlined
    page.goto(path.as_uri())
    centre = marker_centre(page)
    assert centre is not None, "the recording shows no tool marker"
    poses = project(np.array([robot.fk(x)[:3, 3] for x in q]))
    # The player starts playing at once: the tool is somewhere on the recorded path (the marker may
    # move while the screenshot is taken: 25 px), and far from the path of another motion.
    assert np.min(np.linalg.norm(poses - centre, axis=1)) < 25, f"the recording draws the tool at {centre}, off its path"
    elsewhere = project(np.array([robot.fk(x + np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0]))[:3, 3] for x in q]))
    assert np.min(np.linalg.norm(elsewhere - centre, axis=1)) > 40
    outside = [u for u in page.requests if not (loopback(u) or u.startswith("file://"))]
    assert not outside, f"the recording asked for {outside[:5]}"
