"""Animations of simulated runs: the plant (the cart on its track and the pole), the time and the input.

What a frame shows is the scene of the runs' plant (:mod:`pendulum.paper._scenes`: the cart-pole, the
double cart-pole, the Furuta pendulum; any other plant's coordinates traced against time).  The pole is
drawn as the uniform rod of the paper's plant: length ``2 l`` from the pivot, so that its centre of mass is
at ``l``.  Frames are taken from the run's output grid at multiples of ``1 / fps`` (nearest output time),
so the output spacing must be at most ``1 / fps``.

A GIF is streamed: each frame is drawn, put on one palette (the first frame's)
and written, so memory does not grow with the number of frames; it is written
to a temporary name and moved into place when complete.
"""

from __future__ import annotations

import contextlib
import shutil
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from pendulum._files import atomic_path
from pendulum.errors import InputError, InputTypeError
from pendulum.paper._scenes import scene_of
from pendulum.simulation import Trajectory

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not with the package
    from matplotlib.figure import Figure

__all__ = ["animation_frame_times", "cart_pole_frame", "save_animation"]

#: Most pixels of one animation frame (about a 4K screen, 3840 x 2160).  Memory goes with the pixels of a
#: frame, not with their number (the Agg canvas, the previous frame, its palette indices).  Measured peak RSS
#: of ``pendulum animate``: 105 MB at the default dpi 80 (0.18 megapixels, 31 or 361 frames alike), 224 MB
#: at dpi 530 (one row, 8.3 megapixels), 301 MB at dpi 380 with --compare (8.3 megapixels).
MAX_FRAME_PIXELS = 8_300_000


def animation_frame_times(t, fps: float = 30.0) -> np.ndarray:
    """Indices into the output times ``t`` of the frames of an animation at ``fps`` frames per second.

    Frame ``k`` shows the output time nearest to ``t[0] + k / fps``, for every
    such time up to ``t[-1]``: ``floor((t[-1] - t[0]) fps) + 1`` frames.

    Parameters
    ----------
    t : array_like, shape (N,)
        Output times of the run, s, increasing.
    fps : float
        Frames per second (> 0).

    Returns
    -------
    numpy.ndarray of int

    Raises
    ------
    ValueError
        If ``fps`` is not positive, or the output grid is coarser than ``1 / fps``.

    Examples
    --------
    >>> animation_frame_times([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], fps=50.0).tolist()
    [0, 2, 4]
    """
    t = np.asarray(t, dtype=float)
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and np.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be a positive number of frames per second, got {fps!r}")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise InputError("t must be at least two increasing output times")
    spacing = float(np.max(np.diff(t)))
    if spacing > 1.0 / fps * (1 + 1e-9):
        raise InputError(
            f"the output grid ({spacing:.4g} s) is coarser than one frame ({1 / fps:.4g} s); "
            "simulate with more output times"
        )
    n_frames = int(np.floor((t[-1] - t[0]) * fps * (1 + 1e-12))) + 1
    wanted = t[0] + np.arange(n_frames) / fps
    right = np.clip(np.searchsorted(t, wanted), 1, t.size - 1)
    nearer_left = (wanted - t[right - 1]) <= (t[right] - wanted)
    return np.where(nearer_left, right - 1, right)


def _check_runs(runs) -> list[tuple[str, Trajectory]]:
    runs = list(runs)
    if not runs:
        raise InputError("runs must hold at least one (label, Trajectory) pair")
    for label, traj in runs:
        if not isinstance(label, str) or not isinstance(traj, Trajectory):
            raise InputTypeError(
                f"runs must be (str, Trajectory) pairs, got ({type(label).__name__}, {type(traj).__name__})"
            )
    names = {traj.plant.name for _, traj in runs}
    if len(names) > 1:  # one scene draws every row
        raise InputError(f"the runs must be of one plant, got {', '.join(sorted(names))}")
    t = runs[0][1].t
    if any(traj.t.shape != t.shape or not np.array_equal(traj.t, t) for _, traj in runs[1:]):
        raise InputError("the runs must share their output times (simulate them with the same t_final and n_points)")
    return runs


def _check_frame_size(fig: Figure, dpi: float) -> None:
    """ValueError if a frame of ``fig`` at ``dpi`` has more than :data:`MAX_FRAME_PIXELS` pixels (before drawing)."""
    width, height = (int(side * dpi) for side in fig.get_size_inches())  # as Agg sizes its canvas
    if width * height > MAX_FRAME_PIXELS:
        most = int(dpi * (MAX_FRAME_PIXELS / (width * height)) ** 0.5)
        raise InputError(
            f"dpi {dpi:g} makes frames of {width} x {height} pixels, more than the {MAX_FRAME_PIXELS:,} "
            f"of an animation frame; use dpi {most} or less"
        )


class _GifStream:
    """A GIF written frame by frame to an open file: one palette (the first frame's), changed regions only.

    matplotlib's ``PillowWriter`` keeps every frame in memory until the end (361 frames took 409 MB);
    here only the previous frame is kept.  The blocks come from pillow's GIF helpers ``getheader``
    and ``getdata`` (the header with the global palette and the NETSCAPE2.0 loop, then one graphic
    control extension with the frame's duration and one image block per frame).  Each frame after
    the first is the rectangle that changed, its pixels mapped to the nearest palette colour exactly
    (pillow's own mapping to a given palette is approximate: it turned the white background grey).
    """

    def __init__(self, file, fps: float) -> None:
        self.file, self.fps = file, fps
        self.colors = self.previous = self.indices = None
        self.count = 0

    def _duration_ms(self) -> int:
        """This frame's duration: the GIF counts hundredths of a second, so round the running total."""
        k = self.count
        return 10 * (round((k + 1) * 100 / self.fps) - round(k * 100 / self.fps))

    def _nearest(self, pixels: np.ndarray) -> np.ndarray:
        """Palette index of each of the RGBA ``pixels`` (viewed as uint32): the nearest palette colour.

        In blocks of 2^20 pixels, so that the sort (with its int64 indices) does not grow with the frame.
        """
        flat = pixels.reshape(-1)
        out = np.empty(flat.shape, dtype=np.uint8)
        for start in range(0, flat.size, 1 << 20):
            unique, inverse = np.unique(flat[start : start + (1 << 20)], return_inverse=True)
            channels = np.stack([unique & 255, (unique >> 8) & 255, (unique >> 16) & 255], axis=1).astype(np.int32)
            nearest = np.argmin(((channels[:, None, :] - self.colors[None, :, :]) ** 2).sum(axis=2), axis=1)
            out[start : start + inverse.size] = nearest[inverse]
        return out.reshape(pixels.shape)

    def add(self, rgba: np.ndarray) -> None:
        """Write one frame, a C-contiguous (H, W, 4) uint8 array (the Agg canvas) of the size of the first."""
        from PIL import GifImagePlugin, Image

        pixels = rgba.view(np.uint32)[..., 0]  # one number a pixel: one comparison finds the changes
        if self.previous is None:  # the scene's colours are all in its first frame
            palette = Image.fromarray(rgba[..., :3]).quantize(colors=256).getpalette()
            self.colors = np.array(palette, dtype=np.int32).reshape(-1, 3)
            self.previous, self.indices = pixels.copy(), self._nearest(pixels)
            box = (slice(None), slice(None))
        else:  # only the rectangle that changed, and only its changed pixels mapped again
            changed = pixels != self.previous
            rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
            # an unchanged frame still needs a block, for its duration: one pixel
            box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)) if rows.size else (slice(1), slice(1))
            inside = changed[box]
            self.indices[box][inside] = self._nearest(pixels[box][inside])
            self.previous[box] = pixels[box]
        frame = Image.fromarray(self.indices[box], mode="P")
        frame.putpalette(self.colors.astype(np.uint8).tobytes())
        offset = (int(box[1].start or 0), int(box[0].start or 0))
        if self.count == 0:
            header, _ = GifImagePlugin.getheader(frame, None, {"loop": 0, "duration": self._duration_ms()})
            self.file.write(b"".join(header))
        self.file.write(b"".join(GifImagePlugin.getdata(frame, offset, duration=self._duration_ms())))
        self.count += 1

    def close(self) -> None:
        self.file.write(b";")  # the GIF trailer


class _Mp4Stream:
    """An H.264 MP4 written frame by frame through ffmpeg's standard input (raw RGBA frames, no copies kept)."""

    def __init__(self, path: str, fps: float, width: int, height: int) -> None:
        import subprocess

        ffmpeg = shutil.which("ffmpeg")
        if ffmpeg is None:
            raise OSError("an .mp4 needs ffmpeg, which is not installed (Debian: apt-get install ffmpeg)")
        self.process = subprocess.Popen(
            [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{width}x{height}",
             "-r", f"{fps:g}", "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p",
             "-c:v", "libx264", "-f", "mp4", path],
            stdin=subprocess.PIPE, stderr=subprocess.PIPE,
        )  # fmt: skip

    def add(self, rgba: np.ndarray) -> None:
        """Send one (H, W, 4) uint8 frame."""
        self.process.stdin.write(memoryview(np.ascontiguousarray(rgba)).cast("B"))

    def close(self) -> None:
        """Finish the file; OSError with ffmpeg's message if it failed."""
        self.process.stdin.close()
        with self.process.stderr:
            error = self.process.stderr.read().decode(errors="replace").strip()
        if self.process.wait() != 0:
            raise OSError(f"ffmpeg failed: {error.splitlines()[-1] if error else 'no message'}")

    def abort(self) -> None:
        self.process.kill()
        self.process.wait()
        for pipe in (self.process.stdin, self.process.stderr):
            with contextlib.suppress(OSError):  # a broken pipe to the killed ffmpeg
                pipe.close()


def save_animation(
    runs: Sequence[tuple[str, Trajectory]], path: str, *, fps: float = 30.0, dpi: float = 80.0, progress: bool = False
) -> np.ndarray:
    """Write an animation of one or more runs, one row each (track, cart, pole, time and force): GIF or MP4.

    The rows show the runs' plant: the cart-pole, the double cart-pole (cart and two links) and the Furuta
    pendulum (its arm from above and its pendulum seen along the arm) are drawn as mechanisms; another
    plant's coordinates and input are traced against time (:mod:`pendulum.paper._scenes`).
    Each frame is drawn (matplotlib, Agg), put on the first frame's palette and written at once,
    so memory stays that of one frame whatever their number.  The GIF is written to a temporary
    name beside ``path`` and moved into place when complete: an error or Ctrl-C leaves an old
    file at ``path`` as it was.

    Parameters
    ----------
    runs : sequence of (str, Trajectory)
        Row titles and runs; the runs must be of one plant and share their output times.
    path : str
        The file to write: a ``.gif``, or an ``.mp4`` (H.264, through ffmpeg, which must be installed).
    fps : float
        Frames per second; the frames are :func:`animation_frame_times`.
    dpi : float
        Resolution of the frames (at most :data:`MAX_FRAME_PIXELS` pixels a frame).
    progress : bool
        Show a progress bar of the frames on stderr (tqdm; only if stderr is a terminal).

    Returns
    -------
    numpy.ndarray of int
        The output index of each frame written.

    Raises
    ------
    TypeError
        If ``runs`` is not (label, Trajectory) pairs.
    ValueError
        If the runs are of different plants or do not share their output times, the grid is coarser
        than a frame, or a frame would have more than :data:`MAX_FRAME_PIXELS` pixels.
    OSError
        If the file cannot be written.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from pendulum import EnergyLQR, simulate
    >>> traj = simulate([0.01, np.pi, 0, 0], 0.5, controller=EnergyLQR(), n_points=51)
    >>> path = os.path.join(tempfile.mkdtemp(), "swingup.gif")
    >>> len(save_animation([("energy-LQR", traj)], path, fps=10.0, dpi=30.0))
    6
    """
    runs = _check_runs(runs)
    frames = animation_frame_times(runs[0][1].t, fps)
    fig, draw = scene_of(runs, dpi)
    _check_frame_size(fig, dpi)
    # The layout is computed once and then frozen: only the plant's artists and the text move; each frame
    # is drawn once (FuncAnimation would draw it three times).
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    mp4 = str(path).lower().endswith(".mp4")
    with atomic_path(path) as temporary, open(temporary, "wb") as file:
        if mp4:
            width, height = (int(v) for v in fig.canvas.get_width_height())
            stream = _Mp4Stream(temporary, fps, width, height)
        else:
            stream = _GifStream(file, fps)
        try:
            with tqdm(total=len(frames), desc="frames", unit="frame", disable=not (progress and sys.stderr.isatty()),
                      leave=False) as bar:  # fmt: skip
                for i in frames:
                    draw(int(i))
                    fig.canvas.draw()
                    stream.add(np.asarray(fig.canvas.buffer_rgba()))
                    bar.update()
        except BaseException:
            if mp4:
                stream.abort()
            raise
        stream.close()
    return frames


def cart_pole_frame(runs: Sequence[tuple[str, Trajectory]], t: float, *, dpi: float = 100.0) -> Figure:
    """One still frame of :func:`save_animation`: every run at the output time nearest ``t``.

    Despite its name (the cart-pole's was the first), it draws the runs' plant, whichever it is, as
    :func:`save_animation` does.

    Parameters
    ----------
    runs : sequence of (str, Trajectory)
        Row titles and runs of one plant sharing their output times.
    t : float
        Time of the frame, s, within the runs.
    dpi : float
        Resolution.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        If ``runs`` is not (label, Trajectory) pairs.
    ValueError
        If ``t`` is outside the runs, or the runs are of different plants or do not share their output times.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import simulate
    >>> fig = cart_pole_frame([("law (9)", simulate([0.01, np.pi, 0, 0], 2.0))], 1.0)
    >>> fig.axes[0].texts[0].get_text().splitlines()[0]
    't =   1.00 s'

    The Furuta pendulum balanced by its LQR: its arm from above, its pendulum seen along the arm:

    >>> import pendulum
    >>> furuta = pendulum.plant("furuta")
    >>> run = simulate([0, 0.1, 0, 0], 1.0, params=furuta.Params(), controller=pendulum.LQR(params=furuta.Params()))
    >>> [ax.get_title(loc="left") for ax in cart_pole_frame([("furuta: LQR", run)], 0.5).axes]
    ['furuta: LQR: from above', 'along the arm']
    """
    runs = _check_runs(runs)
    times = runs[0][1].t
    if not (isinstance(t, (int, float)) and times[0] <= t <= times[-1]):
        raise InputError(f"t must be a time within the runs, {times[0]:g} to {times[-1]:g} s, got {t!r}")
    fig, draw = scene_of(runs, dpi)
    draw(int(np.argmin(np.abs(times - t))))
    return fig
