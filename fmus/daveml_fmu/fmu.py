"""FMI facade of a static DaveML model: declares the block's variables, calls `core.DavemlBlock`.

`DavemlFmu` is the base; each DaveML FMU is a subclass named as the FMU that sets `model_file`
(fmus/build.py's DaveML entry module inside an FMU: the model shipped beside this file; the
registry's `facade_class` in process: the bundled file). Variables (core.py: which, and why):
- inputs: the model's <isInput/> variables, SI;
- outputs: its <isOutput/> variables, SI, computed at initialisation and after every step from the
  inputs and parameters then (the model is static: no state, any step size);
- parameters: the constants the outputs depend on, tunable (set between steps, they take effect
  at the next step's outputs).
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from ..common.fmi_frame import SuiteSlave
from ..daveml.errors import DavemlError, quote
from .core import DavemlBlock, load_block

HERE = Path(__file__).resolve().parent


@lru_cache(maxsize=8)
def _block(path: str) -> DavemlBlock:
    return load_block(path)


class DavemlFmu(SuiteSlave):
    author = "f16sim"
    requires = ()
    requires_for = {"numpy": "a DaveML model with ungridded tables",
                    "scipy": "a DaveML model with ungridded tables"}
    model_file = ""  # the subclass's DaveML file: absolute, or relative to this folder

    def __init__(self, **kwargs):
        # Set before the frame's __init__, the block is one of the frame's own attributes, not part
        # of the FMU state (fmi_frame.py): a state (copied, pickled) holds only the variables, and
        # the compiled function is never copied.
        self._block = block = _block(str(HERE / self.model_file))
        super().__init__(**kwargs)
        self.description = (f"DaveML (ANSI/AIAA S-119) model {quote(block.model.name, 120)} as an FMU: "
                            f"{len(block.outputs)} outputs = f({len(block.inputs)} inputs, "
                            f"{len(block.parameters)} tunable parameters), every variable SI (each "
                            "description states the conversion from the file's units); "
                            + block.check_text
                            + "".join(f"; the constant {quote(name, 60)} is not a parameter, held at its "
                                      f"file value ({why})" for name, why in block.fixed))
        for signal in block.inputs + block.outputs + block.parameters:
            if hasattr(self, signal.name):  # a name of the facade's own (e.g. "log"): refused, never used
                raise DavemlError(f"{block.model.source}: variable name {quote(signal.name)} is an "
                                  "attribute of the FMU facade: it cannot be an FMU variable name")
            self.declare_unit(signal.unit, dict(signal.exponents))
        for signal in block.inputs:
            self.declare_input(signal.name, signal.start, signal.unit, signal.description)
        for signal, start in zip(block.outputs, block.output_starts):
            self.declare_output(signal.name, start, signal.unit, signal.description)
        for signal in block.parameters:
            self.declare_parameter(signal.name, signal.start, signal.unit, signal.description, tunable=True)
        self._input_names = tuple(s.name for s in block.inputs)
        self._parameter_names = tuple(s.name for s in block.parameters)
        self._output_names = tuple(s.name for s in block.outputs)
        self.exchange_block(self._input_names, self._output_names)

    def initialize_model(self) -> None:
        self._publish()

    def step_model(self, current_time: float, step_size: float) -> None:
        self._publish()

    def _publish(self) -> None:
        """The outputs, into the values block after the inputs (common/exchange.py)."""
        block, n = self._values, len(self._input_names)
        outputs = self._block.evaluate(block[:n].tolist(),
                                       [getattr(self, name) for name in self._parameter_names])
        block[n:] = type(block)("d", outputs)
