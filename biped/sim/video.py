"""Video of a SimWorld: off-screen frames from its side camera, at a frame rate in sim time.

    with VideoRecorder(world, "walk.mp4", fps=30) as video:
        for k in range(1, n + 1):
            world.set_targets(...)
            video.step_to(k * 0.008)      # steps the world, grabbing every frame it passes

Frame k shows the world at ``start + k / fps`` (to within one physics step), so a recording
over D seconds holds ceil(D * fps) frames whatever the caller's step size.  ``.mp4`` is
written by imageio with imageio-ffmpeg (H.264) as the frames come; ``.gif`` by Pillow at
close (GIF stores delays in 1/100 s, and Pillow merges identical consecutive frames, adding
up their delays).

The file is written as :func:`biped.files.atomic.atomic_open` writes: into a temporary file
beside it (a symlink followed to its file), renamed onto it at :meth:`VideoRecorder.close`;
a device or a pipe is written straight.  A writer that fails half-way (a full disk, ffmpeg
gone) stops the recording, not the walk: :attr:`VideoRecorder.failure` says why, the
temporary file is removed and :meth:`~VideoRecorder.close` returns None.

A GIF holds every frame whole (no motion compression): it is recorded at
:data:`GIF_FPS` frames per second and at most :data:`GIF_SIZE`, and an mp4 is the better
choice for anything longer than a few seconds.

Off-screen OpenGL: MuJoCo picks its GL backend once, from MUJOCO_GL, when it is first
imported.  If MUJOCO_GL is set it is used as is; if not, EGL then OSMesa are tried (each in a
child process, since a failed GL backend cannot be undone in-process) and the first that
renders is used.  When none works, or the writer is missing, :class:`VideoUnavailable` says
in one line what is missing and how to get it.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from types import TracebackType

import numpy as np

from biped.errors import UsageError
from biped.sim import SimUnavailable, require_mujoco
from biped.sim.world import CAMERA, SimWorld

__all__ = ["GIF_FPS", "GIF_SIZE", "VideoRecorder", "VideoUnavailable", "offscreen_gl",
           "open_viewer", "video_settings"]

#: a GIF's frame rate (GIF delays are in 1/100 s: 10 fps is exact) and largest size (w, h)
GIF_FPS = 10.0
GIF_SIZE = (320, 240)
MP4_FPS = 30.0
MP4_SIZE = (640, 480)


def video_settings(path: str | Path) -> tuple[float, int, int]:
    """(fps, width, height) biped records ``path`` at: an mp4 at 30 fps, 640 x 480; a GIF,
    which stores each frame whole, at 10 fps, 320 x 240 (a 10 s walk: a few MB, not 15)."""
    if Path(path).suffix.lower() == ".gif":
        return (GIF_FPS, *GIF_SIZE)
    return (MP4_FPS, *MP4_SIZE)

mujoco = require_mujoco()

_BACKENDS = ("egl", "osmesa")
_GL_HINT = {
    "egl": "EGL (e.g. apt install libegl1, or a GPU driver)",
    "osmesa": "OSMesa (e.g. apt install libosmesa6)",
}
_PROBE = (
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string(\n"
    "    '<mujoco><worldbody><geom size=\".1\"/></worldbody></mujoco>')\n"
    "r = mujoco.Renderer(m, 16, 16)\n"
    "r.update_scene(mujoco.MjData(m))\n"
    "r.render()\n"
    "r.close()\n"
)
_chosen_gl: str | None = None


class VideoUnavailable(SimUnavailable):
    """No off-screen OpenGL works, or the video writer is not installed."""


def offscreen_gl() -> str:
    """The GL backend the Renderer will use (egl, osmesa, glfw, ...), made ready in-process.

    Raises VideoUnavailable naming what is missing."""
    global _chosen_gl
    if _chosen_gl is not None:
        return _chosen_gl
    env = os.environ.get("MUJOCO_GL", "").strip().lower()
    if env:
        ok, why = _probe(env)
        if not ok:
            hint = f"install {_GL_HINT[env]}, or " if env in _GL_HINT else ""
            raise VideoUnavailable(f"off-screen rendering with MUJOCO_GL={env} fails ({why}); "
                                   f"{hint}unset MUJOCO_GL to try {' then '.join(_BACKENDS)}")
        _use_backend(env)
        _chosen_gl = env
        return env
    reasons = []
    for backend in _BACKENDS:
        ok, why = _probe(backend)
        if ok:
            _use_backend(backend)
            _chosen_gl = backend
            return backend
        reasons.append(f"MUJOCO_GL={backend}: {why}")
    raise VideoUnavailable("no off-screen OpenGL for video (" + "; ".join(reasons)
                           + "); install " + " or ".join(_GL_HINT[b] for b in _BACKENDS))


def _probe(backend: str) -> tuple[bool, str]:
    env = dict(os.environ, MUJOCO_GL=backend)
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                              text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as err:
        return False, str(err)
    if done.returncode == 0:
        return True, ""
    lines = [ln.strip() for ln in done.stderr.splitlines() if ln.strip()]
    return False, lines[-1] if lines else f"exit status {done.returncode}"


def _use_backend(backend: str) -> None:
    """Make the Renderer of this process use ``backend``.  MuJoCo chose its GL context class
    when it was imported (from MUJOCO_GL, then unset or different); PyOpenGL fixes its
    platform on first import, so the switch is possible only while PyOpenGL is not loaded
    with another platform."""
    from mujoco.rendering.classic import gl_context

    if backend in ("egl", "osmesa"):
        platform = os.environ.get("PYOPENGL_PLATFORM", "").lower()
        if "OpenGL" in sys.modules and platform not in ("", backend):
            raise VideoUnavailable(
                f"OpenGL is already loaded for {platform or 'another platform'} in this "
                f"process; start it with MUJOCO_GL={backend} to render off-screen")
        os.environ["MUJOCO_GL"] = backend
        if backend == "egl":
            from mujoco.egl import GLContext
        else:
            from mujoco.osmesa import GLContext
        gl_context.GLContext = GLContext


def _writer_check(path: Path) -> str:
    kind = path.suffix.lower()
    if kind == ".mp4":
        try:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as err:
            raise VideoUnavailable(f"writing {path.name} needs imageio and imageio-ffmpeg "
                                   f"({err}); pip install imageio imageio-ffmpeg") from None
    elif kind == ".gif":
        try:
            import PIL.Image  # noqa: F401
        except ImportError as err:
            raise VideoUnavailable(f"writing {path.name} needs Pillow ({err}); "
                                   "pip install pillow") from None
    else:
        raise UsageError("a video file ends in .mp4 or .gif", file=str(path))
    return kind


class VideoRecorder:
    """Frames of ``world`` from its side camera, every 1/fps s of sim time, into ``path``."""

    def __init__(self, world: SimWorld, path: str | Path, *, fps: float = 30.0,
                 width: int = 640, height: int = 480) -> None:
        from biped.files.atomic import resolve_target

        self.world = world
        self.path = Path(path)
        self.fps = float(fps)
        if not (math.isfinite(self.fps) and self.fps > 0):
            raise UsageError(f"{fps!r} must be a finite number > 0", key="fps")
        self._kind = _writer_check(self.path)
        max_w, max_h = world.model.vis.global_.offwidth, world.model.vis.global_.offheight
        for key, value, top in (("width", width, max_w), ("height", height, max_h)):
            if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= top \
                    or value % 2:
                raise UsageError(f"{value!r} must be an even number of pixels in 16..{top}",
                                 key=key)
        target = resolve_target(self.path, key="--video")
        self._real = target.path
        # where the frames go until close: a temporary file beside the real one (its
        # suffix kept: the writers choose the format by it), or a device straight
        self._tmp: Path | None = None if target.straight else self._real.with_name(
            f".{self._real.stem}.{os.getpid()}.tmp{self._real.suffix}")
        #: why the recording stopped before its end (None: it did not)
        self.failure: str | None = None
        #: sim time of the frame at which it stopped
        self.failed_at_s: float | None = None
        offscreen_gl()
        try:
            self._renderer = mujoco.Renderer(world.model, height, width)
        except Exception as err:  # noqa: BLE001 -- GL failures come as many types
            raise VideoUnavailable(f"cannot open an off-screen renderer: {err}") from None
        self._start = world.time
        self.frames = 0
        #: sim time of each frame grabbed (within one physics step after its instant)
        self.frame_times: list[float] = []
        self._gif_frames: list[np.ndarray] = []
        self._mp4 = None
        if self._kind == ".mp4":
            import imageio.v2 as imageio

            # macro_block_size 1: keep the size asked for (H.264 pads it itself).
            # ffmpeg's own log would print its command line on a failure: the failure is said
            # once, by biped.
            self._mp4 = imageio.get_writer(str(self._tmp or self._real), format="FFMPEG",
                                           mode="I", fps=self.fps, codec="libx264", quality=7,
                                           macro_block_size=1, pixelformat="yuv420p",
                                           ffmpeg_log_level="quiet")

    def next_frame_time(self) -> float:
        """When the next frame is due (never, once the recording failed)."""
        if self.failure is not None:
            return math.inf
        return self._start + self.frames / self.fps

    def step_to(self, t: float) -> None:
        """Step the world to ``t``, grabbing each frame whose instant lies before ``t``."""
        half_step = 0.5 * self.world.timestep
        while self.next_frame_time() < t - half_step:
            self.world.step_to(self.next_frame_time())
            self.capture()
        self.world.step_to(t)

    def capture(self) -> None:
        """Grab the world as it is now as the next frame."""
        if self.failure is not None:
            return
        m, d = self.world.model, self.world.data
        # mj_step leaves positions and cameras one step behind the state; bring them up to
        # date (this changes nothing the next step depends on).
        mujoco.mj_forward(m, d)
        try:
            self._renderer.update_scene(d, camera=CAMERA)
            image = self._renderer.render()
            if self._mp4 is not None:
                self._mp4.append_data(image)
            else:
                self._gif_frames.append(image.copy())
        except Exception as err:  # noqa: BLE001 -- ffmpeg fails as OSError, RuntimeError...
            self._fail(err)  # the recording stops; the walk (and the bus) go on
            return
        self.frame_times.append(self.world.time)
        self.frames += 1

    def _fail(self, err: BaseException) -> None:
        """Stop recording: say why, drop the writer and the partial file."""
        self.failure = _why(err)
        self.failed_at_s = self.world.time - self._start
        writer, self._mp4 = self._mp4, None
        if writer is not None:
            with contextlib.suppress(Exception):
                writer.close()
        self._gif_frames = []
        self._discard()

    def _discard(self) -> None:
        if self._tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                self._tmp.unlink()

    def close(self) -> Path | None:
        """Finish the file; returns its path (None: the recording failed, nothing written)."""
        try:
            if self._mp4 is not None:
                writer, self._mp4 = self._mp4, None
                writer.close()
            elif self._gif_frames and self.failure is None:
                from PIL import Image

                images = [Image.fromarray(f) for f in self._gif_frames]
                self._gif_frames = []
                images[0].save(self._tmp or self._real, format="GIF", save_all=True,
                               append_images=images[1:], duration=round(1000.0 / self.fps),
                               loop=0)
            if self.failure is None and self._tmp is not None and self._tmp.exists():
                os.replace(self._tmp, self._real)
        except Exception as err:  # noqa: BLE001 -- a full disk at the end: no video, said once
            if self.failure is None:
                self.failure = _why(err)
                self.failed_at_s = self.world.time - self._start
            self._discard()
        finally:
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None
        return None if self.failure is not None else self.path

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def _why(err: BaseException) -> str:
    """One line of what a writer's failure was (ffmpeg's messages run over many lines)."""
    if isinstance(err, OSError) and err.strerror:
        return err.strerror
    lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
    return re.sub(r"^\[Errno \d+\]\s*", "", lines[0]) if lines else type(err).__name__


def open_viewer(world: SimWorld):
    """MuJoCo's interactive passive viewer on ``world`` (a handle: ``sync()`` after steps,
    ``is_running()``, ``close()``), or VideoUnavailable where no display exists."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise VideoUnavailable("the interactive viewer needs a display (DISPLAY is not set); "
                               "record a video instead")
    try:
        import mujoco.viewer

        return mujoco.viewer.launch_passive(world.model, world.data)
    except Exception as err:  # noqa: BLE001 -- glfw errors come as many types
        raise VideoUnavailable(f"cannot open the MuJoCo viewer: {err}") from None
