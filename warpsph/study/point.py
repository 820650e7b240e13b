"""One point of a study, run on a worker: a normal :class:`~warpsph.runner.Run` in
``DIR/points/<id>`` (USD frames at the measurement samples, ``summary.json``, checkpoints),
measured by the section-flow monitor, turned into its row (``row.json`` there).

A point that has a finished summary is not run again (its row is rebuilt from the summary); one
with a checkpoint continues from it (:meth:`Run.resume`, the monitors' state included, so the
row is the one an uninterrupted run gives). A run that fails (unstable, out of capacity, a
builder refusing its parameters, any error) gives a row with its ``error``. While the study's
cancel event is set, a point stops at its next check, checkpoints and returns
``status = "cancelled"``; a rerun resumes it.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path

from ..config import config_from_dict
from ..io.files import write_json_atomic
from ..runner import CHECKPOINT_NAME, SUMMARY_NAME, Run
from ..runner.flow_monitor import SectionFlowMonitor, default_end_time
from ..runner.flux_monitor import PeriodicFluxMonitor
from ..runner.monitors import Monitor
from . import quantities
from .points import code_version

ROW_NAME = "row.json"
POINT_NAME = "point.json"
#: steps between a running point's looks at the study's cancel event (besides its frames)
CANCEL_CHECK_EVERY = 200


class PointCancelled(KeyboardInterrupt):
    """The study was cancelled while this point ran (a KeyboardInterrupt, so the Run records
    itself as interrupted)."""


class CancelMonitor(Monitor):
    """Raises :class:`PointCancelled` once the distributed Event ``event_name`` is set."""

    name = "study_cancel"
    every = CANCEL_CHECK_EVERY

    def __init__(self, event_name: str):
        self.event_name = event_name
        self._event = None

    def is_set(self) -> bool:
        """Whether the study is cancelled; a worker that cannot reach the scheduler any more
        (the study's client gone, the cluster closing) takes it as cancelled too."""
        try:
            if self._event is None:
                from distributed import Event

                self._event = Event(self.event_name)
            return bool(self._event.is_set())
        except Exception:
            return True

    def sample(self, run):
        if self.is_set():
            raise PointCancelled(f"study cancelled at t = {run.sim.time:.6g} s, step {run.sim.steps}")

    def state(self):
        return None

    def result(self):
        return None


def monitors_for(spec: dict) -> list[Monitor]:
    m = spec["measure"]
    out = [SectionFlowMonitor(samples=m["samples"], steady_tol=m["steady_tol"], stop_when_steady=m["stop_when_steady"])]
    if spec.get("builder") in quantities.PERIODIC_FLUX_BUILDERS:
        out.append(PeriodicFluxMonitor(samples=m["samples"], steady_tol=m["steady_tol"],
                                       stop_when_steady=m["stop_when_steady"]))
    if spec.get("cancel_event"):
        out.append(CancelMonitor(spec["cancel_event"]))
    return out


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return "client"


def same_code(mine: dict, study: dict) -> bool:
    """The same warpsph version and git revision (uncommitted edits, "+dirty", aside: a worker
    started while files were being edited would otherwise refuse the study)."""
    def base(code):
        return code["version"], (code["git"] or "").removesuffix("+dirty")

    return base(mine) == base(study)


def base_row(spec: dict) -> dict:
    return {"id": spec["id"], **spec["parameters"], "status": "pending", "error": ""}


def run_point(spec: dict) -> dict:
    """Run (or resume, or read back) the point ``spec`` (engine.point_spec); its row."""
    started = time.perf_counter()
    folder = Path(spec["folder"])
    row = base_row(spec)
    cancel = CancelMonitor(spec["cancel_event"]) if spec.get("cancel_event") else None
    if cancel is not None and cancel.is_set():
        return {**row, "status": "cancelled"}
    if not same_code(code_version(), spec["code"]):
        row.update(status="failed", error=f"this worker runs warpsph {code_version()}, the study {spec['code']}")
        return row  # no row.json: a rerun on the right workers runs it
    folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(folder / POINT_NAME, {k: spec[k] for k in ("id", "parameters", "doc", "measure", "code")})
    resumed = False
    try:
        summary = _finished_summary(folder)
        if summary is None:
            run, resumed = _make_run(spec, folder)
            try:
                summary = run.run()
            except PointCancelled:
                run.save_checkpoint()
                return {**row, "status": "cancelled", "time": run.sim.time, "steps": run.sim.steps}
            finally:
                run.sim.close()
    except Exception as exc:  # a failed point is a row; the study goes on
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    else:
        values = quantities.compute(summary, spec["builder"], spec["reference_length"], spec["parameters"].get("re"))
        row.update(status="finished", **values, wall_s=summary["wall_time_s"], stopped_by=summary.get("stopped_by"))
    row.update(task_s=time.perf_counter() - started, worker=_worker_name(), resumed=resumed)
    write_json_atomic(folder / ROW_NAME, row)
    return row


def _finished_summary(folder: Path) -> dict | None:
    import json

    path = folder / SUMMARY_NAME
    if not path.is_file():
        return None
    summary = json.loads(path.read_text())
    return summary if summary.get("status") == "finished" else None


def case_and_end_time(doc: dict, source: str):
    """(the point's case, its end time [s]): an end time "startup" is the case's own
    (``default_end_time``), the document checked with a stand-in first. ``doc`` is not changed."""
    end = doc["run"]["end_time"]
    if end == "startup":
        doc = {**doc, "run": {**doc["run"], "end_time": 1.0}}
    case = config_from_dict(doc, source=source).build()
    return case, float(default_end_time(case) if end == "startup" else end)


def _make_run(spec: dict, folder: Path) -> tuple[Run, bool]:
    """(the Run, resumed?): from the point's checkpoint if it has one, else afresh."""
    if (folder / CHECKPOINT_NAME).is_file():
        return Run.resume(folder, progress="none", monitors=monitors_for(spec)), True
    from ..simulation import Simulation

    doc = copy.deepcopy(spec["doc"])
    source = f"point {spec['id']}"
    case, end = case_and_end_time(doc, source)
    doc["run"]["end_time"] = end
    doc.setdefault("output", {})["interval"] = float(end) / spec["measure"]["samples"]
    cfg = config_from_dict(doc, source=source)
    sim = Simulation(case, device=cfg.run.device, threads=cfg.run.threads)
    # the folder is the point's: it holds the point's own file, and a failed earlier attempt's outputs
    # (no checkpoint) are replaced
    return Run(sim, folder, cfg.run.end_time, output=cfg.output, guard=cfg.guard, config=cfg, progress="none",
               monitors=monitors_for(spec), overwrite=True), False
