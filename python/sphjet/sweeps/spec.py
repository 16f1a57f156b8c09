"""A sweep file, read and checked: the scene, the overrides every run shares, the runs (the
Cartesian product of ``[grid]``, then the ``[[case]]`` tables) and what to collect. Pure Python
(no Dask): a bad sweep file is refused before any cluster starts, with the field named.

    scene = "dam-break-2d"            # a built-in name or a TOML path (relative to the sweep file)
    collect = ["diagnostics.kinetic_energy"]   # dotted paths into summary.json (default: every scalar)
    [set]                             # overrides shared by every run (the `sphjet run --set` keys)
    t_end = 0.1
    [grid]                            # each key a list; every combination is one run
    dx = [0.01, 0.005]
    "eos.p0_factor" = [10, 100]
    [[case]]                          # an extra run: its own overrides (and optionally its name)
    name = "fine"
    dx = 0.0025
"""

from __future__ import annotations

import hashlib
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

#: The keys a sweep file may have at its top level.
TOP_KEYS = ("scene", "set", "grid", "case", "collect")
#: A run's folder name is at most this long; a longer one is cut and given a hash of the whole.
MAX_NAME = 80


class SweepError(ValueError):
    """A sweep file that cannot be run; the message names the field."""


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its folder name and its own overrides (on top of the shared ones)."""

    name: str
    overrides: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A checked sweep: ``scene`` (a built-in name) or ``scene_text`` (the TOML of a scene file,
    shipped to the workers, which need not share this machine's files), the shared overrides,
    the runs in order and the summary paths to collect (empty: every scalar)."""

    scene: str
    scene_text: str | None
    shared: dict[str, Any]
    runs: tuple[Run, ...]
    collect: tuple[str, ...] = field(default=())

    def overrides(self, run: Run) -> dict[str, Any]:
        """Every override of ``run``: the shared ones, then its own."""
        return {**self.shared, **run.overrides}

    def keys(self) -> list[str]:
        """The keys that vary between runs, in the order the sweep file gives them."""
        return list(dict.fromkeys(k for r in self.runs for k in r.overrides))


def flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """Nested TOML tables as dotted keys: ``{"eos": {"c0": 5}}`` → ``{"eos.c0": 5}``."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def toml_value(v: Any) -> str:
    """A value as ``sphjet run --set KEY=VALUE`` takes it (a TOML literal; a bare string)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) if not isinstance(x, str) else f'"{x}"' for x in v) + "]"
    return str(v)


def _check_value(where: str, v: Any) -> Any:
    if isinstance(v, dict):
        raise SweepError(f"{where}: expected a value (number, string, boolean or array), got a table")
    if isinstance(v, float) and not math.isfinite(v):
        raise SweepError(f"{where}: expected a finite number, got {v}")
    return v


def run_name(overrides: dict[str, Any]) -> str:
    """The folder name of a run: its own overrides as ``key=value`` joined by ``_``, in a
    portable character set; stable across reruns. Too long a name is cut and ends in a hash."""
    if not overrides:
        return "base"
    text = "_".join(f"{k}={toml_value(v)}" for k, v in overrides.items())
    name = re.sub(r"[^A-Za-z0-9._=+-]+", "-", text).strip("-.") or "run"
    if len(name) > MAX_NAME:
        digest = hashlib.sha1(text.encode()).hexdigest()[:10]
        name = name[: MAX_NAME - 11].rstrip("-.") + "-" + digest
    return name


def parse(data: dict, base_dir: Path | None = None, origin: str = "sweep") -> Sweep:
    """Check a sweep given as a dict (a parsed sweep file); ``base_dir`` resolves a relative
    scene path. Raises ``SweepError`` naming the field."""
    if not isinstance(data, dict):
        raise SweepError(f"{origin}: expected a table of {', '.join(TOP_KEYS)}, got {type(data).__name__}")
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise SweepError(f"{origin}: unknown key `{unknown[0]}`; expected one of {', '.join(TOP_KEYS)}")
    scene = data.get("scene")
    if not isinstance(scene, str) or not scene:
        raise SweepError(f"scene: expected a built-in scene name or a scene TOML path, got {scene!r}")
    scene_text = None
    if scene.endswith(".toml"):
        path = Path(scene) if base_dir is None or Path(scene).is_absolute() else base_dir / scene
        try:
            scene_text = path.read_text()
        except OSError as e:
            raise SweepError(f"scene: cannot read the scene file {path}: {e.strerror or e}") from None
        scene = str(path)

    shared = data.get("set", {})
    if not isinstance(shared, dict):
        raise SweepError("set: expected a table of overrides (KEY = VALUE)")
    shared = {k: _check_value(f"set.{k}", v) for k, v in flatten(shared).items()}

    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise SweepError("grid: expected a table whose values are lists (KEY = [VALUE, ...])")
    grid = flatten(grid)
    for k, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"grid.{k}: expected a non-empty list of values, got {values!r}")
        for v in values:
            _check_value(f"grid.{k}", v)
    runs = [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())] if grid else []

    cases = data.get("case", [])
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise SweepError("case: expected an array of tables ([[case]] KEY = VALUE ...)")
    named = [None] * len(runs)
    for i, c in enumerate(cases):
        c = flatten(c)
        name = c.pop("name", None)
        if name is not None and (not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9._=+-]{1,80}", name)):
            raise SweepError(f"case[{i}].name: expected 1 to 80 of the characters A-Z a-z 0-9 . _ = + -, got {name!r}")
        runs.append({k: _check_value(f"case[{i}].{k}", v) for k, v in c.items()})
        named.append(name)
    if not runs:
        runs, named = [{}], [None]

    collect = data.get("collect", [])
    if not isinstance(collect, list) or not all(isinstance(p, str) and p for p in collect):
        raise SweepError(f"collect: expected a list of dotted paths into summary.json, got {collect!r}")

    out, seen = [], {}
    for ov, name in zip(runs, named):
        name = name or run_name(ov)
        if name in seen:
            raise SweepError(f"grid/case: two runs have the same name `{name}` ({seen[name]} and {ov}); give the cases distinct names or overrides")
        seen[name] = ov
        out.append(Run(name, ov))
    return Sweep(scene, scene_text, shared, tuple(out), tuple(collect))


def load(spec: str | PathLike | dict) -> Sweep:
    """A sweep from a TOML file path or an already parsed dict."""
    if isinstance(spec, dict):
        return parse(spec)
    path = Path(spec)
    try:
        text = path.read_text()
    except OSError as e:
        raise SweepError(f"sweep file: cannot read {path}: {e.strerror or e}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"sweep file {path}: {e}") from None
    return parse(data, path.parent, origin=f"sweep file {path}")
