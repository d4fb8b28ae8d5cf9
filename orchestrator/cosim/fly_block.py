"""A block of steps flown without returning to the master: commands in, steps, record, stops.

The master (master.py, `_loop`) flies a run as blocks of up to BLOCK_STEPS steps. Per step k of a
block, in this order, as the master's step always did:
- Ctrl-C: when `interrupted[0]` is set (the master's SIGINT handler sets it), the block ends
  before the step (INTERRUPTED);
- the varying commands of step k written into the bus (`command_values[k - first]`, evaluated by
  the master before the block at t0 + k h);
- every component stepped once over [t0 + k h, t0 + (k + 1) h] by `step_all(entries, source, bus,
  t, h, recorded)` (in_process_stepping.step_all, or the FMI path's Python calls): a refused step
  ends the block (FAILED, `state[DETAIL]` = what step_all returned);
- on a recorded step ((k + 1) a multiple of `decimation`) the sample at t0 + (k + 1) h written into
  column `state[ROWS]` of the record block (row 0 the time, row 1 + j the bus value at
  `sources[j]`), and with `stop_on_nan` a NaN in it ends the block (NAN);
- the stop checks: the bus value at `check_positions[i]` below `below[i]` or above `above[i]`
  (or equal to either where `inclusive[i]`) ends the block (STOPPED, `state[DETAIL]` = i).
`state[STEP]` is the step being flown (the step a block ended at, or `last`), so that an exception
out of a step (a Python FMU's StepFailure, a second Ctrl-C) still says where the run was.

The same source is the in-process master's compiled block loop (fmus/kernels.py, asked for by
this package's __init__; C types from fly_block.pxd) and the plain loop of every path stepped from
Python; stepper.c's f16sim_fly is its C twin for FMUs through FMI. All three make the same calls
on the same values, so a run is bit-identical whichever flies it (tests/test_fly_block.py).
"""
from __future__ import annotations

import numpy as np

# Steps of a block at most: few enough that the master sees Ctrl-C promptly also where the SIGINT
# handler can run only between blocks (FMUs without Python inside), enough that a block's return
# to Python is a negligible share of its cost; progress is reported at every block's end.
BLOCK_STEPS = 1000
# Outcomes of a block (stepper.c's FLY_* codes)
DONE, FAILED, STOPPED, NAN, INTERRUPTED = 0, 1, 2, 3, 4
# Positions in `state`
STEP, ROWS, DETAIL = 0, 1, 2
COMPILED = not __file__.endswith(".py")


def fly(step_all, entries, bus, jacobi, t0, h, first, last, decimation,
        command_positions, command_values, check_positions, below, above, inclusive,
        sources, gather, block, state, interrupted, stop_on_nan):
    """Fly steps first .. last - 1 (module docstring); return the outcome (DONE when every step
    was flown). `gather(bus)`: the values at `sources`, for the plain loop's record (the compiled
    loop reads them one by one)."""
    n_commands = len(command_positions)
    n_checks = len(check_positions)
    n_columns = len(sources)
    values = bus  # a typed view of the float64 bus where compiled (fly_block.pxd)
    row = state[ROWS]
    for k in range(first, last):
        state[STEP] = k
        if interrupted[0]:
            return INTERRUPTED
        t = t0 + k * h
        j = k - first
        for c in range(n_commands):
            values[command_positions[c]] = command_values[j, c]
        recorded = (k + 1) % decimation == 0
        source = bus.copy() if jacobi else bus  # Jacobi: every input sees the values at t
        failed = step_all(entries, source, bus, t, h, recorded)
        if failed >= 0:
            state[DETAIL] = failed
            return FAILED
        if recorded:
            block[0, row] = t0 + (k + 1) * h
            if not COMPILED:
                nan = _record(block, row, gather(bus) if n_columns else ())
            else:
                nan = False
                for c in range(n_columns):
                    value = values[sources[c]]
                    block[c + 1, row] = value
                    nan = nan or value != value
            row += 1
            state[ROWS] = row
            if nan and stop_on_nan:
                return NAN
        for i in range(n_checks):
            value = values[check_positions[i]]
            if inclusive[i]:
                if value <= below[i] or value >= above[i]:
                    state[DETAIL] = i
                    return STOPPED
            elif value < below[i] or value > above[i]:
                state[DETAIL] = i
                return STOPPED
    state[STEP] = last
    return DONE


def _record(block, row, values) -> bool:
    """The plain loop's record of one sample (numpy's copy of a whole column, where the compiled
    loop copies value by value): whether a value is NaN."""
    column = block[1:, row]
    column[:] = values
    return bool(np.isnan(column).any())
