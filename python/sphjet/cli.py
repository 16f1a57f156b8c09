"""The ``sphjet`` console script: the Rust command-line runner (``sphjet._core.cli_main``),
then, after ``sphjet run``, ``sphjet.post.post_process`` on the run's folder (the jets
diagnostics for runs with flux probes, the surface when the scene asks for it), as
``Simulation.run(out=...)`` does. ``validate``, ``sweep`` and ``surface`` (listed in the Rust
CLI's help) are Python: they go to ``sphjet.validation``, ``sphjet.sweeps`` and
``sphjet.surface``, imported only for them (``sphjet run`` loads none of them unless asked for
a surface)."""

from __future__ import annotations

import signal
import sys

from . import _core
from .extras import MissingExtra
from .post import post_process, surface_command

#: The exit status of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT), as the Rust CLI's.
INTERRUPTED = 130


def _restore_python_signals() -> None:
    """The Rust runner installs its own Ctrl-C/SIGTERM handler (a flag polled between steps)
    and it stays installed after the run; give SIGINT back to Python (KeyboardInterrupt) and
    SIGTERM its default, so the post-processing can be interrupted."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _python_command(args: list[str]) -> int | None:
    """``validate``, ``sweep`` and ``surface`` (and their help); None for a command of the Rust
    runner. ``run --surface`` checks for the surface extra first, so a missing one is said
    before the run, not after it."""
    if args[:1] == ["validate"] or args[:2] == ["help", "validate"]:
        from .validation import main as validate_main

        return validate_main(args[1:] if args[0] == "validate" else ["--help"])
    if args[:1] == ["sweep"] or args[:2] == ["help", "sweep"]:
        from .sweeps.cli import main as sweep_main

        return sweep_main(args[1:] if args[0] == "sweep" else ["--help"])
    if args[:1] == ["surface"] or args[:2] == ["help", "surface"]:
        return surface_command(args[1:] if args[0] == "surface" else ["--help"])
    if args[:1] == ["run"] and "--surface" in args[1:]:
        from .surface import require_extra

        require_extra()
    return None


def _main(args: list[str]) -> int:
    try:
        code = _python_command(args)
    except MissingExtra as e:
        print(f"sphjet: {e}", file=sys.stderr)
        return 1
    if code is not None:
        return code
    code, out = _core.cli_main(["sphjet", *args])
    _restore_python_signals()
    if code == INTERRUPTED:
        # The run stopped at a step boundary with its checkpoint; it resumes with
        # `sphjet run --resume DIR`, whose completion post-processes the folder.
        return code
    if out is not None:
        try:
            post_process(out)
        except KeyboardInterrupt:
            raise
        except Exception as e:  # a diagnostic failure must not hide the run's own status
            what = "" if isinstance(e, MissingExtra) else f"post-processing failed: {type(e).__name__}: "
            print(f"sphjet: {what}{e}", file=sys.stderr)
            code = code or 1
    return code


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        code = _main(args)
    except KeyboardInterrupt:
        print("sphjet: interrupted", file=sys.stderr)
        code = INTERRUPTED
    except SystemExit as e:  # argparse's --help and usage errors
        code = e.code if isinstance(e.code, int) else 0 if e.code is None else 2
    if argv is None:
        sys.exit(code)
    return code


if __name__ == "__main__":
    main()
