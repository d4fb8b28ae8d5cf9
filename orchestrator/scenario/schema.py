"""Scenarios: TOML files that say what to fly. Validated completely before anything runs.
Every key with its unit, default and allowed values: docs/scenarios.md, generated from KEYS,
INITIAL_KEYS, TRIM_KEYS, the profiles' and campaigns' keys and the FMUs' parameters
(python -m f16sim.orchestrator.scenario.reference). A scenario with every table:

    name = "elevator-doublet"
    description = "2 deg elevator doublet from the document set-up"
    duration = 20.0                  # s
    step = 0.001                     # s, communication step
    scheme = "gauss-seidel"          # or "jacobi"
    base_commands = "document"       # "document": elevator holding alpha0, thrust = drag0; "zero";
                                     # "trim" (the default with initial_condition = "trim")
    aircraft = "document"            # the Airframe's data set: "document" or "nasa_f16" (NASA's
                                     # DaveML F-16; its engine takes [commands.throttle_pct])

    [initial_condition]              # the airframe's initial state; angles in deg, SI otherwise
    airspeed = 200.0                 # m/s
    alpha_deg = 2.8648
    altitude = 10.0                  # m (z_D = -altitude)

    # or, instead of the table: start in equilibrium (orchestrator/analysis/trim.py, docs/trim.md)
    initial_condition = "trim"       # base_commands then defaults to "trim": the trim positions
    [trim]
    airspeed = 200.0                 # m/s
    altitude = 1000.0                # m
    flight_path_angle_deg = 0.0      # optional, default 0
    turn_rate_deg_s = 0.0            # optional: steady coordinated turn, positive right
    sideslip_deg = 0.0               # optional: a steady sideslip instead of a coordinated flight
    heading_deg = 0.0                # optional
    nozzle_pitch_deg = 0.0           # optional: fixed nozzle deflections (default 0)
    nozzle_yaw_deg = 0.0
    alpha_max_deg = 25.0             # optional: the alpha bound of the trim

    [commands.elevator_deg]          # open-loop profiles (see profiles.py), added to the base
    type = "doublet"
    start = 1.0
    width = 0.5
    amplitude = 2.0

    [turbulence]                     # Environment parameters by name, plus level by word
    level = "moderate"               # none, light, moderate, severe
    seed = 1

    [sensors]                        # Sensors parameters by name
    seed = 2

    [parameters.Airframe]            # any FMU parameter by its variable name, SI units
    mass = 9500.0

    [recording]
    decimation = 10                  # keep every 10th step
    signals = ["Airframe.alpha"]     # default: every output

    [controller]                     # optional: a flight-control FMU between sensors and actuators
    model = "Controller"             # a suite FMU (fmus/build.py); default "Controller"
    name = "Controller"              # its instance name; default "Controller"
    inputs = { pitch_rate_measured = "Sensors.angular_rate_y_measured" }   # controller input <- output
    outputs = { elevator_cmd = "Actuators.elevator_cmd" }                   # output -> input it drives
                                     # both default to the example Controller's wiring
    [controller.parameters]          # the controller's parameters by name, SI
    pitch_rate_gain = 0.05

    [stop]
    ground = true                    # stop when the altitude crosses 0
    nan = true
    alpha_max_deg = 30.0             # envelope; omit for none
    load_factor_max = 9.0

    [campaign]                       # optional: a Monte Carlo campaign (f16sim campaign, docs/campaign.md)
    runs = 100
    seed = 2026                      # the campaign seed; run i draws from (seed, i)
    signals = ["Airframe.alpha"]     # saved for every run and drawn with percentile bands
    [dispersions.Airframe]           # per run, a parameter drawn from a distribution (SI)
    mass = { normal = [9000.0, 270.0] }          # or { uniform = [low, high] }, { list = [a, b] }
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

from ...fmus.airframe.core import EARTH_RADIUS, InitialCondition, document_scenario_commands
from ...fmus.build import FMU_FOLDERS
from ..cosim.master import SCHEMES, StopCondition
from .profiles import DEG, Profile, ScenarioError, build_profile, split_unit
from ..cosim.system import ACTUATOR_CHANNELS, COMMAND_CHANNELS, COMMAND_UNITS, SystemDescription, f16_system

if TYPE_CHECKING:
    from ..campaign import CampaignSpec

# The bundled scenarios: the repository's scenarios/ folder, installed as package data.
SCENARIO_DIR = Path(str(files("f16sim.scenarios")))



@dataclass(frozen=True)
class Key:
    """A scenario key as users write it (docs/scenarios.md is generated from these tables:
    python -m f16sim.orchestrator.scenario.reference)."""

    unit: str  # "-" for none
    default: object  # the value when the key is absent; None: none (required, or off)
    allowed: str
    meaning: str


# The top level and the tables whose keys are not FMU parameters. Nested tables by dotted name.
KEYS: dict[str, Key] = {
    "name": Key("-", None, "a string", "the scenario's name, in run folders and plot titles "
                "(default: the file's name without .toml)"),
    "description": Key("-", "", "a string", "what it flies and why; `f16sim list-scenarios` shows it"),
    "duration": Key("s", 50.0, "> 0, a whole number of steps", "simulated time"),
    "step": Key("s", 1e-3, "(0, 1]", "communication step: every FMU advances this much per master step"),
    "scheme": Key("-", "gauss-seidel", " or ".join(f'"{s}"' for s in SCHEMES),
                  "coupling: each component reads the outputs its predecessors produced this step "
                  "(Gauss-Seidel) or all read last step's (Jacobi); docs/master.md"),
    "base_commands": Key("-", "document", '"document", "zero" or "trim"',
                         'the constant commands the [commands] profiles add to: "document" holds the '
                         'initial alpha in pitch-moment balance with thrust = drag (document aircraft '
                         'only); "zero": surfaces 0, thrust at its lower limit; "trim" (the default '
                         'with initial_condition = "trim"): the trim positions'),
    "aircraft": Key("-", "document", '"document" or "nasa_f16"',
                    "the Airframe's data set: the document's linear aerodynamics, or NASA's DaveML "
                    "F-16 (its engine takes [commands.throttle_pct]); docs/aircraft-data.md"),
    "initial_condition": Key("-", None, '"trim" or a table (below)',
                             "the airframe's initial state; absent: the Airframe's defaults"),
    "trim": Key("-", None, 'a table (below), with initial_condition = "trim"',
                "the flight condition to start in equilibrium at"),
    "commands": Key("-", None, "tables `[commands.<channel>_<unit>]` (below)", "open-loop command profiles"),
    "turbulence": Key("-", None, "level and Environment parameters (below)", "atmosphere and turbulence"),
    "sensors": Key("-", None, "Sensors parameters (below)", "the IMU's errors and seeds"),
    "parameters": Key("-", None, "tables `[parameters.<Component>]` of its parameters (below)",
                      "any FMU parameter by its variable name, SI units"),
    "recording": Key("-", None, "a table (below)", "what the run records"),
    "stop": Key("-", None, "a table (below)", "when the run stops before its duration"),
    "controller": Key("-", None, "a table (below)", "a flight-control FMU between sensors and actuators"),
    "campaign": Key("-", None, "a table (below)", "a Monte Carlo campaign: `f16sim campaign`, docs/campaign.md"),
    "dispersions": Key("-", None, "tables `[dispersions.<Component>]` (below)",
                       "per run, parameters drawn from distributions"),
    "recording.decimation": Key("-", 1, "an integer >= 1", "keep every n-th step"),
    "recording.signals": Key("-", None, 'a list of "Component.output" names',
                             "the signals recorded (absent: every output of every component)"),
    "stop.ground": Key("-", True, "true or false", "stop when the altitude goes below 0 m (there is no "
                       "ground model)"),
    "stop.nan": Key("-", True, "true or false", "stop at the first NaN or infinite output"),
    "stop.alpha_max_deg": Key("deg", None, "(0, 180]", "stop when |alpha| exceeds it (absent: no limit)"),
    "stop.load_factor_max": Key("-", None, "> 0", "stop when |load factor| exceeds it (absent: no limit)"),
    "controller.model": Key("-", "Controller", "an FMU of the suite (fmus/build.py)", "the control law's FMU"),
    "controller.name": Key("-", "Controller", "a string", "its instance name, in the recorded signal names"),
    "controller.inputs": Key("-", None, 'a table input = "Component.output"',
                             "what each controller input reads (default for model = \"Controller\": "
                             "the example's wiring, docs/master.md)"),
    "controller.outputs": Key("-", None, 'a table output = "Component.input"',
                              "the input each controller output drives (default as for inputs)"),
    "controller.parameters": Key("-", None, "the controller's parameters (below)",
                                 "its parameters by name, SI"),
}


def _keys_of(table: str) -> set[str]:
    return {k.partition(".")[2] for k in KEYS if k.startswith(f"{table}.")}


TOP_KEYS = {k for k in KEYS if "." not in k}
CONTROLLER_KEYS = _keys_of("controller")
RECORDING_KEYS = _keys_of("recording")
STOP_KEYS = _keys_of("stop")
INITIAL_KEYS = {  # key -> (Airframe parameter, factor to SI); units and defaults are the parameter's
    "airspeed": ("initial_airspeed", 1.0), "alpha_deg": ("initial_alpha", DEG),
    "beta_deg": ("initial_beta", DEG), "p_deg_s": ("initial_p", DEG), "q_deg_s": ("initial_q", DEG),
    "r_deg_s": ("initial_r", DEG), "phi_deg": ("initial_phi", DEG), "theta_deg": ("initial_theta", DEG),
    "psi_deg": ("initial_psi", DEG), "north": ("initial_x_N", 1.0), "east": ("initial_y_E", 1.0),
    "altitude": ("initial_z_D", -1.0),
}
TRIM_KEYS = {  # key -> (FlightCondition field, factor to SI, unit, meaning); defaults: the field's
    "airspeed": ("airspeed", 1.0, "m/s", "true airspeed V (required)"),
    "altitude": ("altitude", 1.0, "m", "geometric altitude h (required)"),
    "flight_path_angle_deg": ("flight_path_angle", DEG, "deg", "flight-path angle gamma, climb > 0"),
    "turn_rate_deg_s": ("turn_rate", DEG, "deg/s", "steady coordinated turn rate, right > 0"),
    "sideslip_deg": ("sideslip", DEG, "deg", "a steady sideslip instead of a coordinated flight "
                     "(absent: coordinated, no lateral specific force)"),
    "heading_deg": ("heading", DEG, "deg", "heading psi at t = 0"),
    "nozzle_pitch_deg": ("nozzle_pitch", DEG, "deg", "fixed nozzle pitch deflection"),
    "nozzle_yaw_deg": ("nozzle_yaw", DEG, "deg", "fixed nozzle yaw deflection"),
    "alpha_max_deg": ("alpha_max", DEG, "deg", "the bound on |alpha| the trim searches within"),
}
TURBULENCE_LEVELS = {"none": 0, "light": 1, "moderate": 2, "severe": 3}
# The lowest altitude a run may start at (m): the ground stop ends a run below it after one step.
GROUND_ALTITUDE = 0.0


@dataclass
class Scenario:
    name: str
    description: str
    duration: float
    step: float
    scheme: str
    system: SystemDescription
    parameters: dict[str, dict]  # per component, resolved FMU parameter values (SI)
    commands: dict[str, Profile]  # channel -> profile (SI)
    decimation: int
    signals: dict[str, list[str]] | None
    stop_conditions: list[StopCondition]
    stop_on_nan: bool
    source: dict = field(default_factory=dict)  # the TOML as read, for the run record
    campaign: "CampaignSpec | None" = None  # [campaign] and [dispersions] (orchestrator/campaign.py)

    def resolved(self) -> dict:
        """What the run record stores: the scenario as read and the parameter values it set."""
        return {"name": self.name, "description": self.description, "duration_s": self.duration,
                "step_s": self.step, "scheme": self.scheme, "parameters": self.parameters,
                "decimation": self.decimation, "source": self.source}


def _facade_variables(model: str) -> dict:
    """Variables of an FMU (name -> pythonfmu variable) from its facade class, without building."""
    import importlib

    facade = getattr(importlib.import_module(f"f16sim.fmus.{FMU_FOLDERS[model]}.fmu"), model)
    return {v.name: v for v in facade(instance_name="scenario-check").vars.values()}


def _check_keys(where: str, table: dict, allowed: set[str]) -> None:
    for key in table:
        if key not in allowed:
            shown = key if key.isprintable() and key.strip() == key and key else repr(key)
            raise ScenarioError(f"{where}{shown}: unknown key; allowed: {', '.join(sorted(allowed))}")


def _table(where: str, value) -> dict:
    """`value` if it is a TOML table, else a ScenarioError naming the key (scenario files come
    from anywhere: every value is checked for its type before it is used)."""
    if not isinstance(value, dict):
        shown = repr(value)
        raise ScenarioError(f"{where} = {shown if len(shown) <= 80 else shown[:77] + '...'}: "
                            "expected a table")
    return value


def _number(where: str, value, low: float = -math.inf, high: float = math.inf, *, low_open=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{where} = {value!r}: expected a finite number")
    if value < low or value > high or (low_open and value == low):
        bracket = "(" if low_open else "["
        raise ScenarioError(f"{where} = {value!r}: expected a value in {bracket}{low}, {high}]")
    return float(value)


def _parameter_value(where: str, variable, value):
    kind = type(variable).__name__
    if kind == "Boolean":
        if not isinstance(value, bool):
            raise ScenarioError(f"{where} = {value!r}: expected true or false")
        return value
    if kind == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where} = {value!r}: expected an integer")
        return value
    if kind == "String":
        if not isinstance(value, str):
            raise ScenarioError(f"{where} = {value!r}: expected a string")
        return value
    return _number(where, value)


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file (a path, or a bundled scenario's name)."""
    path = Path(path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{path.name}.toml"
    if not path.is_file():
        raise ScenarioError(f"scenario {str(path)!r}: no such file; bundled: {', '.join(bundled())}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path.name}: not valid TOML: {exc}") from None
    except (UnicodeDecodeError, OSError) as exc:
        raise ScenarioError(f"{path.name}: cannot read: {exc}") from None
    try:
        return from_dict(data, path.parent, default_name=path.stem)
    except ScenarioError as exc:  # the file, then the key, the value and what is allowed
        raise ScenarioError(f"{path.name}: {exc}") from None


def bundled() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def from_dict(data: dict, base_dir: Path = Path("."), default_name: str = "scenario") -> Scenario:
    _check_keys("", data, TOP_KEYS)
    system = f16_system()
    if "controller" in data:
        system = _with_controller(data["controller"], system)
    variables = {name: _facade_variables(model) for name, model in system.components.items()}
    duration = _number("duration", data.get("duration", KEYS["duration"].default), 0.0, low_open=True)
    step = _number("step", data.get("step", KEYS["step"].default), 0.0, 1.0, low_open=True)
    if not math.isclose(round(duration / step) * step, duration, rel_tol=1e-9):
        raise ScenarioError(f"duration = {duration}: expected a whole number of steps of {step} s")
    scheme = data.get("scheme", KEYS["scheme"].default)
    if scheme not in SCHEMES:
        raise ScenarioError(f"scheme = {scheme!r}: expected one of {', '.join(SCHEMES)}")

    parameters: dict[str, dict] = {name: {} for name in system.components}

    def set_parameter(component: str, name: str, value, where: str):
        v = variables[component].get(name)
        if v is None or v.causality.name != "parameter":
            known = sorted(n for n, x in variables[component].items() if x.causality.name == "parameter")
            raise ScenarioError(f"{where}: {component} has no parameter {name!r}; "
                                f"its parameters: {', '.join(known)}")
        _refuse_bound(system, component, name, where)
        parameters[component][name] = _parameter_value(where, v, value)

    if "aircraft" in data:
        from ...fmus.airframe.data_sets import DATA_SETS
        if data["aircraft"] not in DATA_SETS:
            raise ScenarioError(f"aircraft = {data['aircraft']!r}: expected one of {', '.join(DATA_SETS)}")
        set_parameter("Airframe", "aircraft", data["aircraft"], "aircraft")
    initial = data.get("initial_condition", {})
    trimmed = initial == "trim"
    if trimmed:
        initial = {}
    elif not isinstance(initial, dict):
        raise ScenarioError(f"initial_condition = {initial!r}: expected \"trim\" or a table of "
                            f"{', '.join(sorted(INITIAL_KEYS))}")
    elif "trim" in data:
        raise ScenarioError('trim: a [trim] table needs initial_condition = "trim"')
    _check_keys("initial_condition.", initial, set(INITIAL_KEYS))
    for key, value in initial.items():
        name, factor = INITIAL_KEYS[key]
        low = GROUND_ALTITUDE if key == "altitude" else -math.inf
        set_parameter("Airframe", name, _number(f"initial_condition.{key}", value, low) * factor,
                      f"initial_condition.{key}")

    turbulence = dict(_table("turbulence", data.get("turbulence", {})))
    if "level" in turbulence:
        level = turbulence.pop("level")
        if not isinstance(level, str) or level not in TURBULENCE_LEVELS:
            raise ScenarioError(f"turbulence.level = {level!r}: expected one of {', '.join(TURBULENCE_LEVELS)}")
        set_parameter("Environment", "turbulence_intensity", TURBULENCE_LEVELS[level], "turbulence.level")
    for key, value in turbulence.items():
        set_parameter("Environment", key, value, f"turbulence.{key}")
    for key, value in data.get("controller", {}).get("parameters", {}).items():
        set_parameter(system.order[-1], key, value, f"controller.parameters.{key}")
    for key, value in _table("sensors", data.get("sensors", {})).items():
        set_parameter("Sensors", key, value, f"sensors.{key}")
    overrides = _table("parameters", data.get("parameters", {}))
    _check_keys("parameters.", overrides, set(system.components))
    for component, table in overrides.items():
        for key, value in _table(f"parameters.{component}", table).items():
            set_parameter(component, key, value, f"parameters.{component}.{key}")
    start_down = overrides.get("Airframe", {}).get("initial_z_D", -GROUND_ALTITUDE)
    if start_down > -GROUND_ALTITUDE:
        raise ScenarioError(f"parameters.Airframe.initial_z_D = {start_down!r}: a start {start_down:g} m "
                            f"below the ground; expected a value in (-inf, {-GROUND_ALTITUDE:g}] (z_D "
                            f"points down: z_D = -altitude)")

    trim_commands = _trim(data.get("trim"), parameters, set_parameter) if trimmed else None
    commands = _commands(data, base_dir, parameters["Airframe"], trim_commands)

    recording = _table("recording", data.get("recording", {}))
    _check_keys("recording.", recording, RECORDING_KEYS)
    decimation = recording.get("decimation", KEYS["recording.decimation"].default)
    if isinstance(decimation, bool) or not isinstance(decimation, int) or decimation < 1:
        raise ScenarioError(f"recording.decimation = {decimation!r}: expected an integer >= 1")
    signals = None
    if "signals" in recording:
        signals = {}
        if not isinstance(recording["signals"], list):
            raise ScenarioError(f"recording.signals = {recording['signals']!r}: expected a list of "
                                "'Component.variable'")
        for s in recording["signals"]:
            component, _, var = str(s).partition(".")
            v = variables.get(component, {}).get(var)
            if v is None or v.causality.name != "output":
                raise ScenarioError(f"recording.signals: {s!r} is not an output 'Component.variable' of "
                                    f"{', '.join(system.components)}")
            signals.setdefault(component, []).append(var)

    stop = _table("stop", data.get("stop", {}))
    _check_keys("stop.", stop, STOP_KEYS)
    conditions = []
    if stop.get("ground", KEYS["stop.ground"].default):
        conditions.append(StopCondition("Airframe.altitude", lambda h: h < 0.0,
                                        "ground crossing (altitude < 0 m; there is no ground model)"))
    if "alpha_max_deg" in stop:
        limit = _number("stop.alpha_max_deg", stop["alpha_max_deg"], 0.0, 180.0, low_open=True) * DEG
        conditions.append(StopCondition("Airframe.alpha", lambda a: abs(a) > limit,
                                        f"|alpha| > {stop['alpha_max_deg']} deg (envelope)"))
    if "load_factor_max" in stop:
        n_max = _number("stop.load_factor_max", stop["load_factor_max"], 0.0, low_open=True)
        conditions.append(StopCondition("Airframe.load_factor", lambda n: abs(n) > n_max,
                                        f"|load factor| > {n_max} (envelope)"))

    campaign = None
    if "campaign" in data or "dispersions" in data:
        from ..campaign import campaign_spec

        campaign = campaign_spec(_table("campaign", data.get("campaign", {})),
                                 _table("dispersions", data.get("dispersions", {})), variables, signals)
    for d in campaign.dispersions if campaign else ():
        component, _, name = d.key.partition(".")
        _refuse_bound(system, component, name, f"dispersions.{d.key}")
    _check_aircraft_parameters(parameters["Airframe"], campaign)
    return Scenario(
        name=str(data.get("name", default_name)), description=str(data.get("description", "")),
        duration=duration, step=step, scheme=scheme, system=system, parameters=parameters,
        commands=commands, decimation=decimation, signals=signals, stop_conditions=conditions,
        stop_on_nan=bool(stop.get("nan", KEYS["stop.nan"].default)), source=data, campaign=campaign)


def _refuse_bound(system: SystemDescription, component: str, name: str, where: str) -> None:
    """A parameter the system derives from another component's (a binding) is not set or
    dispersed by a scenario: its value would contradict the binding, or repeat it."""
    binding = system.binding_of(component, name)
    if binding is not None:
        raise ScenarioError(f"{where}: {binding.target} is bound to {binding.description}, derived "
                            f"from the {binding.source} parameters (docs/master.md, \"Parameter "
                            f"bindings\"); set or disperse those instead")


def _check_aircraft_parameters(airframe: dict, campaign) -> None:
    """Refuse Airframe parameters (set or dispersed) that the chosen aircraft does not use: NASA's
    F-16 takes its mass, inertia and aerodynamics from its files, the document's has no CG input."""
    from ...fmus.airframe.data_sets import unused_parameters

    aircraft = airframe.get("aircraft", "document")
    unused = unused_parameters(aircraft)
    dispersed = [d.key.partition(".")[2] for d in (campaign.dispersions if campaign else ())
                 if d.key.partition(".")[0] == "Airframe"]
    for name in [n for n in airframe if n in unused] + [n for n in dispersed if n in unused]:
        where = "dispersions.Airframe" if name in dispersed else "parameters.Airframe"
        raise ScenarioError(f"{where}.{name}: aircraft = {aircraft!r} does not use {name!r} "
                            f"(docs/aircraft-data.md); "
                            + ("NASA's F-16 takes mass, inertia, geometry and aerodynamics from "
                               "its DaveML files: set or disperse cg_position instead"
                               if aircraft == "nasa_f16" else
                               "cg_position and aero_model apply to aircraft = 'nasa_f16'"))


def _with_controller(table, system: SystemDescription) -> SystemDescription:
    """The system with the [controller] table's FMU plugged in (validated: orchestrator/cosim/system.py)."""
    from ..cosim.system import InterfaceError, example_controller_mapping, with_controller

    if not isinstance(table, dict):
        raise ScenarioError(f"controller = {table!r}: expected a table with model, inputs, outputs")
    _check_keys("controller.", table, CONTROLLER_KEYS)
    model = table.get("model", KEYS["controller.model"].default)
    name = table.get("name", KEYS["controller.name"].default)
    if not isinstance(model, str) or model not in FMU_FOLDERS:
        raise ScenarioError(f"controller.model = {model!r}: expected an FMU of the suite: "
                            f"{', '.join(FMU_FOLDERS)}")
    default_inputs, default_outputs = example_controller_mapping()
    mapping = {}
    for key, default in (("inputs", default_inputs), ("outputs", default_outputs)):
        value = table.get(key, default if model == "Controller" else None)
        if not isinstance(value, dict) or not all(isinstance(v, str) for v in value.values()):
            raise ScenarioError(f"controller.{key}: expected a table variable = \"Component.variable\"")
        mapping[key] = value
    if not isinstance(table.get("parameters", {}), dict):
        raise ScenarioError("controller.parameters: expected a table of parameter values")
    try:
        return with_controller(system, model, mapping["inputs"], mapping["outputs"], name=str(name))
    except InterfaceError as exc:
        raise ScenarioError(f"controller: {exc}") from None


def _trim(table, parameters: dict[str, dict], set_parameter) -> dict[str, float]:
    """Trim for the [trim] condition with the scenario's Airframe and Actuators parameters (the
    aircraft, gravity, the actuators' limits and gains: the models the FMUs will build from the
    same values); set the Airframe's initial state and the Actuators' initial positions to it;
    return the commands that hold it (SI)."""
    from ...fmus.actuators.parameters import actuator_channels_from_parameters
    from ...fmus.airframe.parameters import airframe_from_parameters
    from ...fmus.common.errors import ParameterError
    from ..analysis.trim import FlightCondition, TrimError, trim

    if not isinstance(table, dict):
        raise ScenarioError('initial_condition = "trim": expected a [trim] table with airspeed and altitude')
    _check_keys("trim.", table, set(TRIM_KEYS))
    for key in ("airspeed", "altitude"):
        if key not in table:
            raise ScenarioError(f"trim.{key}: missing (required with initial_condition = \"trim\")")
    condition = {TRIM_KEYS[k][0]: _number(f"trim.{k}", v, GROUND_ALTITUDE if k == "altitude" else -math.inf)
                 * TRIM_KEYS[k][1] for k, v in table.items()}
    try:
        airframe = airframe_from_parameters(parameters["Airframe"])
        actuators = actuator_channels_from_parameters(parameters["Actuators"])
        result = trim(FlightCondition(**condition), airframe.aircraft, airframe.gravity, actuators)
    except (TrimError, ParameterError) as exc:
        raise ScenarioError(f"trim: {exc}") from None
    ic = result.initial_condition()
    for name, value in (("airspeed", ic.airspeed), ("alpha", ic.alpha), ("beta", ic.beta), ("p", ic.p),
                        ("q", ic.q), ("r", ic.r), ("phi", ic.phi), ("theta", ic.theta),
                        ("psi", ic.psi), ("z_D", ic.z_D)):
        set_parameter("Airframe", f"initial_{name}", value, "trim")
    # The actuators start at rest at the trim positions whatever the commands do at t = 0.
    set_parameter("Actuators", "initial_position_from_command", False, "trim")
    for channel in ACTUATOR_CHANNELS:
        set_parameter("Actuators", f"{channel}_initial_position", result.controls[channel], "trim")
    return result.commands()


def _commands(data: dict, base_dir: Path, airframe_parameters: dict,
              trim_commands: dict[str, float] | None = None) -> dict[str, Profile]:
    """Base commands (constant) plus the profiles of [commands], per command channel, in SI."""
    aircraft = airframe_parameters.get("aircraft", "document")
    base_kind = data.get("base_commands", KEYS["base_commands"].default if trim_commands is None else "trim")
    if base_kind == "trim":
        if trim_commands is None:
            raise ScenarioError('base_commands = "trim": needs initial_condition = "trim"')
        base = {"throttle": 0.0, **trim_commands}
    elif base_kind == "document" and aircraft != "document":
        raise ScenarioError(f'base_commands = "document": the document\'s set-up commands are those of '
                            f'the document aircraft, not of aircraft = {aircraft!r}; use '
                            f'initial_condition = "trim" or base_commands = "zero"')
    elif base_kind == "document":
        ic = InitialCondition(**{f.removeprefix("initial_"): v for f, v in airframe_parameters.items()
                                 if f.startswith("initial_")})
        from ...fmus.environment.atmosphere import isa
        h = -ic.z_D
        base = document_scenario_commands(isa(EARTH_RADIUS * h / (EARTH_RADIUS + h)).density, initial=ic)
        base["throttle"] = 0.0  # the document's engine is the thrust channel
    elif base_kind == "zero":
        base = {c: 0.0 for c in COMMAND_CHANNELS}
        base["thrust"] = 1.0  # the thrust actuator's lower limit
    else:
        raise ScenarioError(f"base_commands = {base_kind!r}: expected 'document', 'zero' or 'trim'")
    commands = {c: Profile(c, COMMAND_UNITS[c], (lambda v: lambda t: v)(base[c])) for c in COMMAND_CHANNELS}
    table = data.get("commands", {})
    if not isinstance(table, dict):
        raise ScenarioError(f"commands = {table!r}: expected tables like [commands.elevator_deg]")
    seen = {}
    for key, spec in table.items():
        channel = split_unit(key)[0]
        if channel not in COMMAND_CHANNELS:
            raise ScenarioError(f"commands.{key}: unknown channel {channel!r}; channels: "
                                f"{', '.join(COMMAND_CHANNELS)}")
        if channel in seen:
            raise ScenarioError(f"commands.{key}: channel {channel!r} already set by commands.{seen[channel]}")
        seen[channel] = key
        profile = build_profile(key, spec, base_dir, base[channel])
        if profile.unit != commands[channel].unit:
            raise ScenarioError(f"commands.{key}: channel {channel!r} takes {commands[channel].unit}-based "
                                f"units (deg/rad for surfaces and nozzles, N/kN for thrust, pct "
                                f"for throttle)")
        commands[channel] = profile
    return commands
