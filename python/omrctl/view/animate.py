"""Animated top view of a recorded run: the robot and its wheels, the reference, the
trail, and each tracking error against its funnel.

``animate(result, "run.gif")`` draws, frame by frame from a :class:`omrctl.loop.SimResult`
(a run just made, or one loaded with :meth:`SimResult.from_npz`):

* left, the floor seen from above: the reference path xi_d (dashed), the path so far
  (the trail), the reference point now, and the robot at its pose -- the chassis circle
  of radius l, a heading mark, and the three wheels at the angles phi_i of (6), drawn
  along their rolling directions t_i;
* right, the true tracking errors e_i = xi_i - xi_d,i (13) with the funnel +-rho_i (15)
  shaded, and a cursor at the frame's time, on a symmetric log scale (linear within a
  tenth of the narrowest funnel) so that metres and millimetres both show.

The file type follows the suffix: ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg`` on
PATH).  Figures are drawn on matplotlib's Agg canvas, so this works headless and never
touches pyplot's global state; matplotlib is imported only when a figure is drawn
(the command ``omrctl animate`` is :mod:`omrctl.app.animate_command`).
"""

from __future__ import annotations

import math
import shutil
import subprocess
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from ..core.progress import Progress
from ..loop import SimResult
from ..world.plant import PHI, PlantParams

__all__ = [
    "animate",
    "ffmpeg_available",
    "frame_indices",
    "robot_outline",
    "symlog_axis",
    "write_video",
]

FloatArray = npt.NDArray[np.float64]

_ERR_LABELS = ("$e_1$ [m]", "$e_2$ [m]", r"$e_3$ [rad]")


class _Geometry(Protocol):
    @property
    def r(self) -> float: ...
    @property
    def l(self) -> float: ...


def ffmpeg_available() -> bool:
    """Whether matplotlib can write MP4 here (``ffmpeg`` on PATH)."""
    return shutil.which("ffmpeg") is not None


def frame_indices(t: FloatArray, fps: float, speed: float = 1.0) -> npt.NDArray[np.intp]:
    """Sample index of each frame: frame k shows the last sample at or before
    ``t_0 + k speed / fps`` (the final sample is always the last frame)."""
    if not (fps > 0.0 and math.isfinite(fps)):
        raise ValueError(f"fps must be positive, got {fps!r}")
    if not (speed > 0.0 and math.isfinite(speed)):
        raise ValueError(f"speed must be positive, got {speed!r}")
    ts = np.asarray(t, dtype=np.float64)
    if ts.size == 0:
        raise ValueError("result has no samples")
    n = math.floor((ts[-1] - ts[0]) * fps / speed + 1e-9) + 1
    times = ts[0] + np.arange(n) * (speed / fps)
    idx = np.searchsorted(ts, times + 1e-12, side="right") - 1
    idx = np.clip(idx, 0, ts.size - 1)
    if idx[-1] != ts.size - 1:
        idx = np.append(idx, ts.size - 1)
    out: npt.NDArray[np.intp] = idx.astype(np.intp)
    return out


def robot_outline(
    pose: Sequence[float] | FloatArray, robot: _Geometry
) -> tuple[FloatArray, list[FloatArray], FloatArray]:
    """The robot's drawing at ``pose = (x, y, theta)``: the chassis centre (2,), the
    three wheels as rectangles (4, 2) -- length 2r along t_i, width 0.8 r along n_i,
    centred at ``l n_i`` -- and the heading mark's end points (2, 2)."""
    x, y, th = (float(v) for v in pose)
    centre = np.array([x, y])
    wheels = []
    for p in PHI:
        a = th + p
        n = np.array([math.cos(a), math.sin(a)])
        tv = np.array([-math.sin(a), math.cos(a)])
        c = centre + robot.l * n
        hr, hw = robot.r, 0.4 * robot.r
        wheels.append(
            np.array([c + hr * tv + hw * n, c - hr * tv + hw * n, c - hr * tv - hw * n, c + hr * tv - hw * n])
        )
    head = np.array([centre, centre + 0.6 * robot.l * np.array([math.cos(th), math.sin(th)])])
    return centre, wheels, head


def _limits(result: SimResult, robot: _Geometry) -> tuple[float, float, float, float]:
    pts = np.vstack([result.xi[:, :2], result.xi_d[:, :2]])
    pts = pts[np.isfinite(pts).all(axis=1)]
    if pts.size == 0:
        raise ValueError("result has no finite pose to draw")
    pad = robot.l + 2.0 * robot.r
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    half = 0.5 * float(max(hi - lo))
    mid = 0.5 * (lo + hi)
    return float(mid[0] - half), float(mid[0] + half), float(mid[1] - half), float(mid[1] + half)


def animate(
    result: SimResult,
    path: str | Path,
    *,
    robot: _Geometry | None = None,
    fps: float = 12.0,
    speed: float = 1.0,
    dpi: int = 80,
    size: tuple[float, float] = (9.0, 4.5),
    title: str | None = None,
    progress: bool | None = None,
) -> Path:
    """Write the animation of ``result`` to ``path`` (``.gif`` or ``.mp4``).

    Args:
        result: the recorded run.
        robot: the geometry (r, l) to draw (default Section 4's).
        fps: frames per second of the file.
        speed: simulated seconds per second of the file.
        dpi, size: resolution and figure size [in].
        title: figure title (default: the result's label).
        progress: progress bar on stderr (None: on a TTY for long renders).
    """
    out = _check_path(path)
    if not (isinstance(dpi, int) and dpi > 0):
        raise ValueError(f"dpi must be a positive integer, got {dpi!r}")
    geo: _Geometry = robot if robot is not None else PlantParams()
    idx = frame_indices(result.t, fps, speed)
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("omrctl.view.animate needs matplotlib (pip install matplotlib)") from exc
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    canvas: Any = FigureCanvasAgg(fig)  # its blitting methods are untyped
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.15))
    ax = fig.add_subplot(grid[:, 0])
    err_axes = [fig.add_subplot(grid[k, 1]) for k in range(3)]
    fig.suptitle(title if title is not None else (result.label or "closed-loop run"), fontsize=10)
    artists = _draw_static(ax, err_axes, result, result.tracking_error, geo)
    # lay out and draw the static part once, then blit the moving artists onto it
    canvas.draw()
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)
    moving = _moving(artists)

    def frames() -> Iterator[npt.NDArray[np.uint8]]:
        for i in idx.tolist():
            canvas.restore_region(background)
            _draw_frame(artists, result, int(i), geo)
            for artist in moving:
                artist.axes.draw_artist(artist)
            yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    return write_video(frames(), out, fps, total=len(idx), progress=progress, label="animate")


def _check_path(path: str | Path) -> Path:
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"path must end in .gif or .mp4, got {str(out)!r}")
    if suffix == ".mp4" and not ffmpeg_available():
        raise RuntimeError("writing .mp4 needs ffmpeg on PATH; write a .gif instead")
    return out


def write_video(
    frames: Iterable[npt.NDArray[np.uint8]],
    path: str | Path,
    fps: float,
    *,
    total: int | None = None,
    progress: bool | None = None,
    label: str = "frames",
) -> Path:
    """Write RGB frames (H, W, 3) of uint8 to ``path``: a looping GIF (Pillow, one
    adaptive palette per frame) or, for ``.mp4``, H.264 through ``ffmpeg``."""
    out = _check_path(path)
    if not (fps > 0.0 and math.isfinite(fps)):
        raise ValueError(f"fps must be positive, got {fps!r}")
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = Progress(
        total if total is not None else 1,
        enabled=progress if total is not None else False,
        label=label,
        min_seconds=1.0,
    )
    count = 0
    if out.suffix.lower() == ".gif":
        from PIL import Image

        images = []
        for frame in frames:
            images.append(
                Image.fromarray(np.ascontiguousarray(frame), "RGB").quantize(colors=128, dither=Image.Dither.NONE)
            )
            count += 1
            if count >= bar.next_check:
                bar.update(count)
        if not images:
            raise ValueError("no frames to write")
        images[0].save(out, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0, disposal=1)
    else:
        proc: subprocess.Popen[bytes] | None = None
        for frame in frames:
            f = np.ascontiguousarray(frame[: frame.shape[0] // 2 * 2, : frame.shape[1] // 2 * 2])
            if proc is None:
                h, w = f.shape[:2]
                proc = subprocess.Popen(
                    [
                        "ffmpeg",
                        "-loglevel",
                        "error",
                        "-y",
                        "-f",
                        "rawvideo",
                        "-pix_fmt",
                        "rgb24",
                        "-s",
                        f"{w}x{h}",
                        "-r",
                        f"{fps:g}",
                        "-i",
                        "-",
                        "-pix_fmt",
                        "yuv420p",
                        "-vcodec",
                        "libx264",
                        str(out),
                    ],
                    stdin=subprocess.PIPE,
                )
            assert proc.stdin is not None
            proc.stdin.write(f.tobytes())
            count += 1
            if count >= bar.next_check:
                bar.update(count)
        if proc is None:
            raise ValueError("no frames to write")
        assert proc.stdin is not None
        proc.stdin.close()
        if proc.wait() != 0:
            raise RuntimeError(f"ffmpeg failed writing {out}")
    bar.close(count)
    return out


def symlog_axis(ax: Any, thresh: float, lim: float) -> None:
    """A symmetric log y axis on [-lim, lim], linear within +-thresh, ticked at 0 and
    at 1 and 3 times the powers of ten between."""
    ax.set_yscale("symlog", linthresh=thresh)
    ax.set_ylim(-lim, lim)
    k0, k1 = math.floor(math.log10(thresh)), math.floor(math.log10(lim))
    marks = [m * 10.0**k for k in range(k0, k1 + 1) for m in (1.0, 3.0)]
    decades = [v for v in marks if thresh < v <= lim]
    ticks = [-d for d in reversed(decades)] + [0.0] + decades
    ax.set_yticks(ticks, [f"{v:g}" for v in ticks])


def _draw_static(ax: Any, err_axes: list[Any], result: SimResult, e: FloatArray, geo: _Geometry) -> dict[str, Any]:
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon

    x0, x1, y0, y1 = _limits(result, geo)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("$x_p$ [m]")
    ax.set_ylabel("$y_p$ [m]")
    ax.plot(result.xi_d[:, 0], result.xi_d[:, 1], "k--", lw=1.0, label=r"reference $\xi_d$")
    (trail,) = ax.plot([], [], color="tab:blue", lw=1.4, label="path", animated=True)
    (ref_pt,) = ax.plot([], [], "ks", ms=4, label="reference now", animated=True)
    chassis = CirclePatch(
        (0.0, 0.0), geo.l, facecolor="tab:orange", alpha=0.25, edgecolor="tab:orange", lw=1.2, animated=True
    )
    ax.add_patch(chassis)
    wheels = [Polygon(np.zeros((4, 2)), closed=True, color="0.15", animated=True) for _ in PHI]
    for w in wheels:
        ax.add_patch(w)
    (head,) = ax.plot([], [], color="tab:red", lw=2.0, animated=True)
    ax.legend(handles=[ax.lines[0], trail, ref_pt], loc="upper right", fontsize=7)
    cursors = []
    for k, axe in enumerate(err_axes):
        rho = result.rho[:, k]
        axe.fill_between(result.t, -rho, rho, color="0.85", lw=0, label=r"funnel $\pm\rho_i$")
        axe.plot(result.t, e[:, k], color="tab:blue", lw=1.0)
        axe.set_ylabel(_ERR_LABELS[k], fontsize=8)
        finite = rho[np.isfinite(rho) & (rho > 0.0)]
        err = np.abs(e[:, k])
        err = err[np.isfinite(err)]
        lim = 1.1 * max(float(np.max(finite)) if finite.size else 1.0, float(np.max(err)) if err.size else 0.0)
        # symmetric log scale, linear within a tenth of the smallest funnel width: the
        # start (tenths of a metre) and the tail (millimetres) both stay readable
        symlog_axis(axe, 0.1 * float(np.min(finite)) if finite.size else 1e-3, lim)
        axe.set_xlim(float(result.t[0]), float(result.t[-1]))
        axe.tick_params(labelsize=7)
        axe.grid(True, alpha=0.3)
        cursors.append(axe.axvline(float(result.t[0]), color="tab:red", lw=1.0, animated=True))
    err_axes[0].legend(loc="upper right", fontsize=7)
    err_axes[-1].set_xlabel("t [s]")
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=8, animated=True)
    return {
        "trail": trail,
        "ref": ref_pt,
        "chassis": chassis,
        "wheels": wheels,
        "head": head,
        "cursors": cursors,
        "clock": clock,
    }


def _moving(a: dict[str, Any]) -> list[Any]:
    return [a["trail"], a["ref"], a["chassis"], *a["wheels"], a["head"], *a["cursors"], a["clock"]]


def _draw_frame(a: dict[str, Any], result: SimResult, i: int, geo: _Geometry) -> None:
    a["trail"].set_data(result.xi[: i + 1, 0], result.xi[: i + 1, 1])
    a["ref"].set_data([result.xi_d[i, 0]], [result.xi_d[i, 1]])
    pose = result.xi[i]
    if np.isfinite(pose).all():
        centre, wheels, head = robot_outline(pose, geo)
        a["chassis"].center = (float(centre[0]), float(centre[1]))
        for patch, poly in zip(a["wheels"], wheels, strict=True):
            patch.set_xy(poly)
        a["head"].set_data(head[:, 0], head[:, 1])
    ti = float(result.t[i])
    for c in a["cursors"]:
        c.set_xdata([ti, ti])
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = float(np.nanmax(np.abs(result.xi[i] - result.xi_d[i]) / result.rho[i]))
    a["clock"].set_text(f"t = {ti:5.2f} s   max |e|/rho = {ratio:.2f}")


# --------------------------------------------------------------------------- command line
