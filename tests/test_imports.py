"""The import structure of python/sphjet and of the studies beside it, read from the source
(ast), not by importing it: no cycle in the whole house (relative and absolute imports alike),
the validation subpackage layered bottom-up, and imports inside sphjet's functions only where
the allow-list gives a reason."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "python" / "sphjet"
STUDIES = ROOT / "studies"

# (module, function): why that import is deferred.
DEFERRED = {
    ("sphjet.plots", "_pyplot"): "matplotlib is loaded only for figures, and its Agg backend must be chosen before pyplot",
    ("sphjet.plots", "jet_animation"): "meshio (through .io) only for an animation",
    ("sphjet.plots", "_surface_views"): "meshio (through .io) only for a surface's views",
    ("sphjet.plots", "_surface_animation"): "meshio (through .io) only for a surface's animation",
    ("sphjet.post", "_post_process_jets"): "the sheet analysis and figures only after a run with flux probes",
    ("sphjet.post", "_spray"): "scipy (the spray's k-d trees and fits) only after a run with flux probes",
    ("sphjet.plots", "_write_gif"): "matplotlib's animation writer only for an animation",
    ("sphjet.post", "_surfaces"): "sphjet.surface (meshio, scipy's graphs; pysplashsurf checked there) only when a scene asks for a surface",
    ("sphjet.post", "_surface_section"): "the sheet analysis and sphjet.surface only when a surface was reconstructed",
    ("sphjet.post", "_draw_views"): "matplotlib (through .plots) only for a jets run's views",
    ("sphjet.post", "post_process_surface"): "meshio, the figures and sphjet.surface only for `sphjet surface`",
    ("sphjet.post", "surface_command"): "argparse and sphjet.surface only for `sphjet surface`",
    ("sphjet.surface", "_splashsurf"): "pysplashsurf, the extra sphjet[surface]: a missing one is one MissingExtra line, raised where it is needed",
    ("sphjet.plots", "spray_figure"): "scipy and the spray analysis only for a spray figure",
    ("sphjet.analysis.jets", "load_run"): "meshio (through .io) only when a run's frames are read",
    ("sphjet", "sweep"): "dask, distributed and pandas (0.8 s to import) only when a sweep runs",
    ("sphjet.cli", "_python_command"): "the validation suite, and dask, distributed and pandas, only for `sphjet validate` and `sphjet sweep`: `sphjet run` loads neither",
    ("sphjet.validation.cli", "_runs"): "dask and distributed only for `validate --workers/--scheduler`",
    ("sphjet.validation.cli", "main"): "the same, checked before --out is made, so a missing sweeps extra writes nothing",
    ("sphjet.validation.exact", "_drop_mode_determinant"): "scipy's Bessel functions only when a drop case's exact mode is computed",
}

# sphjet.validation, bottom up: a module may import only those before it.
VALIDATION_LAYERS = ["exact", "measures", "references", "results", "capillary", "cases", "stability", "claims", "parallel", "plots", "report", "cli", "__main__"]


def module_name(path: Path, base: Path) -> str:
    parts = list(path.relative_to(base).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


SPHJET = {module_name(p, PACKAGE.parent): p for p in sorted(PACKAGE.rglob("*.py"))}
# The laboratory wing (studies/, run from the repository root as python3 -m studies.NAME).
MODULES = SPHJET | {module_name(p, ROOT): p for p in sorted(STUDIES.rglob("*.py"))}


def is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def targets(name: str, node) -> list[str]:
    """The sphjet modules that an import statement in module ``name`` loads by name."""
    if isinstance(node, ast.Import):
        found = []
        for alias in node.names:
            parts = alias.name.split(".")
            prefixes = [".".join(parts[:i]) for i in range(len(parts), 0, -1)]
            found += [next(p for p in prefixes if p in MODULES)] if any(p in MODULES for p in prefixes) else []
        return found
    if node.level:
        base = name.split(".") if is_package(name) else name.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        module = ".".join(base + (node.module.split(".") if node.module else []))
    else:
        module = node.module or ""
    if module not in MODULES:
        return []
    # `from package import submodule` loads the submodule; any other name comes from `module`.
    return [f"{module}.{a.name}" if f"{module}.{a.name}" in MODULES else module for a in node.names]


def imports(name: str):
    """(target module or None, enclosing function's qualname or None, source) of every import
    statement in a module; the qualname is None at module level and in class bodies."""
    tree = ast.parse(MODULES[name].read_text())
    out = []

    def walk(node, scope, in_function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                where = ".".join(scope) if in_function else None
                out.extend((t, where, ast.unparse(child)) for t in targets(name, child) or [None])
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                walk(child, scope + [child.name], True)
            elif isinstance(child, ast.ClassDef):
                walk(child, scope + [child.name], in_function)
            else:
                walk(child, scope, in_function)

    walk(tree, [], False)
    return out


GRAPH = {name: sorted({t for t, _, _ in imports(name) if t and t != name}) for name in MODULES}


def find_cycle(graph):
    """One import cycle as a list of modules (first == last), or None."""
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in graph.get(node, []):
            if state.get(nxt) == "open":
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state:
                cycle = visit(nxt, path + [nxt])
                if cycle:
                    return cycle
        state[node] = "done"
        return None

    for start in graph:
        if start not in state:
            cycle = visit(start, [start])
            if cycle:
                return cycle
    return None


def test_the_scan_sees_relative_and_absolute_imports():
    assert "sphjet.validation.cases" in GRAPH["sphjet.validation.stability"]  # from .cases import ...
    assert "sphjet" in GRAPH["sphjet.validation.cases"]  # from .. import Simulation
    assert "sphjet.validation" in GRAPH["sphjet.cli"]  # from .validation import main (a package)
    assert "sphjet.analysis.jets" in {t for t, _, _ in imports("sphjet.post")}  # inside _post_process_jets
    assert "studies.header" in GRAPH["studies.performance"]  # a study's absolute import
    assert "studies.jets_common" in GRAPH["studies.jets_report"]  # and a relative one
    assert find_cycle({"a": ["b"], "b": ["c"], "c": ["a"]}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": ["b"], "b": [], "c": ["a"]}) is None
    # A cycle made only by an absolute import is found too.
    fake = dict(GRAPH, **{"sphjet.validation.exact": ["sphjet.validation.cases"]})
    assert find_cycle(fake) is not None


def test_no_import_cycle_in_the_package_or_the_studies():
    cycle = find_cycle(GRAPH)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_validation_is_layered_bottom_up():
    for i, layer in enumerate(VALIDATION_LAYERS):
        name = f"sphjet.validation.{layer}"
        assert name in MODULES, name
        above = {f"sphjet.validation.{m}" for m in VALIDATION_LAYERS[i:]} | {"sphjet.validation"}
        bad = [t for t in GRAPH[name] if t in above]
        assert not bad, f"{name} imports {bad}, which are not below it"
    assert set(VALIDATION_LAYERS) == {m.rsplit(".", 1)[1] for m in MODULES if m.startswith("sphjet.validation.")}


def test_imports_inside_functions_only_where_allowed():
    found = {}
    for name in SPHJET:
        for _, scope, text in imports(name):
            if scope is not None:
                found.setdefault((name, scope), []).append(text)
    unexpected = {k: v for k, v in found.items() if k not in DEFERRED}
    assert not unexpected, f"imports inside functions without a reason in DEFERRED: {unexpected}"
    stale = set(DEFERRED) - set(found)
    assert not stale, f"DEFERRED names functions that no longer import anything: {stale}"

