"""``sphjet validate --workers N`` / ``--scheduler ADDRESS``: the ladders' rungs and the
stability runs as Dask tasks, through the sweep engine (``sphjet.sweeps.engine``). Each rung is
the same function as in a serial run (``cases.run_rung``, ``stability.stability_rung``), so
the errors are the same; wall times are those of runs sharing the machine."""

from __future__ import annotations

from contextlib import contextmanager

from ..sweeps import engine
from .cases import ladder, run_rung, rung_line
from .stability import STABILITY_SCENES, stability_line, stability_rung, stability_runs


class Runner:
    """Runs rungs on a cluster opened once for the whole validation."""

    def __init__(self, client, log):
        self.client, self.log = client, log

    def _map(self, fn, jobs, line):
        results, errors = {}, {}

        def on_result(name, rec):
            results[name] = rec
            self.log(line(name, rec))

        def on_error(name, exc):
            errors[name] = exc

        complete = engine.run_tasks(self.client, fn, jobs, retries=1, label="validate", on_result=on_result, on_error=on_error, progress=False)
        if not complete:
            raise KeyboardInterrupt("validation stopped")
        if errors:
            name, exc = next(iter(errors.items()))
            raise RuntimeError(f"validation run {name} failed: {type(exc).__name__}: {exc}") from exc
        return [results[name] for name, _ in jobs]

    def cases(self, names, quick):
        """(case, records in ladder order) for every case in ``names``, once all have run."""
        jobs = [(f"{name}-{res}", (name, res)) for name in names for res in ladder(name, quick)]
        case_of = {key: args[0] for key, args in jobs}
        recs = self._map(run_rung, jobs, lambda key, rec: rung_line(case_of[key], rec))
        for name in names:
            yield name, [r for (key, _), r in zip(jobs, recs) if case_of[key] == name]

    def stability(self, quick=False, scenes=STABILITY_SCENES):
        runs = stability_runs(quick, scenes)
        jobs = [(f"{scene}-{i}", (scene, run)) for i, (scene, run) in enumerate(runs)]
        return self._map(stability_rung, jobs, lambda key, rec: stability_line(rec))


@contextmanager
def runner(workers, scheduler, log):
    """A ``Runner`` on a LocalCluster of ``workers`` processes or on the scheduler at ``scheduler``."""
    lay = engine.layout(workers, None)
    where = scheduler or f"a local cluster of {lay.workers} workers, {lay.threads_per_run} thread(s) each"
    log(f"sphjet validate: runs on {where}")
    with engine.open_client(scheduler, lay, retries=1) as client:
        yield Runner(client, log)
