"""Writing a physics core's outputs into a facade's FMI variables, once per step.

The facades keep every FMI variable as a plain instance attribute (SuiteSlave.get_real and the
f16sim export library read them by name), so publishing the outputs of a step is one store per
output into the instance dictionary. This module is compiled with the kernels (fmus/kernels.py):
there the loop below is a C loop of dictionary stores, 4-5 times cheaper than
`namespace.update(zip(names, values))`, which plain Python runs about as fast as this loop.

The Sensors, Actuators and Environment cores go one step further: their `step_variables(variables,
h)` is the whole FMI step in one call from the facade (`core.step_variables(self.__dict__, h)`),
reading each input from the facade's instance dictionary by its FMU name, stepping, and writing
each output there (`write_outputs(variables)` alone at initialisation). Compiled, that is one C
call with the dictionary look-ups and stores in C; the cores keep their ordinary `step` for
everything else. The FMU names come from the cores (`variable_names`, OUTPUT_NAMES), and the
facades declare their variables with them.
"""
from __future__ import annotations


def publish(namespace: dict, names: tuple, values: tuple) -> None:
    """namespace[names[i]] = values[i] for every i (names and values of the same length)."""
    if len(values) != len(names):
        raise ValueError(f"{len(values)} values for {len(names)} names")
    for i in range(len(names)):
        namespace[names[i]] = values[i]
