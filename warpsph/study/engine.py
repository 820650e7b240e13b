"""Running a study on Dask: every point a task (:func:`~.point.run_point`), the results table
rewritten as they finish, a progress bar of points, Ctrl-C that cancels the running points
(they checkpoint, a rerun resumes them) and keeps the finished ones.

::

    from warpsph.study import load_study, run_study
    result = run_study(load_study("examples/studies/fig6_varying_aperture.toml"), "runs/fig6", workers=2)
"""

from __future__ import annotations

import sys
import time
import uuid
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from . import cluster
from .point import run_point
from .points import code_version, expand
from .studyfile import Study
from .table import ResultsTable, claim

#: seconds the running points have to checkpoint after Ctrl-C before the cluster closes
CANCEL_GRACE = 30.0


@dataclass
class StudyResult:
    """What a study did: the table's rows, how many points ran now / were reused / resumed,
    and where the time went [s]."""

    rows: list
    ran: int = 0
    reused: int = 0
    resumed: int = 0
    timings: dict = field(default_factory=dict)
    files: list = field(default_factory=list)


def point_spec(study: Study, point, out: Path, cancel_event: str | None) -> dict:
    """What a worker needs to run ``point`` (plain data: it travels to the worker)."""
    return {"id": point.id, "index": point.index, "parameters": point.parameters, "doc": point.doc,
            "reference_length": point.reference_length, "builder": study.builder,
            "measure": asdict(study.measure), "folder": str((out / "points" / point.id).resolve()),
            "code": code_version(), "cancel_event": cancel_event}


class _Bar:
    """Points done / failed / running with tqdm's ETA (a bar on a terminal, a line every 10 s
    otherwise; nothing when quiet)."""

    def __init__(self, total: int, initial: int, quiet: bool, stream=None):
        self.stream = stream or sys.stderr
        self.quiet, self.total, self.t0, self.last = quiet, total, time.perf_counter(), 0.0
        tty = getattr(self.stream, "isatty", lambda: False)()
        self.bar = None if quiet or not tty else tqdm(total=total, initial=initial, unit="point", file=self.stream,
                                                      desc="study", dynamic_ncols=True)
        self.n = initial

    def write(self, text: str) -> None:
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def update(self, done: int, counts: dict, running: int) -> None:
        text = f"done {counts['finished']}, failed {counts['failed']}, running {running}"
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(done - self.n)
        elif not self.quiet and (time.perf_counter() - self.last > 10.0 or done == self.total):
            self.last = time.perf_counter()
            print(f"warpsph study: {done}/{self.total} points; {text}", file=self.stream, flush=True)
        self.n = done

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _running(client) -> int:
    """Tasks executing now: per worker, its processing tasks up to its thread count."""
    try:
        threads = client.nthreads()
        return sum(min(len(keys), threads.get(w, 1)) for w, keys in client.processing().items())
    except Exception:  # a status line must not stop the study
        return 0


def prepare(study: Study, out: Path) -> tuple[list, ResultsTable]:
    """The points (checked), the folder claimed for the study, its table with the rows of
    the points finished before."""
    points = expand(study)
    claim(out, study)
    out.mkdir(parents=True, exist_ok=True)
    table = ResultsTable(out, study, points, {"code": code_version()})
    table.write_study()
    return points, table


def run_study(study: Study, out_dir, workers: int | None = None, scheduler: str | None = None,
              retry_failed: bool = False, quiet: bool = False, plot: bool = True, stream=None) -> StudyResult:
    """Run the points of ``study`` not finished in ``out_dir`` yet; see the module doc.
    Raises KeyboardInterrupt after a Ctrl-C (the table and the finished points kept)."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    points, table = prepare(study, out)
    todo = [p for p in points if not table.done(p.id, retry_failed)]
    result = StudyResult(rows=[], reused=len(points) - len(todo))
    say = (lambda text: None) if quiet else (lambda text: print(text, file=stream or sys.stderr, flush=True))
    if todo:
        with cluster.connect(workers, scheduler) as client:
            result.timings["connect_s"] = time.perf_counter() - t0
            n_workers = len(client.nthreads())
            say(f"warpsph study: {study.name}: {len(todo)} of {len(points)} points to run on {n_workers} "
                f"workers; dashboard: {cluster.dashboard(client)}")
            t1 = time.perf_counter()
            cluster.warm_kernels(todo, log=None if quiet else say)
            result.timings["warm_s"] = time.perf_counter() - t1
            _submit_and_wait(client, study, todo, out, table, result, quiet, stream)
    table.write()
    result.rows = table.ordered()
    result.files = [out / "results.csv", out / "results.json"]
    if plot:
        from .plot import plot_study

        path = plot_study(study, result.rows, out)
        if path is not None:
            result.files.append(path)
    result.timings["total_s"] = time.perf_counter() - t0
    return result


def _submit_and_wait(client, study, todo, out, table, result, quiet, stream) -> None:
    from distributed import Event

    event_name = f"warpsph-study-cancel-{uuid.uuid4().hex}"
    Event(event_name, client=client).clear()
    t1 = time.perf_counter()
    # longest first (Dask runs higher priorities first): the classic longest-processing-time order
    work = {p.id: cluster.estimated_work(p) for p in todo}
    todo = sorted(todo, key=lambda p: -work[p.id])
    futures = {client.submit(run_point, point_spec(study, p, out, event_name), key=f"warpsph-point-{p.id}",
                             pure=False, priority=rank): p for rank, p in zip(range(len(todo), 0, -1), todo)}
    bar = _Bar(len(table.points), result.reused, quiet, stream)
    pending = dict(futures)
    try:
        while pending:
            for f in [f for f in pending if f.done()]:
                _collect(f, pending.pop(f), table, result, bar)
            table.write()
            bar.update(len(table.points) - len(pending), table.counts(), _running(client) if pending else 0)
            if pending:
                time.sleep(0.5)
        result.timings["points_s"] = time.perf_counter() - t1
    except KeyboardInterrupt:
        bar.write(f"warpsph study: cancelling {len(pending)} points; the running ones checkpoint, a rerun "
                  f"resumes them")
        Event(event_name, client=client).set()
        deadline = time.perf_counter() + CANCEL_GRACE
        try:
            while pending and time.perf_counter() < deadline:
                for f in [f for f in pending if f.done()]:
                    _collect(f, pending.pop(f), table, result, bar)
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass  # a second Ctrl-C: do not wait for them
        client.cancel(list(pending))
        table.write()
        raise
    finally:
        bar.close()


def _collect(future, point, table, result, bar) -> None:
    try:
        row = future.result()
    except Exception as exc:  # the task itself failed (a worker died): the point runs again next time
        row = {"id": point.id, **point.parameters, "status": "pending",
               "error": f"task lost ({type(exc).__name__}: {exc}); a rerun runs it"}
    table.update(row)
    if row.get("status") in ("finished", "failed"):
        result.ran += 1
        result.resumed += bool(row.get("resumed"))
        if row["status"] == "failed":
            bar.write(f"warpsph study: point {point.index} ({point.label}) failed: {row['error']}")
