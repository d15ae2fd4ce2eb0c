"""Off-screen rendering of a MuJoCo plant: one class used by ``env.render()``, the video
recorder and the benchmarks (nothing else touches ``mujoco.Renderer``).

``MUJOCO_GL`` (osmesa by default, EGL works too) is set once, in ``envs/__init__.py``.
"""
from __future__ import annotations

import atexit
import weakref

import mujoco
import numpy as np

__all__ = ["OffscreenRenderer", "QUALITIES"]

#: "fast": no shadows, reflections or multisampling (about 10x faster in software rendering);
#: "full": the MJCF's visual settings
QUALITIES = ("fast", "full")


#: renderers with an open GL context: closed at interpreter exit, before the GL library is torn
#: down (an env nobody closed would otherwise print an OSMesa ``Renderer.__del__`` traceback)
_OPEN: "weakref.WeakSet[OffscreenRenderer]" = weakref.WeakSet()


@atexit.register
def _close_open_renderers() -> None:
    for r in list(_OPEN):
        try:
            r.close()
        except Exception:  # noqa: BLE001 - best effort at exit
            pass


class OffscreenRenderer:
    """RGB frames ``(height, width, 3)`` uint8 of ``model``/``data`` from ``camera``.

    The GL context and buffers are allocated on the first :meth:`render`; ``quality="fast"``
    sets ``model.vis.quality.offsamples = 0`` before that and switches shadows and reflections
    off in the scene.
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str | int = -1,
                 quality: str = "full") -> None:
        if quality not in QUALITIES:
            raise ValueError(f"render quality must be one of {QUALITIES}, got {quality!r}")
        self.model, self.width, self.height, self.camera, self.quality = model, int(width), int(height), camera, quality
        self._r: mujoco.Renderer | None = None

    def _open(self) -> mujoco.Renderer:
        if self.quality == "fast":
            self.model.vis.quality.offsamples = 0  # before the renderer allocates its buffers
        r = mujoco.Renderer(self.model, self.height, self.width)
        if self.quality == "fast":
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        return r

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """A frame of ``data``'s current positions (call ``mj_forward`` first)."""
        if self._r is None:
            self._r = self._open()
            _OPEN.add(self)
        self._r.update_scene(data, camera=self.camera)
        return self._r.render()

    def close(self) -> None:
        if self._r is not None:
            self._r.close()
            self._r = None
        _OPEN.discard(self)
