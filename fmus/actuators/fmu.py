"""FMI facade of the actuator system: declares the variables, calls `core.ActuatorSystem`.

Variables, per channel <c> in aileron, elevator, rudder, nozzle_yaw, nozzle_pitch, thrust:
- input  <c>_cmd             command (rad; thrust in N), clipped to the position limits
- output <c>, <c>_rate       achieved position and rate
- parameters <c>_position_min, <c>_position_max, <c>_rate_limit, <c>_wn, <c>_zeta, <c>_delay,
  <c>_gain (Table 1 defaults) and <c>_initial_position
and two switches: transport_delay (pure delay instead of Pade), initial_position_from_command;
each declared once (core.ChannelParameters, parameters.py) and listed in parameters.PARAMETERS.
"""
from __future__ import annotations

from ..common.fmi_frame import SuiteSlave
from .core import TABLE_1, ActuatorSystem, block_layout, block_view, variable_names
from .parameters import PARAMETER_DEFAULTS, PARAMETERS, actuators_from_parameters, rest_position


class Actuators(SuiteSlave):
    author = "f16sim"
    requires = ("numpy", "scipy")
    description = ("F-16 actuators, document section 4: six channels (aileron, elevator, rudder, "
                   "nozzle yaw, nozzle pitch, thrust), each command -> position clip -> delay "
                   "(first-order Pade or pure transport) -> rate- and position-limited second order")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._system: ActuatorSystem | None = None
        names = [variable_names(p) for p in TABLE_1]  # (command, position, rate) per channel
        self._commands = [command for command, _, _ in names]
        for p, (command, _, _) in zip(TABLE_1, names):
            self.declare_input(command, rest_position(p), p.unit,
                               f"{p.name} command; clipped to "
                               f"[{p.name}_position_min, {p.name}_position_max]")
        for p, (_, position, rate) in zip(TABLE_1, names):
            self.declare_output(position, rest_position(p), p.unit, f"achieved {p.name} position")
            self.declare_output(rate, 0.0, p.rate_unit, f"achieved {p.name} rate")
        self.declare_parameters(PARAMETERS)  # declared once (see parameters.py)
        self.exchange_block(*block_layout(TABLE_1))  # the core's order (ActuatorSystem.step_block)
        self._views["core"] = block_view(self._values)

    def initialize_model(self) -> None:
        setup = actuators_from_parameters({name: getattr(self, name) for name in PARAMETER_DEFAULTS})
        self._system = ActuatorSystem(setup.channels, setup.delay_model)
        if setup.initial_position_from_command:
            self._system.reset_to_commands(self.values(self._commands))
        else:
            self._system.reset_to_positions(setup.initial_positions)
        self._system.write_block(self._values)

    def step_model(self, current_time: float, step_size: float) -> None:
        self._system.step_block(self._views["core"], step_size)  # reads the commands, writes the outputs

    def internal_step(self) -> float:
        return min(channel.max_internal_step for channel in self._system.channels)
