"""One step of in-process components: the facades' inputs set, their steps, their outputs read.

The in-process twin of stepper.c (which makes the FMI calls of a step from C): the master's
`monolithic` mode steps every facade through `step_all` once per step. The bus is a float64
array, as through FMI, and each facade's Real inputs and outputs are the slots of its values block
(fmus/common/exchange.py), the memory the f16sim export library reads and writes for
fmi2SetReal/fmi2GetReal: each input is copied from the bus into its slot, the step is the facade's
`do_step` (the one fmi2DoStep calls), and each output is copied from its slot onto the bus. The
same doubles, so a run is bit-identical to the same FMUs through FMI (tests/test_master.py).

This module is compiled with the physics kernels where they are (fmus/kernels.py, asked for by
this package's __init__, COMPILED_MODULES; the same source, plain Python otherwise): its loops
then run in C on typed memoryviews of the bus and the blocks (in_process_stepping.pxd), with no
Python float made.
"""
from __future__ import annotations

from ...fmus.common.fmi_frame import OK as STEP_OK  # the usual answer of a facade's do_step


def block_view(values):
    """`values` (a facade's values block, or the bus) as step_all takes it fastest: compiled, a
    memoryview of this module's own, which a typed memoryview takes without asking the object
    for its buffer again (made once per run, where a step would otherwise ask at every step);
    plain, the object itself. The view holds the object's memory: it is never resized."""
    return values


def step_all(components: tuple, source, bus, t: float, h: float, recorded: bool) -> int:
    """Step each of `components` (in order) over [t, t + h]; return -1, or the index of the first
    whose step was refused (the components after it are not stepped). `source` and `bus` are
    float64 arrays: where the inputs are read (the bus, or Jacobi's copy of it) and where the
    outputs go.

    A component is the tuple (facade, values, log, input_slots, input_sources, live, outputs): its
    facade; the facade's values block (as `block_view` gives it); its log queue, emptied after each step; the block slot of
    each of its inputs and the position of each one's source in `source`; and two (slots, bus
    positions) pairs of its outputs: the live ones, read every step, and all of them, read on a
    recorded step.
    """
    for k in range(len(components)):
        facade, values, log, input_slots, input_sources, live, outputs = components[k]
        for i in range(len(input_slots)):
            values[input_slots[i]] = source[input_sources[i]]
        answer = facade.do_step(t, h)
        if answer is not STEP_OK and not answer:  # the usual step needs no call of FmiAnswer.__bool__
            return k
        log.clear()
        slots, positions = outputs if recorded else live
        for i in range(len(slots)):
            bus[positions[i]] = values[slots[i]]
    return -1
