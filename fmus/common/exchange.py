"""Writing a physics core's outputs into a facade's FMI variables, once per step.

The facades keep every FMI variable as a plain instance attribute (SuiteSlave.get_real and the
f16sim export library read them by name), so publishing the outputs of a step is one store per
output into the instance dictionary. This module is compiled with the kernels (fmus/kernels.py):
there the loop below is a C loop of dictionary stores, 4-5 times cheaper than
`namespace.update(zip(names, values))`, which plain Python runs about as fast as this loop.
"""
from __future__ import annotations


def publish(namespace: dict, names: tuple, values: tuple) -> None:
    """namespace[names[i]] = values[i] for every i (names and values of the same length)."""
    if len(values) != len(names):
        raise ValueError(f"{len(values)} values for {len(names)} names")
    for i in range(len(names)):
        namespace[names[i]] = values[i]
