"""Off-screen video of an episode: frames at a fixed rate of simulated time, text overlay, H.264.

:class:`VideoRecorder` is driven by the episode loop: ``on_step(k, info)`` after every control
step ``k`` (``k = 0`` after reset) renders the frames that are due, writes the time and the
active perturbation on them (PIL), and streams them to ffmpeg (imageio-ffmpeg, libx264,
yuv420p).  Frame ``j`` shows the state at simulated time ``j * speed / fps`` (rounded to the
control grid), so ``speed = 1`` plays in real time; an episode of length T gives
``floor(T fps / speed) + 1`` frames.  The file appears only when :meth:`close` succeeds (written
to a temporary name in the same folder, then renamed).

``quality="fast"`` (default) switches off MuJoCo's shadows, reflections and multisampling
for the recording (about 10x faster with the OSMesa software renderer, same geometry);
``"full"`` keeps the MJCF's visual settings.  Rendering reads the state and changes none
(the trajectory is the same with and without a recorder; a test checks it).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["VideoRecorder", "overlay_text", "perturbation_lines"]


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: fixed bitmap font
        return ImageFont.load_default()


def overlay_text(frame: np.ndarray, lines: Sequence[str], *, size: int | None = None) -> np.ndarray:
    """``frame`` (H, W, 3) uint8 with ``lines`` written on a dark band at the top."""
    from PIL import Image, ImageDraw

    h, w = frame.shape[:2]
    size = size or max(9, h // 34)
    font = _font(size)
    img = Image.fromarray(np.ascontiguousarray(frame))
    band = Image.new("RGBA", img.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(band)
    pad = max(2, size // 4)
    line_h = size + pad
    d.rectangle([0, 0, w, pad + line_h * len(lines)], fill=(0, 0, 0, 150))
    for i, text in enumerate(lines):
        d.text((pad + 1, pad + i * line_h), text, font=font, fill=(255, 255, 255, 255))
    out = Image.alpha_composite(img.convert("RGBA"), band).convert("RGB")
    return np.asarray(out)


def perturbation_lines(env, info: dict) -> list[str]:
    """Human-readable active perturbation at this step: masses, delay, disturbance, noise."""
    u = env.unwrapped
    specs = u.specs
    parts = []
    nominal = u.nominal_values()
    masses = info.get("masses") or {}
    changed = {k: v for k, v in masses.items() if abs(v - nominal[k]) > 1e-12 * max(1.0, abs(nominal[k]))}
    if changed:
        unit = " kg" if hasattr(u, "model") else ""
        parts.append("masses " + ", ".join(f"{k} {v:.3g}{unit} (x{v / nominal[k]:.3g})" for k, v in changed.items()))
    if getattr(u, "tau", 0.0) > 0:
        parts.append(f"delay {u.tau * 1e3:g} ms")
    dist = specs.get("disturbance")
    if dist is not None and dist.active:
        w = np.asarray(info.get("w", ()), dtype=float)
        name = dist.preset or "signal"
        gain = "" if dist.gain == 1.0 else f" x{dist.gain:g}"
        parts.append(f"disturbance {name}{gain} |w| = {float(np.linalg.norm(w)):.3g}")
    noise = specs.get("noise")
    if noise is not None and np.any(np.asarray(noise.std, dtype=float) > 0):
        std = np.asarray(noise.std, dtype=float)
        parts.append(f"noise std {float(std.max()):.3g}")
    if not parts:
        return ["nominal plant, no delay, no disturbance"]
    lines, cur = [], ""
    for p in parts:  # two parts per line at most
        if cur and len(cur) + len(p) > 46:
            lines.append(cur)
            cur = p
        else:
            cur = f"{cur}; {p}" if cur else p
    lines.append(cur)
    return lines


class VideoRecorder:
    """Record an episode of a MuJoCo env (``render_mode="rgb_array"``) to an MP4 file.

    Parameters
    ----------
    env : the environment (wrapped or not); its ``render()`` must return RGB frames.
    path : output file (``.mp4``).
    fps : frames per second of the video (default 30).
    speed : simulated seconds per video second (1 = real time).
    quality : "fast" or "full" (module docstring).
    title : optional text shown after the time on the first overlay line.
    crf : x264 constant rate factor (quality; lower is better, 23 default).
    overlay : write time and perturbation on the frames (default True).
    """

    def __init__(self, env, path: str | os.PathLike, *, fps: float = 30.0, speed: float = 1.0,
                 quality: str = "fast", title: str | None = None, crf: int = 23, overlay: bool = True):
        u = env.unwrapped
        if getattr(u, "render_mode", None) != "rgb_array":
            raise ValueError(f"video needs an env made with render_mode='rgb_array' (a MuJoCo env); "
                             f"{type(u).__name__} has render_mode {getattr(u, 'render_mode', None)!r}")
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be positive, got {fps!r}")
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be positive, got {speed!r}")
        if quality not in ("fast", "full"):
            raise ValueError(f"quality must be 'fast' or 'full', got {quality!r}")
        self.env = env
        self.path = Path(path)
        if self.path.suffix.lower() != ".mp4":
            raise ValueError(f"video file must end in .mp4, got {str(self.path)!r}")
        self.fps = float(fps)
        self.speed = float(speed)
        self.quality = quality
        self.title = title
        self.crf = int(crf)
        self.overlay = overlay
        self.frame_dt = self.speed / self.fps
        self._steps_per_frame = self.frame_dt / u.control_dt
        self._j = 0                   # next frame index
        self._writer = None
        self._tmp: Path | None = None
        self._prepared = False
        self.n_frames = 0
        self.render_s = 0.0
        self.encode_s = 0.0
        self.frame_shape: tuple[int, ...] | None = None

    # ---------------------------------------------------------------- frames
    def _due_step(self, j: int) -> int:
        return int(math.floor(j * self._steps_per_frame + 0.5 + 1e-9))

    def expected_frames(self, n_steps: int) -> int:
        """Frames of an episode of ``n_steps`` control steps."""
        j = 0
        while self._due_step(j) <= n_steps:
            j += 1
        return j

    def _prepare(self) -> None:
        u = self.env.unwrapped
        if hasattr(u, "set_render_quality"):
            u.set_render_quality(self.quality)
        frame = u.render()
        if frame is None:
            raise ValueError("env.render() returned no frame")
        self._prepared = True

    def _open(self, shape) -> None:
        import imageio.v2 as iio

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.stem}.{os.getpid()}.partial.mp4")
        self._writer = iio.get_writer(
            str(self._tmp), format="FFMPEG", fps=self.fps, codec="libx264", pixelformat="yuv420p",
            macro_block_size=2, ffmpeg_log_level="error", quality=None,
            output_params=["-crf", str(self.crf), "-preset", "veryfast"])
        self.frame_shape = tuple(shape)

    def on_step(self, k: int, info: dict) -> None:
        """Call after reset (``k = 0``) and after every control step ``k``."""
        if self._due_step(self._j) > k:
            return
        if not self._prepared:
            self._prepare()
        t0 = time.perf_counter()
        frame = self.env.unwrapped.render()
        if self.overlay:
            head = f"t = {info.get('t', 0.0):7.3f} s"
            if self.title:
                head += f"   {self.title}"
            if self.env.unwrapped.reference is not None:
                head += "   (green ghost: x_r)"
            frame = overlay_text(frame, [head] + perturbation_lines(self.env, info))
        t1 = time.perf_counter()
        if self._writer is None:
            if frame.shape[0] % 2 or frame.shape[1] % 2:
                raise ValueError(f"H.264 (yuv420p) needs even frame sizes, got {frame.shape[1]}x{frame.shape[0]}")
            self._open(frame.shape)
        while self._due_step(self._j) <= k:  # a long control step may owe several frames
            self._writer.append_data(frame)
            self._j += 1
            self.n_frames += 1
        self.render_s += t1 - t0
        self.encode_s += time.perf_counter() - t1

    def close(self, ok: bool = True) -> Path | None:
        """Finish the file; on ``ok`` rename it into place and return its path, else delete it."""
        w, self._writer = self._writer, None
        try:
            if w is not None:
                t0 = time.perf_counter()
                w.close()
                self.encode_s += time.perf_counter() - t0
        finally:
            tmp = self._tmp
            if tmp is not None and tmp.exists():
                if ok and self.n_frames:
                    os.replace(tmp, self.path)
                else:
                    tmp.unlink()
        if ok and not self.n_frames:
            raise ValueError("the episode produced no video frame")
        return self.path if ok else None

    @property
    def fps_rendered(self) -> float:
        """Frames per second of render + overlay + encode over the recording."""
        s = self.render_s + self.encode_s
        return self.n_frames / s if s > 0 else float("nan")

    def stats(self) -> dict[str, Any]:
        return {"path": str(self.path), "frames": self.n_frames, "fps": self.fps, "speed": self.speed,
                "size": None if self.frame_shape is None else [self.frame_shape[1], self.frame_shape[0]],
                "render_s": self.render_s, "encode_s": self.encode_s, "frames_per_s": self.fps_rendered}
