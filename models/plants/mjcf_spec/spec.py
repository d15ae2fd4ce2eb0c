"""The plant spec (``tsfuzzy-plant/1``, :class:`PlantSpec`): its fields checked one by one, its
JSON file, and :func:`load_plant_spec` from a spec, a dict or a file path (the fields are in
:mod:`models.plants.mjcf_spec`)."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

PLANT_FORMAT = "tsfuzzy-plant/1"


def _num_list(name: str, v, n: int | None = None) -> list[float]:
    try:
        out = [float(a) for a in np.asarray(v, dtype=float).reshape(-1)]
    except (TypeError, ValueError):
        raise ValueError(f"plant spec: {name} must be numbers, got {v!r}") from None
    if n is not None and len(out) != n:
        raise ValueError(f"plant spec: {name} needs {n} entries, got {len(out)}: {v!r}")
    if not all(math.isfinite(a) for a in out):
        raise ValueError(f"plant spec: {name} must be finite, got {v!r}")
    return out


def _box(name: str, v, n: int, *, unbounded_ok: bool) -> np.ndarray:
    """(n, 2) [lo, hi] rows; None entries are -inf / +inf where ``unbounded_ok``."""
    try:
        rows = [[(-math.inf if k == 0 else math.inf) if (a is None and unbounded_ok) else float(a)
                 for k, a in enumerate(row)] for row in v]
        B = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"plant spec: {name} must be {n} [lo, hi] pairs, got {v!r}") from None
    if B.shape != (n, 2) or np.any(np.isnan(B)) or np.any(B[:, 0] > B[:, 1]):
        raise ValueError(f"plant spec: {name} must be {n} [lo, hi] pairs with lo <= hi, got {v!r}")
    if not unbounded_ok and not np.all(np.isfinite(B)):
        raise ValueError(f"plant spec: {name} must be finite, got {v!r}")
    return B


def _jsonable_box(B) -> list | None:
    if B is None:
        return None
    return [[None if not math.isfinite(a) else float(a) for a in row] for row in np.asarray(B, dtype=float)]


@dataclasses.dataclass(frozen=True)
class PlantSpec:
    """A plant from an MJCF file (module docstring); :meth:`load` / :meth:`save` the JSON file
    ``tsfuzzy-plant/1``.  ``base_dir``: where a relative ``mjcf`` path is resolved (the spec
    file's folder; not saved)."""

    mjcf: str
    state: tuple[str, ...]
    inputs: tuple[str, ...]
    name: str | None = None
    state_map: tuple | None = None
    state_names: tuple[str, ...] | None = None
    extras: Any = "auto"
    operating_point: Mapping[str, Any] | None = None
    control_dt: float | None = None
    physics_dt: float | None = None
    domain: Any = None
    input_limits: Any = None
    mass_bodies: tuple[str, ...] | None = None
    t_final: float = 10.0
    camera: str | None = None
    source: str | None = None
    base_dir: str | None = dataclasses.field(default=None, compare=False)

    # ------------------------------------------------------------------ file format
    @property
    def mjcf_path(self) -> Path:
        p = Path(self.mjcf).expanduser()
        if not p.is_absolute() and self.base_dir is not None:
            p = Path(self.base_dir) / p
        return p

    @property
    def plant_name(self) -> str:
        return self.name or f"mjcf:{Path(self.mjcf).stem}"

    def to_dict(self) -> dict:
        d = {"format": PLANT_FORMAT, "name": self.plant_name, "mjcf": str(self.mjcf), "state": list(self.state),
             "state_map": None if self.state_map is None else np.asarray(self.state_map, float).tolist(),
             "state_names": None if self.state_names is None else list(self.state_names),
             "extras": self.extras if isinstance(self.extras, str) else list(self.extras),
             "inputs": list(self.inputs),
             "operating_point": None if self.operating_point is None else
             {"x": [float(v) for v in self.operating_point["x"]], "u": [float(v) for v in self.operating_point["u"]]},
             "control_dt": self.control_dt, "physics_dt": self.physics_dt, "domain": _jsonable_box(self.domain),
             "input_limits": _jsonable_box(self.input_limits),
             "mass_bodies": None if self.mass_bodies is None else list(self.mass_bodies),
             "t_final": self.t_final, "camera": self.camera, "source": self.source}
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], base_dir: str | Path | None = None) -> "PlantSpec":
        if not isinstance(d, Mapping):
            raise ValueError(f"plant spec must be a JSON object, got {type(d).__name__}")
        fmt = d.get("format", PLANT_FORMAT)
        if fmt != PLANT_FORMAT:
            raise ValueError(f"plant spec format {fmt!r} is not {PLANT_FORMAT!r}")
        known = {f.name for f in dataclasses.fields(cls)} - {"base_dir"}
        unknown = sorted(set(d) - known - {"format"})
        if unknown:
            raise ValueError(f"plant spec: unknown field {unknown[0]!r}; fields: {', '.join(sorted(known))}")
        for k in ("mjcf", "state", "inputs"):
            if d.get(k) is None:
                raise ValueError(f"plant spec: field {k!r} is required")

        def strs(k):
            v = d.get(k)
            if v is None:
                return None
            if isinstance(v, str) or not all(isinstance(s, str) for s in v):
                raise ValueError(f"plant spec: {k} must be a list of names, got {v!r}")
            return tuple(v)

        kw = {k: d[k] for k in known if k in d}
        kw.update(state=strs("state"), inputs=strs("inputs"), state_names=strs("state_names"),
                  mass_bodies=strs("mass_bodies"))
        if kw.get("state_map") is not None:
            kw["state_map"] = tuple(map(tuple, np.asarray(kw["state_map"], dtype=float).tolist()))
        ex = d.get("extras", "auto")
        if ex != "auto":
            kw["extras"] = strs("extras") or ()
        if kw.get("t_final") is None:
            kw.pop("t_final", None)
        return cls(**kw, base_dir=None if base_dir is None else str(base_dir))

    @classmethod
    def load(cls, path: str | Path) -> "PlantSpec":
        p = Path(path)
        if not p.exists():
            raise ValueError(f"plant spec file {str(path)!r} does not exist")
        try:
            d = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"plant spec file {str(path)!r} is not JSON: {' '.join(str(exc).split())}") from None
        try:
            return cls.from_dict(d, base_dir=p.resolve().parent)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    def save(self, path: str | Path) -> Path:
        from ...io import write_json

        return write_json(path, self.to_dict())

    def with_(self, **changes) -> "PlantSpec":
        return dataclasses.replace(self, **changes)

    def absolute(self) -> "PlantSpec":
        """The same spec with the MJCF path made absolute (to embed in a model file)."""
        return dataclasses.replace(self, mjcf=str(self.mjcf_path.resolve()), base_dir=None)


def is_plant_spec_file(text: str) -> bool:
    """True for a path to an existing JSON file whose ``format`` is ``tsfuzzy-plant/1``."""
    p = Path(str(text))
    if p.suffix.lower() != ".json" or not p.is_file():
        return False
    try:
        return json.loads(p.read_text()).get("format") == PLANT_FORMAT
    except (OSError, ValueError, AttributeError, UnicodeDecodeError):
        return False


def load_plant_spec(spec: Any) -> PlantSpec:
    """A :class:`PlantSpec` from itself, a dict (``tsfuzzy-plant/1``) or a spec file path."""
    if isinstance(spec, PlantSpec):
        return spec
    if isinstance(spec, Mapping):
        return PlantSpec.from_dict(spec)
    if isinstance(spec, (str, Path)):
        return PlantSpec.load(spec)
    raise ValueError(f"plant must be a plant spec (PlantSpec, dict or file path), got {type(spec).__name__}")
