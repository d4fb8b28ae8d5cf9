"""FMI facade of the example flight-control law: declares the variables, calls `core.ControlLaw`.

Variables:
- inputs  roll_rate_measured, pitch_rate_measured, yaw_rate_measured (rad/s): the IMU rates;
          bank_angle, pitch_attitude (rad); pilot_<c> for the six actuator channels (rad; thrust N)
- outputs <c>_cmd (rad; thrust N): the actuator commands; pitch_attitude_reference,
          bank_angle_reference (rad): the references held
- parameters: the gains of core.Gains (README.md), declared once there; parameters.py lists
  them under their FMU names
Every input is required: a system that leaves one unconnected is refused (orchestrator/cosim/system.py).
"""
from __future__ import annotations

from ..common.fmi_frame import SuiteSlave
from .core import PILOT_CHANNELS, ControlLaw, Measurements
from .parameters import PARAMETER_DEFAULTS, PARAMETERS, gains_from_parameters

RATE_INPUTS = {"roll_rate_measured": "roll_rate", "pitch_rate_measured": "pitch_rate",
               "yaw_rate_measured": "yaw_rate"}
ATTITUDE_INPUTS = ("bank_angle", "pitch_attitude")


def channel_unit(channel: str) -> str:
    return "N" if channel == "thrust" else "rad"


class Controller(SuiteSlave):
    author = "f16sim"
    requires = ()
    description = ("Example flight-control law: pitch-rate SAS with pitch-attitude hold, "
                   "roll damper with bank-angle hold, washed-out yaw damper, on the measured IMU rates")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._law: ControlLaw | None = None
        for name, rate in RATE_INPUTS.items():
            self.declare_input(name, 0.0, "rad/s", f"measured body {rate.replace('_', ' ')} (IMU)")
        self.declare_input("bank_angle", 0.0, "rad", "bank angle phi", min=-3.1416, max=3.1416)
        self.declare_input("pitch_attitude", 0.0, "rad", "pitch attitude theta", min=-1.5708, max=1.5708)
        for c in PILOT_CHANNELS:
            self.declare_input(f"pilot_{c}", 1.0 if c == "thrust" else 0.0, channel_unit(c),
                               f"pilot {c.replace('_', ' ')} command (the open-loop profile)")
        for c in PILOT_CHANNELS:
            self.declare_output(f"{c}_cmd", 1.0 if c == "thrust" else 0.0, channel_unit(c),
                                f"{c.replace('_', ' ')} command to the actuator")
        self.declare_output("pitch_attitude_reference", 0.0, "rad",
                            "pitch attitude held (captured at engagement: initialisation)")
        self.declare_output("bank_angle_reference", 0.0, "rad", "bank angle held")
        self.declare_parameters(PARAMETERS)  # declared once, as the fields of core.Gains
        self.exchange_block()  # by name, the inputs and outputs read and write their slots

    def initialize_model(self) -> None:
        self._law = ControlLaw(gains_from_parameters({name: getattr(self, name)
                                                      for name in PARAMETER_DEFAULTS}))
        # Engaged at initialisation on the initial inputs: the attitude then is the one held.
        self._law.engage(self._measurements())
        self._publish({c: getattr(self, f"pilot_{c}") for c in PILOT_CHANNELS})
        self.pitch_attitude_reference = self._law.state.pitch_attitude_reference
        self.bank_angle_reference = self._law.gains.bank_angle_reference

    def _measurements(self) -> Measurements:
        return Measurements(**{rate: getattr(self, name) for name, rate in RATE_INPUTS.items()},
                            bank_angle=self.bank_angle, pitch_attitude=self.pitch_attitude)

    def step_model(self, current_time: float, step_size: float) -> None:
        m = self._measurements()
        commands = self._law.step(m, {c: getattr(self, f"pilot_{c}") for c in PILOT_CHANNELS}, step_size)
        self._publish(commands)
        self.pitch_attitude_reference = self._law.state.pitch_attitude_reference

    def _publish(self, commands: dict[str, float]) -> None:
        for c, value in commands.items():
            setattr(self, f"{c}_cmd", value)
