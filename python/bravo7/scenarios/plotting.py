"""Drawing for the scenarios: matplotlib access, figure saving, the arm's GIF, joint plots, legends."""

from __future__ import annotations

import pathlib
from typing import Any, Optional, Sequence

import numpy as np

from .. import Robot


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise SystemExit('the scenarios draw with matplotlib: pip install "bravo7[plots]"') from e
    return plt


def write_replay(robot: Robot, t: np.ndarray, q: np.ndarray, path: pathlib.Path, title: str, tau: Optional[np.ndarray] = None) -> pathlib.Path:
    """The 3-D replay of a motion (``t`` (N,) s, ``q`` (N, dof) rad): a self-contained HTML file
    (``bravo7.viewer.View.save_html``) that opens in a browser with no server, the arm's obstacles
    drawn, ``title`` written above the arm."""
    from ..viewer import View

    with View(robot, q=q[0]) as view:
        view.caption(title)
        return view.save_html(path, (t, q, tau))


def animate(
    robot: Robot,
    q: np.ndarray,
    path: pathlib.Path,
    title: str,
    frames: int,
    line: Optional[np.ndarray] = None,
    t: Optional[np.ndarray] = None,
    line_label: str = "planned line",
) -> None:
    """A GIF of the arm: side (x-z) and top (x-y) views of the frame origins, from ``fk_all``; a bar
    along the bottom edge grows with the frames (how far through ``q`` the frame is). Beside it,
    ``<name>_3d.html``: the motion's 3-D replay (:func:`write_replay`), at the times ``t`` (N,) s
    (default: the GIF's 12 frames per second over its frames). ``line`` (k, 3) m, a dashed path
    drawn in both views, keyed ``line_label``."""
    if t is None:
        picks = np.linspace(0, len(q) - 1, frames).round().astype(int)
        write_replay(robot, np.arange(frames) / 12.0, q[picks], path.with_name(f"{path.stem}_3d.html"), title)
    else:
        write_replay(robot, t, q, path.with_name(f"{path.stem}_3d.html"), title)
    plt = _pyplot()
    from matplotlib.lines import Line2D
    from PIL import Image  # matplotlib's own dependency

    picks = np.linspace(0, len(q) - 1, frames).round().astype(int)
    origins = robot.fk_all(q[picks])[:, :, :3, 3]  # (frames, bodies + tool, 3)
    lo, hi = origins.min(axis=(0, 1)) - 0.1, origins.max(axis=(0, 1)) + 0.1
    fig, (side, top) = plt.subplots(1, 2, figsize=(8, 4))
    for ax, (a, b), name in ((side, (0, 2), "side (x-z)"), (top, (0, 1), "top (x-y)")):
        ax.set_xlim(lo[a], hi[a])
        ax.set_ylim(lo[b], hi[b])
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("xyz"[a] + " (m)", fontsize=8)
        ax.set_ylabel("xyz"[b] + " (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if line is not None:
            ax.plot(line[:, a], line[:, b], "--", color="tab:green", lw=1)
    arms = [side.plot([], [], "o-", color="tab:blue", lw=3)[0], top.plot([], [], "o-", color="tab:blue", lw=3)[0]]
    tips = [side.plot([], [], "-", color="tab:orange", lw=1)[0], top.plot([], [], "-", color="tab:orange", lw=1)[0]]
    # The key, drawn once with the background: stand-in lines of the moving ones' styles.
    key = [Line2D([], [], marker="o", color="tab:blue", lw=3, label="arm (frame origins, base at 0)"), Line2D([], [], color="tab:orange", lw=1, label="jaw-tip path so far")]
    if line is not None:
        key.append(Line2D([], [], ls="--", color="tab:green", lw=1, label=line_label))
    key.append(Line2D([], [], color="0.5", lw=3, label="bar below: time through the run"))
    fig.subplots_adjust(top=0.86, bottom=0.22)
    fig.legend(handles=key, loc="lower center", fontsize=7, ncol=len(key), frameon=False, bbox_to_anchor=(0.5, 0.035))
    fig.suptitle(title, fontsize=11)
    # The frame's place as a bar, not as "frame k/N" in the title: a line costs nothing to draw, and
    # matplotlib's text a third of the GIF's time (the title redrawn per frame: 30 ms each).
    bar = fig.add_artist(Line2D([0.02, 0.02], [0.015, 0.015], transform=fig.transFigure, color="0.5", lw=3, solid_capstyle="butt"))

    def draw(k: int):
        for artist, trace, (a, b) in zip(arms, tips, ((0, 2), (0, 1))):
            artist.set_data(origins[k, :, a], origins[k, :, b])
            trace.set_data(origins[: k + 1, -1, a], origins[: k + 1, -1, b])
        bar.set_xdata([0.02, 0.02 + 0.96 * (k + 1) / frames])

    # The axes, ticks, grid and static line are the same in every frame: drawn once, then each frame
    # is that background with the arm, its trace and the bar drawn on it (blitting). Matplotlib's
    # FuncAnimation + PillowWriter drew the whole figure twice per frame, 80 % of a scenario's time.
    # The moving lines stay inside the axes (0.1 m of margin), clear of the spines and ticks drawn
    # after them in a full draw, so the frames are the same pixels as before.
    moving = [(side, arms[0]), (side, tips[0]), (top, arms[1]), (top, tips[1])]
    for _, artist in moving:
        artist.set_animated(True)
    bar.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    width, height = canvas.get_width_height()
    pixels = []
    for k in range(frames):
        draw(k)
        canvas.restore_region(background)
        for ax, artist in moving:
            ax.draw_artist(artist)
        fig.draw_artist(bar)
        # One 32-bit word per pixel, R in the low byte (RGBA in memory, read little-endian).
        pixels.append(np.frombuffer(bytes(canvas.buffer_rgba()), dtype="<u4").reshape(height, width))
    plt.close(fig)
    if all(int((p >> 24).min()) == 255 for p in pixels):  # every frame opaque (the lowest alpha 255)
        images = _shared_palette([p & 0xFFFFFF for p in pixels])
    else:  # as before: Pillow's palette per frame, an opaque frame as RGB (as matplotlib's PillowWriter keeps it)
        rgba = [Image.frombuffer("RGBA", (width, height), p.tobytes(), "raw", "RGBA", 0, 1) for p in pixels]
        images = [image.convert("RGB") if int((p >> 24).min()) == 255 else image for image, p in zip(rgba, pixels)]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / 12), loop=0)  # 12 frames/s


def _shared_palette(frames: Sequence[np.ndarray]) -> list[Any]:
    """Opaque frames (``r | g << 8 | b << 16`` per pixel) as palette images that share one palette:
    every colour of the frames when there are at most 256, else the 256 most common (counted on
    every other row and column), each other colour drawn as its nearest (RGB distance) of those.
    Pillow's GIF writer picked an adaptive palette per RGB frame, ~70 % of a GIF's time;
    the drawings have few colours (the figure's, and the antialiased edges between them), so one
    palette loses little: a mean error below 0.1 of 255 per channel where Pillow's own shared
    palette (``quantize(palette=...)``, a coarse colour cache) was 2.8."""
    from PIL import Image

    present = np.zeros(1 << 24, bool)
    for frame in frames:
        present[frame] = True
    colours = np.flatnonzero(present).astype(np.uint32)
    if len(colours) <= 256:
        palette = colours
    else:
        seen, counts = np.unique(np.concatenate([f[::2, ::2].ravel() for f in frames]), return_counts=True)
        palette = seen[np.argsort(counts, kind="stable")[::-1][:256]]

    def channels(words: np.ndarray) -> np.ndarray:
        return np.stack([words & 255, (words >> 8) & 255, (words >> 16) & 255], axis=-1).astype(np.int32)

    ours, theirs = channels(palette), channels(colours)
    nearest = np.empty(len(colours), np.uint8)
    for start in range(0, len(colours), 4096):  # in blocks: a (colours × 256 × 3) array at once is large
        block = theirs[start : start + 4096]
        nearest[start : start + 4096] = ((block[:, None, :] - ours[None, :, :]) ** 2).sum(axis=-1).argmin(axis=1)
    index = np.zeros(1 << 24, np.uint8)
    index[colours] = nearest
    flat = ours.astype(np.uint8).ravel().tolist()
    images = []
    for frame in frames:
        image = Image.fromarray(index[frame], "P")
        image.putpalette(flat)
        images.append(image)
    return images


def _begin(out_dir) -> tuple[Any, pathlib.Path]:
    """A scenario's start: pyplot, and its output folder (created)."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return _pyplot(), out


def _save(fig, path: pathlib.Path) -> pathlib.Path:
    """Lays out, writes (PNG, 90 dpi) and closes ``fig``; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    _pyplot().close(fig)
    return path


def _legend(ax, **kwargs) -> None:
    """A legend, when the axes have labelled lines (a run that diverged draws none)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def plot_joints(axes, t: np.ndarray, q: np.ndarray, title: str, continuous: Optional[Sequence[bool]] = None) -> None:
    """Joint angles over time; the joints flagged ``continuous`` (``robot.continuous``: no end stops)
    drawn wrapped to [−π, π), as a dial would show them, instead of climbing without bound."""
    for i in range(q.shape[1]):
        qi = q[:, i]
        if continuous is not None and continuous[i]:
            qi = np.mod(qi + np.pi, 2 * np.pi) - np.pi
            # No line across a wrap: break it where the angle jumps by more than π.
            qi = np.where(np.abs(np.diff(qi, prepend=qi[0])) > np.pi, np.nan, qi)
        axes.plot(t, qi, label=f"q{i + 1}" + (" (wrapped)" if continuous is not None and continuous[i] else ""))
    axes.set_title(title, fontsize=9)
    axes.set_xlabel("t (s)")
    axes.set_ylabel("rad")
    axes.grid(alpha=0.3)
