"""What the master needs of a component, whichever way it runs: the interface, its wiring, its failure.

Two kinds implement `Component`: an FMU through FMI (`fmi_component.FmiComponent`) and an FMU's
facade class in this process (`master.InProcessComponent`). The master plans a run (`Wiring` per
component), binds each component to the run's bus, and steps them all by the path of its mode
(master._stepper).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

Bus = "np.ndarray"  # a run's bus: a float64 array (FMI and in-process)


class StepFailure(RuntimeError):
    """A component refused a step; carries its name and its own error messages."""

    def __init__(self, component: str, message: str):
        super().__init__(f"{component}: {message}")
        self.component = component


@dataclass(frozen=True)
class Wiring:
    """Where one component's values live during a run (worked out by `master.RunPlan`).

    The bus is one float64 vector of the commands, then of each
    component's `outputs` in one piece from live_first: first its live outputs (what others read,
    what stop conditions watch), then those only recorded. So one read of the outputs serves both:
    after a step the component writes bus[live_first : live_first + len(live)] (a step not
    recorded) or all its outputs (a recorded step), and a recorded row is then gathered from the
    bus. A recorded sample holds the commands, then each component's recorded outputs in one piece
    from position record_first, in the order asked for (master._Recording).
    """

    inputs: tuple[str, ...]  # input variable names, in the order set
    sources: np.ndarray  # bus position feeding each input (intp)
    live: tuple[str, ...]
    live_first: int
    recorded: tuple[str, ...]
    record_first: int
    outputs: tuple[str, ...]  # on the bus from live_first: live, then the recorded others


class Component(Protocol):
    """What the master needs of a component: an FMU through FMI or its facade class in this process.

    The bus is a float64 numpy array, which an FMU reads and writes in place through its address
    and the in-process master copies to and from the facades' values blocks. `bind` prepares the hot loop on a run's bus: it leaves what the
    mode's step path needs of the component (an FMU's calls, a facade's entry), and
    read_outputs(), which writes all its outputs into the bus (after initialisation, or for a
    sample taken off the recording grid).
    """

    name: str
    read_outputs: Callable[[], None]

    def real_outputs(self) -> list[str]: ...
    def unit_of(self, variable: str) -> str: ...
    def parameter_values(self) -> dict: ...
    def initialize(self, parameters: dict, inputs: dict, start_time: float) -> None: ...
    def bind(self, wiring: Wiring, bus: Bus) -> None: ...
    def reset(self) -> None: ...
    def close(self) -> None: ...
