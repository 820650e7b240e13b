"""Where a study's points run: a ``distributed.LocalCluster`` (one worker process per core, one
thread each) or an existing Dask cluster (``--scheduler tcp://host:8786``), and Warp's kernel
cache, shared by the workers (``WARP_CACHE_PATH``) and filled in the client before the points
are submitted, so that no two workers compile the same kernel at once.
"""

from __future__ import annotations

import contextlib
import logging
import os
import warnings

from ..errors import ParameterError

#: seconds an existing scheduler has to answer
CONNECT_TIMEOUT = 5.0


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def share_kernel_cache() -> str:
    """The kernel cache folder this process uses, exported as WARP_CACHE_PATH so that worker
    processes started from here use the same one."""
    import warp as wp

    wp.init()
    if "WARP_CACHE_PATH" not in os.environ:
        # Warp keeps its kernels in WARP_CACHE_PATH/<warp version>
        path = str(wp.config.kernel_cache_dir)
        if os.path.basename(path) == wp.config.version:
            path = os.path.dirname(path)
        os.environ["WARP_CACHE_PATH"] = path
    return os.environ["WARP_CACHE_PATH"]


@contextlib.contextmanager
def connect(workers: int | None = None, scheduler: str | None = None):
    """A ``distributed.Client``: to ``scheduler`` (an address), or to a LocalCluster of
    ``workers`` processes (default: one per core) started here and closed on leaving."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ParameterError(f"--scheduler {scheduler}: no Dask scheduler answers there within "
                                 f"{CONNECT_TIMEOUT:g} s ({reason})") from exc
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or cores()
    if n < 1:
        raise ParameterError(f"--workers must be >= 1, got {n}")
    share_kernel_cache()
    with warnings.catch_warnings(), _workers_ignore_ctrl_c():
        warnings.simplefilter("ignore")  # "port 8787 is already in use": it takes another one
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, silence_logs=logging.ERROR,
                               dashboard_address=":8787")
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


@contextlib.contextmanager
def _workers_ignore_ctrl_c():
    """Start worker processes with SIGINT ignored (an ignored signal stays ignored in a child
    process): Ctrl-C in the terminal reaches the whole process group, and only the client is
    to act on it, cancelling the points so that they checkpoint (engine.py); a worker that
    took the KeyboardInterrupt itself would die mid-point. Ctrl-C while they start is ignored."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def dashboard(client) -> str:
    """The dashboard's address, or why there is none."""
    try:
        import bokeh  # noqa: F401  (the dashboard needs it)
    except ImportError:
        return "none (the Dask dashboard needs bokeh: pip install bokeh)"
    return client.dashboard_link


def warm_kernels(points, log=None) -> int:
    """Compile the kernels the points need in this process (the workers load them from the
    shared cache): one step and one measurement of the first point of each distinct builder and
    [numerics]; returns how many were built."""
    import copy

    from ..config import config_from_dict
    from ..runner.flow_monitor import port_mass_fluxes, section_flow_rate
    from ..simulation import Simulation

    seen = set()
    for p in points:
        key = (p.doc["case"]["builder"], repr(sorted(p.doc.get("numerics", {}).items())), p.doc["run"].get("device"))
        if key in seen:
            continue
        seen.add(key)
        doc = copy.deepcopy(p.doc)
        doc["run"]["end_time"] = 1.0
        try:
            case = config_from_dict(doc, source="warm-up").build()
        except ParameterError:
            seen.discard(key)  # this point fails on its own; the next of its kind warms
            continue
        if log:
            log(f"compiling kernels for {key[0]} ({len(case.particles)} particles)")
        sim = Simulation(case, device=doc["run"].get("device", "cpu"), threads=1)
        try:
            sim.step()
            sim.check_finite()
            for section in case.info.get("sections", [])[:1]:
                section_flow_rate(sim, section)
            if sim.boundaries is not None:
                port_mass_fluxes(sim)
        finally:
            sim.close()
    return len(seen)


def estimated_work(point) -> float:
    """Particles x steps to the point's end time (``warpsph.cost``; "startup": the case's own,
    as the point's run sets it), from its case alone (no Simulation): the order the points are
    submitted in, longest first, so that two workers do not end with one long point left on one
    of them. 0 for a point whose case does not build (it fails on its worker, with its message
    in the table)."""
    import copy

    from .. import cost
    from .point import case_and_end_time

    try:
        case, end = case_and_end_time(copy.deepcopy(point.doc), source="cost")
    except ParameterError:
        return 0.0
    return float(len(case.particles)) * cost.steps_estimate(case.params, end)
