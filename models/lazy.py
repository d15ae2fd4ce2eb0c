"""PEP 562 lazy exports, shared by the three packages' ``__init__`` (``models``, ``controllers``,
``envs``): a public name is imported from its submodule on first use, so importing the package
stays cheap (``from controllers import PDCPolicy`` does not load the LMI solvers)."""
from __future__ import annotations

import importlib
from typing import Any, Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, names: Mapping[str, str],
                 namespace: dict[str, Any]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module-level ``__getattr__`` and ``__dir__`` of ``package``.

    ``names`` maps each public name to the submodule (relative to ``package``) that defines it;
    ``namespace`` is the package's ``globals()``, where a name is cached after its first use.
    Usage in a package ``__init__``::

        __getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
    """

    def __getattr__(name: str) -> Any:
        mod = names.get(name)
        if mod is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{mod}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(names))

    return __getattr__, __dir__
