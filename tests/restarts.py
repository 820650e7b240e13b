"""Checkpoint round trips for the tests: a run stopped after some steps, its checkpoint
restored into a fresh Simulation of the same case, and run on."""

import warpsph


def resumed_run(case, threads: int, before: int, after: int) -> warpsph.Simulation:
    """``before`` steps, a checkpoint, a fresh Simulation restored from it, ``after`` steps more
    (the caller closes it)."""
    first = warpsph.Simulation(case, threads=threads)
    for _ in range(before):
        first.step()
    arrays, meta = first.checkpoint_state()
    first.close()
    resumed = warpsph.Simulation(case, threads=threads)
    resumed.restore_state(arrays, meta)
    for _ in range(after):
        resumed.step()
    return resumed
