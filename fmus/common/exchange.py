"""How a physics core and its facade exchange a step's values: through one block of C doubles.

Each FMU instance owns one values block (`new_block`: an `array('d')`, contiguous doubles), with
one slot per Real input and output, laid out once by the frame (fmi_frame.SuiteSlave
.exchange_block) in the core's own order: its inputs (a core's INPUT_NAMES), then its outputs
(OUTPUT_NAMES). The names stay the core's; the slots follow from their order, so each name is
written once. The parameters and the variables of other types stay attributes of the facade.

- A core's `step_block(values, h)` is the whole step in one call from the facade: it reads its
  inputs from values[0 : n_inputs], steps, and writes its outputs into the slots after them
  (`write_block(values)` alone at initialisation). Where the core is compiled with the kernels
  (fmus/kernels.py), `values` is a typed `double[::1]` memoryview (the core's .pxd): reads and
  writes are C array accesses, with no dictionary and no Python float.
- The f16sim export library (fmus/export) takes the block's memory once, when the slave is made,
  with the slot of each Real value reference (`_real_slots`) and one byte per slot saying whether
  its variable can be set now (`_settable_slots`, kept by the frame with its FMI state machine):
  fmi2SetReal of an input and fmi2GetReal of an input or output are then C array accesses, with no
  Python call. The in-process master copies between its bus and the blocks the same way
  (orchestrator/cosim/in_process_stepping.py).
- By name, every block variable is still an attribute of the facade (`BlockVariable`, installed on
  the facade's class): pythonfmu's getters, `SuiteSlave.values`, the tests, a facade that computes
  by name (the controller) read and write the slot through it.

A typed memoryview asks the object it is given for its buffer and checks its format at every
call, unless it is given a memoryview of its own module (Cython's memoryview type is each
module's own): each core module has `block_view(values)`, which makes one, and a facade keeps one
per core module in its `_views` (made once per instance, kept out of the FMU state: it is a view
of the block, which the state restores in place) to pass at every step. In plain Python
`block_view` returns the block itself.

The block is never resized (the export library holds its memory; an array whose buffer is held
refuses to be) and an FMU state restores it in place.
"""
from __future__ import annotations

from array import array


def new_block(n: int) -> array:
    """A values block of n slots, all 0.0."""
    return array("d", bytes(8 * n))


class BlockVariable:
    """A facade's variable held in its values block, by name: a data descriptor on the facade's
    class that reads and writes the instance's slot of that name (`_slots`), or, on an instance
    that holds no such slot (not laid out yet), its instance dictionary."""

    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        slot = instance._slots.get(self.name)
        if slot is None:
            try:
                return instance.__dict__[self.name]
            except KeyError:
                raise AttributeError(self.name) from None
        return instance._values[slot]

    def __set__(self, instance, value) -> None:
        slot = instance._slots.get(self.name)
        if slot is None:
            instance.__dict__[self.name] = value
        else:
            instance._values[slot] = value
