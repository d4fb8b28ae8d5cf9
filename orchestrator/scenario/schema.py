"""Scenarios: TOML files that say what to fly. Validated completely before anything runs.
Every key with its unit, default and allowed values: docs/scenarios.md, generated from KEYS,
INITIAL_KEYS, TRIM_KEYS, the profiles' and campaigns' keys and the FMUs' parameters
(python -m f16sim.orchestrator.scenario.reference). A scenario with every table:

    name = "elevator-doublet"
    description = "2 deg elevator doublet from the document's initial state"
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
    model = "Controller"             # a suite FMU (fmus/registry.py), default "Controller", or the
                                     # path of any FMI 2.0 co-simulation .fmu (docs/byo-fmu.md)
    name = "Controller"              # its instance name; default "Controller"
    inputs = { pitch_rate_measured = "Sensors.angular_rate_y_measured" }   # controller input <- output
    outputs = { elevator_cmd = "Actuators.elevator_cmd" }                   # output -> input it drives
                                     # both default to the example Controller's wiring
    [controller.parameters]          # the controller's parameters by name, SI
    pitch_rate_gain = 0.05

    [components.RateFilter]          # optional: an FMU added to the system; named Actuators,
    model = "RateFilter.fmu"         # Environment, Airframe or Sensors: put in that one's place
    inputs = { rate_in = "Sensors.angular_rate_y_measured" }        # its input <- output
    outputs = { rate_out = "Controller.pitch_rate_measured" }       # its output -> input it drives
    [components.RateFilter.parameters]
    tau = 0.02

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
import re
import tomllib
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

from ...fmus.airframe.core import InitialCondition, document_scenario_commands
from ...fmus.common.errors import ModelError
from ...fmus.common.parameters import declarations
from ...fmus.registry import DAVEML_FMUS, FMU_FOLDERS, models_from_parameters
from ..cosim import budget
from ..cosim.budget import record_rows
from ..cosim.master import SCHEMES, Outside, RunResult, StopCondition, commands_read, simulate
from ..cosim.ports import external_fmu, model_label, ports_of
from ..cosim.system import (ACTUATOR_CHANNELS, COMMAND_CHANNELS, COMMAND_UNITS, BindingError, SystemDescription,
                            bound_parameters, f16_system)
from .campaign_spec import CampaignSpec, campaign_spec
from .keys import (COMPONENT_KEYS, CONTROLLER_KEYS, GROUND_ALTITUDE, INITIAL_KEYS, KEYS, NESC_KEYS,  # noqa: F401
                   RECORDING_KEYS, STOP_KEYS,
                   TOP_KEYS, TRIM_KEYS, TURBULENCE_LEVELS)  # reference.py reads them from here
from .profiles import DEG, Profile, build_profile, split_unit
from .values import name as scenario_name
from .values import (ScenarioError, check_keys, number, output_name, parameter_value, parameter_variable,
                     table)

SSP_SUFFIX = ".ssp"
# The bundled scenarios: the repository's scenarios/ folder, installed as package data.
SCENARIO_DIR = Path(str(files("f16sim.scenarios")))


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
    campaign: CampaignSpec | None = None  # [campaign] and [dispersions] (campaign_spec.py)

    def resolved(self) -> dict:
        """What the run record stores: the scenario as read and the parameter values it set."""
        return {"name": self.name, "description": self.description, "duration_s": self.duration,
                "step_s": self.step, "scheme": self.scheme, "parameters": self.parameters,
                "decimation": self.decimation, "source": self.source}

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.step))

    def record_columns(self, record: dict[str, list[str]] | None = None) -> int:
        """The signals a run records, as master.RunPlan lays them out: the commands the system
        reads, then per component the outputs in `record` (default: the scenario's
        recording.signals; none: every Real output)."""
        record = self.signals if record is None else record
        recorded = sum(len(record.get(name, [])) if record else
                       sum(p.causality == "output" and p.type == "Real" for p in ports_of(model).values())
                       for name, model in self.system.components.items())
        return len(commands_read(self.system)) + recorded

    def preflight(self, folder: Path | None = None) -> None:
        """Refuse a run that cannot fit, before anything is built, allocated or written: its
        record in the memory budget (the record block and, when its run folder is written, what
        writing takes: budget.run_memory_need), its run folder (`folder`, None when nothing is
        written) on that file system. A ScenarioError in one line saying what it would need and
        which [recording] decimation would fit (cosim/budget.py)."""
        columns, n_steps = self.record_columns(), self.n_steps
        rows = record_rows(n_steps, self.decimation)
        memory = budget.record_need(columns) if folder is None else budget.run_memory_need(columns)
        limits = [(memory, budget.memory_budget(), None)]
        if folder is not None:
            limits.append((budget.run_files_need(columns), budget.free_disk(folder), folder))
        what = f"{self.name}: recording {rows} samples of {columns} signals ({self.duration:g} s"
        what += f", every {self.decimation} steps)" if self.decimation > 1 else ")"
        for need, available, where in limits:
            if need.of(rows) <= available:
                continue
            fits = [n.decimation_within(n_steps, a) for n, a, _ in limits]
            hint = (f"[recording] decimation = {max(fits)} fits (a sample every {max(fits) * self.step:g} s)"
                    f", or record fewer recording.signals" if None not in fits else
                    "record fewer recording.signals or fly a shorter duration")
            try:
                if where is None:
                    budget.check_memory(what, need.of(rows), hint, available)
                else:
                    budget.check_disk(what, need.of(rows), where, hint, available)
            except budget.TooLarge as exc:
                raise ScenarioError(str(exc)) from None

    def simulate(self, fmu_paths: dict[str, Path] | None, *, parameters: dict[str, dict] | None = None,
                 record: dict[str, list[str]] | None = None, **options) -> RunResult:
        """Fly the scenario with master.simulate: its system, duration, step, scheme, commands,
        decimation and stop conditions; `parameters` and `record` (per component) instead of the
        scenario's own; options: simulate's other keywords (mode, progress, instances)."""
        return simulate(self.system, fmu_paths, duration=self.duration, step=self.step, commands=self.commands,
                        parameters=self.parameters if parameters is None else parameters,
                        record=self.signals if record is None else record, decimation=self.decimation,
                        stop_conditions=self.stop_conditions, stop_on_nan=self.stop_on_nan,
                        scheme=self.scheme, **options)


def scenario_path(which: str | Path) -> Path:
    """The file of a scenario given by its path, or by a bundled scenario's name ("document")."""
    path = Path(which)
    return SCENARIO_DIR / f"{path.name}.toml" if not path.suffix and not path.exists() else path


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file (a path, or a bundled scenario's name)."""
    path = scenario_path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario {str(path)!r}: no such file; bundled: {', '.join(bundled())}")
    if path.suffix.lower() == SSP_SUFFIX:  # an SSP archive flown by itself
        from .ssp_scenario import from_archive

        return from_archive(path.resolve(), {}, path.stem)
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_SCENARIO_BYTES + 1)
        if len(raw) > MAX_SCENARIO_BYTES:
            raise ScenarioError(f"{path.name}: larger than {MAX_SCENARIO_BYTES} bytes: not a scenario")
        text = raw.decode("utf-8")
        _check_nesting(path.name, text)
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path.name}: not valid TOML: {exc}") from None
    except (UnicodeDecodeError, OSError) as exc:
        raise ScenarioError(f"{path.name}: cannot read: {exc}") from None
    try:
        return from_dict(data, path.parent, default_name=path.stem)
    except ScenarioError as exc:  # the file, then the key, the value and what is allowed
        raise ScenarioError(f"{path.name}: {exc}") from None


# Bounds on a scenario file, checked before tomllib reads it. tomllib parses nested arrays and
# inline tables by recursion: a file nested a few hundred levels deep exhausts Python's stack.
# A scenario nests two levels (`mass = { list = [...] }`); a campaign's `list` of 100k values is
# about 1 MB.
MAX_SCENARIO_BYTES = 16 * 1024 * 1024
MAX_NESTING = 32
# What opens or closes a level, and what hides brackets from the count: strings of each kind
# (an unterminated one runs to the end of its line or of the file, as the parser reads it) and
# comments.
_NESTING_TOKENS = re.compile(r'''
      """(?:[^\\]|\\[\s\S])*?(?:"""|\Z)
    | \'\'\'[\s\S]*?(?:\'\'\'|\Z)
    | "(?:[^"\\\n]|\\.)*"?
    | '[^'\n]*'?
    | \#[^\n]*
    | [\[\]{}]
''', re.VERBOSE)


def _check_nesting(name: str, text: str) -> None:
    """Refuse (ScenarioError, naming the line) arrays and inline tables nested deeper than
    MAX_NESTING; one regular-expression pass over the text."""
    depth = 0
    for token in _NESTING_TOKENS.finditer(text):
        bracket = token.group()
        if bracket in ("[", "{"):
            depth += 1
            if depth > MAX_NESTING:
                line = text.count("\n", 0, token.start()) + 1
                raise ScenarioError(f"{name}: line {line}: arrays or inline tables nested deeper than "
                                    f"{MAX_NESTING} levels: not a scenario")
        elif bracket in ("]", "}"):
            depth = max(depth - 1, 0)


def bundled() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def from_dict(data: dict, base_dir: Path = Path("."), default_name: str = "scenario") -> Scenario:
    """Validate a scenario's TOML data (as tomllib reads it), table by table, in the order the
    tables depend on each other: the system (with its controller), then the parameters of its
    FMUs, the trim they give, the commands, what is recorded, when to stop, the campaign.
    base_dir: the folder relative file names (profile tables) are read from."""
    check_keys("", data, TOP_KEYS)
    if "system" in data:  # the system of an SSP archive (ssp_scenario.py)
        from .ssp_scenario import from_archive

        archive = data["system"]
        if not isinstance(archive, str) or not archive.lower().endswith(SSP_SUFFIX):
            raise ScenarioError(f"system = {archive!r}: expected the path of an SSP archive (.ssp)")
        return from_archive((Path(base_dir) / Path(archive).expanduser()).resolve(), data, default_name)
    if "nesc" in data:  # one of NASA's F-16 check cases 11-16 (nesc_scenario.py)
        from .nesc_scenario import from_nesc_case

        return from_nesc_case(data, default_name)
    duration, step, scheme = _timing(data)
    system, controller = _system(data, base_dir, step)
    variables = {name: ports_of(model) for name, model in system.components.items()}
    parameters = _Parameters(system, variables)
    _aircraft(data, parameters)
    trimmed = _initial_condition(data, parameters)
    _turbulence(data, parameters)
    if controller is not None:
        parameters.set_table(controller, data["controller"].get("parameters", {}), "controller.parameters")
    for name, component in data.get("components", {}).items():
        parameters.set_table(name, table(f"components.{name}.parameters", component.get("parameters", {})),
                             f"components.{name}.parameters")
    parameters.set_table("Sensors", table("sensors", data.get("sensors", {})), "sensors")
    _parameter_tables(data, parameters)
    trim_commands = _trim(data.get("trim"), parameters) if trimmed else None
    _check_models(system, parameters)
    commands = _commands(data, base_dir, parameters.values["Airframe"], trim_commands)
    decimation, signals = _recording(data, variables)
    stop_conditions, stop_on_nan = _stop(data, variables)
    campaign = _campaign(data, system, variables, signals)
    _check_aircraft_parameters(parameters.values["Airframe"], campaign)
    return Scenario(
        name=scenario_name("name", data.get("name", default_name)), description=str(data.get("description", "")),
        duration=duration, step=step, scheme=scheme, system=system, parameters=parameters.values,
        commands=commands, decimation=decimation, signals=signals, stop_conditions=stop_conditions,
        stop_on_nan=stop_on_nan, source=data, campaign=campaign)


SUITE_SLOTS = tuple(f16_system().components)  # the suite's components, in its stepping order


def _system(data: dict, base_dir: Path, step: float) -> tuple[SystemDescription, str | None]:
    """The suite's system with the scenario's [components.<Name>] put in (added, or in place of
    the suite's component of that name) and its [controller] plugged in, every connection checked
    (orchestrator/cosim/system.py), in stepping order (system.ordered: the suite's slots first,
    the others in dependency order, an algebraic loop refused); and the controller's name (None
    without a [controller] table)."""
    from ..cosim.system import (CONTROLLER_SLOT, InterfaceError, example_controller_mapping, fit_in_slot, ordered,
                                with_component, with_controller)

    system = f16_system()
    for name, component in table("components", data.get("components", {})).items():
        where = f"components.{name}"
        component = table(where, component)
        check_keys(f"{where}.", component, COMPONENT_KEYS)
        if not isinstance(name, str) or not name.isidentifier() or name == CONTROLLER_SLOT:
            raise ScenarioError(f"{where}: a component's name is a plain name (letters, digits, _), "
                                f"as in its recorded signals <Name>.<variable>, and not {CONTROLLER_SLOT} "
                                f"(the [controller] table's)")
        if "model" not in component:
            raise ScenarioError(f"{where}.model: missing: the suite FMU's name or the path of a .fmu")
        model = _model(f"{where}.model", component["model"], base_dir)
        inputs, outputs = (_mapping(f"{where}.{key}", component.get(key)) for key in ("inputs", "outputs"))
        try:
            if external_fmu(model) is not None:
                system = fit_in_slot(system, name, model, inputs, outputs, step=step)
            else:
                if name not in system.components:
                    inputs, outputs = inputs or {}, outputs or {}
                system = with_component(system, name, model, inputs, outputs)
        except InterfaceError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
    controller_name = None
    if "controller" in data:
        controller = data["controller"]
        if not isinstance(controller, dict):
            raise ScenarioError(f"controller = {controller!r}: expected a table with model, inputs, outputs")
        check_keys("controller.", controller, CONTROLLER_KEYS)
        model = _model("controller.model", controller.get("model", KEYS["controller.model"].default), base_dir)
        controller_name = controller.get("name", KEYS["controller.name"].default)
        if not isinstance(controller_name, str) or not controller_name.isidentifier():
            raise ScenarioError(f"controller.name = {controller_name!r}: expected a plain name (letters, "
                                f"digits, _)")
        if not isinstance(controller.get("parameters", {}), dict):
            raise ScenarioError("controller.parameters: expected a table of parameter values")
        mapping = {key: _mapping(f"controller.{key}", controller.get(key)) for key in ("inputs", "outputs")}
        try:
            if external_fmu(model) is not None:  # the same check as f16sim check-fmu --slot Controller
                system = fit_in_slot(system, CONTROLLER_SLOT, model, mapping["inputs"], mapping["outputs"],
                                     step=step, name=controller_name)
            else:
                for key, default in zip(("inputs", "outputs"), example_controller_mapping()):
                    if mapping[key] is None and model != "Controller":
                        raise ScenarioError(f"controller.{key}: required for model = {model!r} (the default "
                                            f"wiring is the example Controller's): a table variable = "
                                            f"\"Component.variable\"")
                    mapping[key] = default if mapping[key] is None else mapping[key]
                system = with_controller(system, model, mapping["inputs"], mapping["outputs"], name=controller_name)
        except InterfaceError as exc:
            raise ScenarioError(f"controller: {exc}") from None
    try:
        return ordered(system, list(SUITE_SLOTS)), controller_name
    except InterfaceError as exc:
        raise ScenarioError(str(exc)) from None


def _model(where: str, value, base_dir: Path) -> str:
    """A component's model: a suite FMU's name, or the absolute path of a .fmu (given relative to
    the scenario's folder; whether the master can host it: system.fit_in_slot)."""
    if isinstance(value, str) and (value in FMU_FOLDERS or value in DAVEML_FMUS):  # DaveML: fmus/registry.py
        return value
    if isinstance(value, str) and external_fmu(value) is not None:
        return str((Path(base_dir) / Path(value).expanduser()).resolve())
    raise ScenarioError(f"{where} = {value!r}: expected an FMU of the suite: {', '.join([*FMU_FOLDERS, *DAVEML_FMUS])}; "
                        f"or the path of an FMI 2.0 co-simulation .fmu")


def _mapping(where: str, value) -> dict[str, str] | None:
    """A connection table variable = "Component.variable" (None when absent)."""
    if value is None:
        return None
    if not isinstance(value, dict) or not all(isinstance(v, str) for v in value.values()):
        raise ScenarioError(f"{where}: expected a table variable = \"Component.variable\"")
    return value


class _Parameters:
    """The FMU parameter values a scenario sets, per component, each checked as it is set: the
    component's FMU has the parameter, the value has its type, and the system does not bind it."""

    def __init__(self, system: SystemDescription, variables: dict[str, dict]):
        self.system, self.variables = system, variables
        self.values: dict[str, dict] = {name: {} for name in system.components}

    def set(self, component: str, name: str, value, where: str) -> None:
        variable = parameter_variable(where, self.variables, component, name)
        _refuse_bound(self.system, component, name, where)
        self.values[component][name] = parameter_value(where, variable, value)

    def set_table(self, component: str, values: dict, where: str) -> None:
        """A table of `component`'s parameters by name ([sensors], [parameters.Airframe], ...)."""
        for key, value in values.items():
            self.set(component, key, value, f"{where}.{key}")


def _timing(data: dict) -> tuple[float, float, str]:
    """duration, step (s) and the coupling scheme (top-level keys)."""
    duration = number("duration", data.get("duration", KEYS["duration"].default), 0.0, low_open=True)
    step = number("step", data.get("step", KEYS["step"].default), 0.0, 1.0, low_open=True)
    if not math.isclose(round(duration / step) * step, duration, rel_tol=1e-9):
        raise ScenarioError(f"duration = {duration}: expected a whole number of steps of {step} s")
    scheme = data.get("scheme", KEYS["scheme"].default)
    if scheme not in SCHEMES:
        raise ScenarioError(f"scheme = {scheme!r}: expected one of {', '.join(SCHEMES)}")
    return duration, step, scheme


def _aircraft(data: dict, parameters: _Parameters) -> None:
    """aircraft = one of data_sets.DATA_SETS: the Airframe's data set."""
    if "aircraft" in data:
        from ...fmus.airframe.data_sets import DATA_SETS
        if data["aircraft"] not in DATA_SETS:
            raise ScenarioError(f"aircraft = {data['aircraft']!r}: expected one of {', '.join(DATA_SETS)}")
        parameters.set("Airframe", "aircraft", data["aircraft"], "aircraft")


def _initial_condition(data: dict, parameters: _Parameters) -> bool:
    """[initial_condition] in the units users think in, to the Airframe's initial_* parameters (SI);
    True for initial_condition = "trim" (the state then comes from [trim], _trim)."""
    initial = data.get("initial_condition", {})
    trimmed = initial == "trim"
    if trimmed:
        initial = {}
    elif not isinstance(initial, dict):
        raise ScenarioError(f"initial_condition = {initial!r}: expected \"trim\" or a table of "
                            f"{', '.join(sorted(INITIAL_KEYS))}")
    elif "trim" in data:
        raise ScenarioError('trim: a [trim] table needs initial_condition = "trim"')
    check_keys("initial_condition.", initial, set(INITIAL_KEYS))
    for key, value in initial.items():
        name, factor = INITIAL_KEYS[key]
        low = GROUND_ALTITUDE if key == "altitude" else -math.inf
        parameters.set("Airframe", name, number(f"initial_condition.{key}", value, low) * factor,
                       f"initial_condition.{key}")
    return trimmed


def _turbulence(data: dict, parameters: _Parameters) -> None:
    """[turbulence]: the Environment's parameters by name, and its intensity by word (level)."""
    turbulence = dict(table("turbulence", data.get("turbulence", {})))
    if "level" in turbulence:
        level = turbulence.pop("level")
        if not isinstance(level, str) or level not in TURBULENCE_LEVELS:
            raise ScenarioError(f"turbulence.level = {level!r}: expected one of {', '.join(TURBULENCE_LEVELS)}")
        parameters.set("Environment", "turbulence_intensity", TURBULENCE_LEVELS[level], "turbulence.level")
    parameters.set_table("Environment", turbulence, "turbulence")


def _parameter_tables(data: dict, parameters: _Parameters) -> None:
    """[parameters.<Component>]: any FMU parameter by its variable name, SI."""
    overrides = table("parameters", data.get("parameters", {}))
    check_keys("parameters.", overrides, set(parameters.system.components))
    for component, values in overrides.items():
        parameters.set_table(component, table(f"parameters.{component}", values), f"parameters.{component}")
    start_down = overrides.get("Airframe", {}).get("initial_z_D", -GROUND_ALTITUDE)
    if start_down > -GROUND_ALTITUDE:
        raise ScenarioError(f"parameters.Airframe.initial_z_D = {start_down!r}: a start {start_down:g} m "
                            f"below the ground; expected a value in (-inf, {-GROUND_ALTITUDE:g}] (z_D "
                            f"points down: z_D = -altitude)")


def _refuse_bound(system: SystemDescription, component: str, name: str, where: str) -> None:
    """A parameter the system derives from another component's (a binding) is not set or
    dispersed by a scenario: its value would contradict the binding, or repeat it."""
    binding = system.binding_of(component, name)
    if binding is not None:
        raise ScenarioError(f"{where}: {binding.target} is bound to {binding.description}, derived "
                            f"from the {binding.source} parameters (docs/master.md, \"Parameter "
                            f"bindings\"); set or disperse those instead")


def _check_models(system: SystemDescription, parameters: _Parameters) -> None:
    """Every FMU's models built from the values it will receive (the scenario's, the system's,
    the bindings'), as its facade builds them at initialisation: a value the FMU would refuse, or
    two that contradict each other (an initial position outside the position limits), refuses the
    scenario now, before any FMU is built or run."""
    try:
        given = bound_parameters(system, parameters.values)
    except BindingError as exc:
        raise ScenarioError(str(exc)) from None
    for name, model in system.components.items():
        if external_fmu(model) is not None:
            continue  # an FMU not of the suite checks its parameters at its initialisation
        try:
            models_from_parameters(model, given[name])
        except ModelError as exc:
            raise ScenarioError(f"parameters.{name}: {exc}") from None


def _trim(condition_table, parameters: _Parameters) -> dict[str, float]:
    """Trim for the [trim] condition with the scenario's Airframe and Actuators parameters (the
    aircraft, gravity, the actuators' limits and gains: the models the FMUs will build from the
    same values); set the Airframe's initial state and the Actuators' initial positions to it;
    return the commands that hold it (SI)."""
    from ...fmus.actuators.parameters import actuator_channels_from_parameters
    from ...fmus.airframe.parameters import airframe_from_parameters
    from ...fmus.common.errors import ParameterError
    from ..analysis.trim import FlightCondition, TrimError, trim

    if not isinstance(condition_table, dict):
        raise ScenarioError('initial_condition = "trim": expected a [trim] table with airspeed and altitude')
    for slot in ("Airframe", "Actuators"):
        if parameters.system.components[slot] != slot:
            raise ScenarioError(f'initial_condition = "trim": the trim solves the suite\'s {slot} model; '
                                f'{slot} is {model_label(parameters.system.components[slot])} here: give '
                                f'its initial state as its parameters')
    check_keys("trim.", condition_table, set(TRIM_KEYS))
    for key in ("airspeed", "altitude"):
        if key not in condition_table:
            raise ScenarioError(f"trim.{key}: missing (required with initial_condition = \"trim\")")
    condition = {TRIM_KEYS[k][0]: number(f"trim.{k}", v, GROUND_ALTITUDE if k == "altitude" else -math.inf)
                 * TRIM_KEYS[k][1] for k, v in condition_table.items()}
    try:
        airframe = airframe_from_parameters(parameters.values["Airframe"])
        actuators = actuator_channels_from_parameters(parameters.values["Actuators"])
        result = trim(FlightCondition(**condition), airframe.aircraft, airframe.gravity, actuators)
    except (TrimError, ParameterError) as exc:
        raise ScenarioError(f"trim: {exc}") from None
    ic = result.initial_condition()
    for name, value in (("airspeed", ic.airspeed), ("alpha", ic.alpha), ("beta", ic.beta), ("p", ic.p),
                        ("q", ic.q), ("r", ic.r), ("phi", ic.phi), ("theta", ic.theta),
                        ("psi", ic.psi), ("z_D", ic.z_D)):
        parameters.set("Airframe", f"initial_{name}", value, "trim")
    # The actuators start at rest at the trim positions whatever the commands do at t = 0.
    parameters.set("Actuators", "initial_position_from_command", False, "trim")
    for channel in ACTUATOR_CHANNELS:
        parameters.set("Actuators", f"{channel}_initial_position", result.controls[channel], "trim")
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
        own = declarations(InitialCondition)  # the flat state's fields, not initial_latitude, ...
        ic = InitialCondition(**{f.removeprefix("initial_"): v for f, v in airframe_parameters.items()
                                 if f.startswith("initial_") and f.removeprefix("initial_") in own})
        from ...fmus.environment.atmosphere import geopotential_altitude, isa
        base = document_scenario_commands(isa(geopotential_altitude(-ic.z_D)).density, initial=ic)
        base["throttle"] = 0.0  # the document's engine is the thrust channel
    elif base_kind == "zero":
        base = {c: 0.0 for c in COMMAND_CHANNELS}
        base["thrust"] = 1.0  # the thrust actuator's lower limit
    else:
        raise ScenarioError(f"base_commands = {base_kind!r}: expected 'document', 'zero' or 'trim'")
    commands = {c: Profile(c, COMMAND_UNITS[c], (lambda v: lambda t: v)(base[c]), constant=base[c])
                for c in COMMAND_CHANNELS}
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


def _recording(data: dict, variables: dict[str, dict]) -> tuple[int, dict[str, list[str]] | None]:
    """[recording]: the decimation and the signals recorded per component (None: every output)."""
    recording = table("recording", data.get("recording", {}))
    check_keys("recording.", recording, RECORDING_KEYS)
    decimation = recording.get("decimation", KEYS["recording.decimation"].default)
    if isinstance(decimation, bool) or not isinstance(decimation, int) or decimation < 1:
        raise ScenarioError(f"recording.decimation = {decimation!r}: expected an integer >= 1")
    if "signals" not in recording:
        return decimation, None
    if not isinstance(recording["signals"], list):
        raise ScenarioError(f"recording.signals = {recording['signals']!r}: expected a list of "
                            "'Component.variable'")
    signals: dict[str, list[str]] = {}
    for s in recording["signals"]:
        component, name = output_name("recording.signals", s, variables)
        signals.setdefault(component, []).append(name)
    return decimation, signals


def _magnitude_above(limit: float) -> Outside:
    """The test |value| > limit (limit > 0): value > limit or value < -limit, the same for every
    value, NaN included (neither), as the master's block loops check it."""
    return Outside(below=-limit, above=limit)


def _stop(data: dict, variables: dict[str, dict]) -> tuple[list[StopCondition], bool]:
    """[stop]: the stop conditions checked after every step, and whether a NaN output stops the run.
    A default condition watches the suite Airframe's outputs: an Airframe put in its place without
    that output goes without it; a condition the [stop] table asks for needs the output."""
    stop = table("stop", data.get("stop", {}))
    check_keys("stop.", stop, STOP_KEYS)
    conditions = []

    def watch(key: str, signal: str, predicate, reason: str) -> None:
        component, _, name = signal.partition(".")
        port = variables.get(component, {}).get(name)
        if port is not None and port.causality == "output":
            conditions.append(StopCondition(signal, predicate, reason))
        elif key in stop:
            raise ScenarioError(f"stop.{key}: watches {signal}, an output the {component} FMU of this "
                                f"scenario does not have")

    if stop.get("ground", KEYS["stop.ground"].default):
        watch("ground", "Airframe.altitude", Outside(below=0.0),
              "ground crossing (altitude < 0 m; there is no ground model)")
    if "alpha_max_deg" in stop:
        limit = number("stop.alpha_max_deg", stop["alpha_max_deg"], 0.0, 180.0, low_open=True) * DEG
        watch("alpha_max_deg", "Airframe.alpha", _magnitude_above(limit),
              f"|alpha| > {stop['alpha_max_deg']} deg (envelope)")
    for key, signal, text in (("load_factor_max", "Airframe.load_factor", "|load factor|"),
                              ("mach_max", "Airframe.mach", "Mach")):
        limit = number(f"stop.{key}", stop.get(key, KEYS[f"stop.{key}"].default), 0.0, low_open=True)
        source = f"[stop] {key}" if key in stop else f"the default envelope; [stop] {key} raises it"
        watch(key, signal, _magnitude_above(limit), f"{text} > {limit:g} ({source})")
    return conditions, bool(stop.get("nan", KEYS["stop.nan"].default))


def _campaign(data: dict, system: SystemDescription, variables: dict[str, dict],
              signals: dict[str, list[str]] | None) -> CampaignSpec | None:
    """[campaign] and [dispersions.<Component>] (campaign_spec.py); None when neither is given."""
    if "campaign" not in data and "dispersions" not in data:
        return None
    campaign = campaign_spec(table("campaign", data.get("campaign", {})),
                             table("dispersions", data.get("dispersions", {})), variables, signals)
    for d in campaign.dispersions:
        component, _, name = d.key.partition(".")
        _refuse_bound(system, component, name, f"dispersions.{d.key}")
    return campaign


def _check_aircraft_parameters(airframe: dict, campaign) -> None:
    """Refuse Airframe parameters (set or dispersed) that the chosen aircraft does not use: NASA's
    F-16 and the DaveML vehicles take their mass, inertia and aerodynamics from their files, the
    document's has no CG input."""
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
                               "a DaveML vehicle takes its mass, inertia and loads from its files"
                               if aircraft != "document" else
                               "cg_position and aero_model apply to aircraft = 'nasa_f16'"))
