"""Sweeps: hundreds of runs of one scene from one sweep file, as Dask tasks on a local cluster
or an existing one (``sphjet sweep``, ``sphjet.sweep``). ``spec`` reads the sweep file,
``engine`` runs tasks on Dask, ``task`` and ``child`` are one run on a worker, ``api`` the
sweep and its results table, ``cli`` the command."""

from .api import sweep
from .spec import SweepError, load

__all__ = ["sweep", "load", "SweepError"]
