"""The ``sphjet`` console script: the Rust command-line runner (``sphjet._core.cli_main``),
then, after ``sphjet run``, ``sphjet.post.post_process`` on the run's folder (the jets
diagnostics for runs with flux probes), as ``Simulation.run(out=...)`` does."""

from __future__ import annotations

import sys

from . import _core
from .post import post_process
from .validation import main as validate_main


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    if args[:1] == ["validate"]:
        code = validate_main(args[1:])
        if argv is None:
            sys.exit(code)
        return code
    code = _core.cli_main(["sphjet", *args])
    if args[:1] == ["run"]:
        out = _core.last_output_dir()
        if out is not None:
            try:
                post_process(out)
            except Exception as e:  # a diagnostic failure must not hide the run's own status
                print(f"sphjet: jets diagnostics failed: {type(e).__name__}: {e}", file=sys.stderr)
                code = code or 1
    if argv is None:
        sys.exit(code)
    return code


if __name__ == "__main__":
    main()
