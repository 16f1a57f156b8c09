"""The house rules of the laboratory wing (issue 38), read from the source: the studies never
edit sys.path and never set another module's globals; the package never imports a study; and
no tracked file dates anything by the old internal counter. (That the studies import one
another without a circle is tests/test_imports.py's, which scans the whole house.)"""

import ast
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
STUDIES = ROOT / "studies"
PACKAGE = ROOT / "python" / "sphjet"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(STUDIES.rglob("*.py"))}


TREES = {name: ast.parse(path.read_text()) for name, path in MODULES.items()}


def test_no_study_edits_sys_path():
    offenders = [
        f"{name}:{node.lineno}"
        for name, tree in TREES.items()
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute) and node.attr == "path" and isinstance(node.value, ast.Name) and node.value.id == "sys"
    ]
    assert not offenders, offenders


def test_no_study_sets_another_modules_globals():
    # `import studies.x as x; x.FLAG = ...` is how studies used to steer each other.
    offenders = []
    for name, tree in TREES.items():
        aliases = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)) for a in n.names}
        for node in ast.walk(tree):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, (ast.AugAssign, ast.AnnAssign)) else []
            for t in targets:
                if isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name) and t.value.id in aliases and t.value.id[0].islower():
                    offenders.append(f"{name}:{node.lineno} {ast.unparse(t)}")
    assert not offenders, offenders


def test_the_package_never_imports_a_study():
    offenders = [
        str(p.relative_to(ROOT))
        for p in PACKAGE.rglob("*.py")
        for node in ast.walk(ast.parse(p.read_text()))
        if isinstance(node, (ast.Import, ast.ImportFrom))
        and any((getattr(node, "module", None) or a.name).split(".")[0] == "studies" for a in node.names)
    ]
    assert not offenders, offenders


def test_no_tracked_file_dates_by_the_internal_counter():
    # Figures are dated by commit and date; the word that once numbered the work is gone.
    word = "sess" + "ion"
    try:
        r = subprocess.run(["git", "grep", "-n", "-I", "-i", "-w", word], cwd=ROOT, capture_output=True, text=True, timeout=60)
    except OSError:
        pytest.skip("git is not installed")
    if r.returncode not in (0, 1):
        pytest.skip(f"not a git checkout: {r.stderr.strip()}")
    assert r.stdout == "", r.stdout[:2000]
