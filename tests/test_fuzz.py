"""Property-based fuzzing of scene input through the Python API (hypothesis): generated
overrides for `Simulation.from_scene`, generated edits of scene dicts written as TOML for
`Simulation.from_toml`, and arbitrary text. Each input must build a simulation or raise
ValueError / OSError (or SimulationError for a state that cannot start), never a pyo3
PanicException (a BaseException) or anything else. The Rust-side campaign is
tests/fuzz_scenes.rs; the figures of both are in docs/reliability.md."""

import json
import math
import re
import tempfile
import tomllib
from pathlib import Path

import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sphjet

# On a failure hypothesis's pytest plugin imports this module, whose libcst import can raise
# a DeprecationWarning that filterwarnings = error turns into an INTERNALERROR hiding the
# falsifying example: import it here, quietly, once.
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        import hypothesis.extra._patching  # noqa: F401
    except ImportError:
        pass

# Every built-in scene at a spacing that builds in milliseconds.
COARSE = {
    "dam-break-2d": 0.02,
    "dam-break-3d": 0.02,
    "hydrostatic-2d": 0.02,
    "poiseuille-2d": 5e-5,
    "couette-2d": 5e-5,
    "taylor-green-2d": 0.1,
    "impinging-jets": 0.0005,
}
BASE = {name: sphjet.show_scene(name, {"dx": dx}) for name, dx in COARSE.items()}
TREES = {name: tomllib.loads(text) for name, text in BASE.items()}
# Scenes above this rough particle count are only parsed and validated, not built.
BUILD_LIMIT = 30_000
CLEAN = (ValueError, OSError, sphjet.SimulationError)
FUZZ = settings(
    max_examples=1500,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large],
)
COUNTS = {"inputs": 0, "built": 0, "errors": 0, "validated_only": 0}


def paths(tree, prefix=""):
    """Dotted paths of every value in a parsed scene (array elements by index)."""
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else []
    for k, v in items:
        p = f"{prefix}.{k}" if prefix else str(k)
        yield p
        yield from paths(v, p)


ALL_PATHS = sorted({p for t in TREES.values() for p in paths(t)})
ALIASES = ["dx", "h_over_dx", "kernel", "cfl", "p0_factor", "t_end", "output_interval", "c0", "v_ref", "rho0",
           "viscosity", "artificial_stress", "xsph", "jet_speed"]
BAD_KEYS = ["", ".", "a..b", "block.99.min", "block.-1", "dx.x", "nozzle.0.centre.5", "\n", "é", "wall.0.sides.0"]

floats = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [0.0, -1.0, 1e308, -1e308, 5e-324, 1e-300, 0.5, 2.0, 3.0, 1e9])
scalars = (
    floats
    | st.integers(min_value=-(2**70), max_value=2**70)
    | st.booleans()
    | st.text(max_size=12)
    | st.sampled_from(["plug", "parabolic", "sphere", "box", "power-law", "limiting", "hydrostatic",
                       "taylor-green", "paper", "monaghan", "free-slip", "wendland2", "-x", "+z"])
)
values = scalars | st.lists(scalars, max_size=4) | st.lists(floats, min_size=2, max_size=3)
keys = st.sampled_from(ALIASES + ALL_PATHS + BAD_KEYS) | st.text(max_size=8)


def rough_particles(text):
    """An upper estimate of the particles a valid scene makes (blocks, padded wall boxes,
    nozzle buffers and, without an outflow, what the nozzles inject), to keep builds small."""
    s = tomllib.loads(text)
    dx, dim = s["dx"], s["dim"]

    def cells(lo, hi, pad=0.0):
        return math.prod(max(1.0, (h - l) / dx + 2 * pad) for l, h in zip(lo, hi))

    n = sum(cells(b["min"], b["max"]) for b in s.get("block", []))
    n += sum(cells(w["min"], w["max"], 10) for w in s.get("wall", []))
    for z in s.get("nozzle", []):
        cols = (z["diameter"] / dx + 2) ** (dim - 1)
        n += cols * 21
        if "outflow" not in s:
            n += cols * (z.get("speed") or s.get("jet_speed") or 0) * s["time"]["t_end"] / dx
    return n


def check(build, validate):
    """`validate()` returns the scene's TOML or raises; when it is small, `build()` must too."""
    COUNTS["inputs"] += 1
    try:
        text = validate()
    except CLEAN as e:
        assert str(e).strip() and "\n" not in str(e), repr(str(e))
        COUNTS["errors"] += 1
        # Building from the same input must refuse it too, as cleanly.
        try:
            build()
        except CLEAN as e:
            assert str(e).strip() and "\n" not in str(e), repr(str(e))
        except BaseException as e:
            pytest.fail(f"{type(e).__name__} (not a clean error): {e}")
        else:
            pytest.fail(f"validation refused it ({e}) but the build accepted it")
        return
    except BaseException as e:  # PanicException derives from BaseException
        pytest.fail(f"{type(e).__name__} (not a clean error): {e}")
    if rough_particles(text) > BUILD_LIMIT:
        COUNTS["validated_only"] += 1
        return
    try:
        build()
        COUNTS["built"] += 1
    except CLEAN as e:
        assert str(e).strip() and "\n" not in str(e), repr(str(e))
        COUNTS["errors"] += 1
    except BaseException as e:
        pytest.fail(f"{type(e).__name__} (not a clean error): {e}")


def value_at(tree, path):
    for p in path.split("."):
        tree = tree[int(p)] if isinstance(tree, list) else tree[p]
    return tree


# Per scene, the paths of its numbers, for overrides near the scene's own values.
NUMBERS = {n: [p for p in paths(t) if type(value_at(t, p)) is float] for n, t in TREES.items()}


@FUZZ
@given(name=st.sampled_from(sorted(COARSE)), data=st.data())
def test_from_scene_with_generated_overrides(name, data):
    overrides = data.draw(st.dictionaries(keys, values, max_size=2))
    for _ in range(data.draw(st.integers(0, 2))):
        path = data.draw(st.sampled_from(NUMBERS[name]))
        overrides[path] = value_at(TREES[name], path) * data.draw(st.sampled_from([0.5, 0.9, 1.1, 1.5, 2.0, -1.0]))
    ov = {"dx": COARSE[name], **overrides}
    check(lambda: sphjet.Simulation.from_scene(name, ov), lambda: sphjet.show_scene(name, ov))


def toml_key(k):
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k, ensure_ascii=False)


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(tree, prefix=()):
    """A scene dict as TOML text: scalars and inline arrays, then tables and arrays of tables."""
    out, later = [], []
    for k, v in tree.items():
        if isinstance(v, dict):
            later.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            later.append((k, v, True))
        else:
            out.append(f"{toml_key(k)} = {toml_value(v)}")
    for k, v, many in later:
        name = ".".join(toml_key(p) for p in (*prefix, k))
        for t in v if many else [v]:
            out.append(f"\n[[{name}]]" if many else f"\n[{name}]")
            out.append(to_toml(t, (*prefix, k)))
    return "\n".join(out)


def test_the_toml_writer_round_trips():
    for name, tree in TREES.items():
        assert tomllib.loads(to_toml(tree)) == tree, name
        sphjet.Simulation.from_toml(to_toml(tree))


@st.composite
def edited_scenes(draw):
    """A built-in scene's dict with a few values replaced, keys removed or keys added."""
    tree = json.loads(json.dumps(TREES[draw(st.sampled_from(sorted(TREES)))]))
    for _ in range(draw(st.integers(1, 3))):
        ps = list(paths(tree))
        if not ps:
            break
        path = draw(st.sampled_from(ps)).split(".")
        parent = tree
        for p in path[:-1]:
            parent = parent[int(p)] if isinstance(parent, list) else parent[p]
        last = int(path[-1]) if isinstance(parent, list) else path[-1]
        action = draw(st.sampled_from(["replace", "replace", "scale", "remove", "add"]))
        if action == "remove":
            del parent[last]
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(ALL_PATHS).map(lambda p: p.split(".")[-1]) | st.text(max_size=6))] = draw(values)
        elif action == "scale" and isinstance(parent[last], float):
            parent[last] *= draw(st.sampled_from([0.0, -1.0, 0.5, 2.0, 10.0, 1e300, 1e-300]))
        else:
            parent[last] = draw(values)
    return tree


SCRATCH = tempfile.TemporaryDirectory()


def shown(text):
    """Parse and validate scene text without building it: `show_scene` of the text as a file."""
    path = Path(SCRATCH.name) / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return sphjet.show_scene(str(path))


@FUZZ
@given(tree=edited_scenes())
def test_from_toml_with_generated_scene_dicts(tree):
    text = to_toml(tree)
    check(lambda: sphjet.Simulation.from_toml(text), lambda: shown(text))


@settings(max_examples=1000, deadline=None, derandomize=True, database=None)
@given(name=st.sampled_from(sorted(BASE)), at=st.floats(0, 1), cut=st.integers(0, 40), junk=st.text(max_size=30))
def test_from_toml_with_mutated_text(name, at, cut, junk):
    base = BASE[name]
    i = int(at * len(base))
    text = base[:i] + junk + base[i + cut:]
    check(lambda: sphjet.Simulation.from_toml(text), lambda: shown(text))


def test_huge_requests_are_refused_with_the_estimate():
    for name, ov in [
        ("dam-break-3d", {"dx": 1e-5}),
        ("dam-break-2d", {"domain.max": [1e6, 1e6], "block.0.max": [1e6, 1e6]}),
        ("impinging-jets", {"nozzle.0.diameter": 1e3, "symmetry": "none"}),
    ]:
        with pytest.raises(ValueError, match=r"needs about \d\.\d+e\d+ particles"):
            sphjet.Simulation.from_scene(name, ov)


def test_report_the_fuzz_counts():
    """Runs last in this file: the counts of the examples above, printed for the record (-s)."""
    print(f"\ntest_fuzz: {COUNTS['inputs']} inputs, {COUNTS['built']} built, {COUNTS['errors']} clean errors, "
          f"{COUNTS['validated_only']} valid but large (not built), 0 panics")
    if COUNTS["inputs"] >= 1000:
        # The generated inputs reach both outcomes, not only the parser's errors.
        assert COUNTS["built"] > 50 and COUNTS["errors"] > 50, COUNTS
