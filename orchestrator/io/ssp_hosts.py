"""Fly an exported SSP archive with a third-party master: libcosim (libcosimpy) or fmpy's SSP master.

    python -m f16sim.orchestrator.io.ssp_hosts {libcosim,fmpy} ARCHIVE.ssp STEPS OUT.npz [--no-record]

Writes OUT.npz: `time` (the end of each step, s), one array per "Component.variable" Real output,
and `wall_time` (s, the stepping loop only). --no-record (libcosim only; fmpy's master always
records every connector) reads the outputs once at the end, for timing the stepping alone. Used by tests/test_ssp.py and benchmarks/bench_ssp.py,
in a child process that exits normally (the tests check its exit status).

What each tool does (docs/interop.md):
- libcosim: fixed-step algorithm, every FMU stepped over [t, t + h] with the inputs transferred at
  t (Jacobi); before exitInitializationMode it transfers the outputs' values in initialisation
  mode (their declared start values) to the connected inputs.
- fmpy.ssp.simulate_ssp: steps every FMU, then applies every connection (Jacobi). It applies no
  ParameterBinding itself (the caller passes one parameter set, "Component.variable" names) and
  starts every connector at 0.0, so at the first step every connected input would be 0.0 (the
  airframe then refuses the step: speed of sound 0). The correction applied here, and only this:
  after the FMUs are initialised, each connector takes the value of the output it is connected
  to, as any master does before its first step.
"""
from __future__ import annotations

import shutil
import sys
import tempfile
import time
import zipfile

import numpy as np


def _real_outputs_by_component(archive: str) -> dict[str, list[tuple[str, int]]]:
    from fmpy import read_model_description
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(archive)
    out = {}
    with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(archive) as z:
        for component in ssd.system.elements:
            path = z.extract(component.source, tmp)
            md = read_model_description(path)
            out[component.name] = [(v.name, v.valueReference) for v in md.modelVariables
                                   if v.causality == "output" and v.type == "Real"]
    return out


def fly_libcosim(archive: str, steps: int, step_size: float, record: bool = True) -> dict[str, np.ndarray]:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    outputs = _real_outputs_by_component(archive)
    folder = tempfile.mkdtemp(prefix="f16sim_libcosim_")
    zipfile.ZipFile(archive).extractall(folder)  # libcosim reads an SSP folder
    execution = CosimExecution.from_ssp_file(folder, step_size=int(round(step_size * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    slots = [(execution.slave_index_from_instance_name(c), [r for _, r in names])
             for c, names in outputs.items()]
    rows = np.empty((steps, sum(len(r) for _, r in slots)))
    start = time.perf_counter()
    if record:
        for k in range(steps):
            if not execution.step():
                raise RuntimeError(f"libcosim refused step {k}")
            rows[k] = [v for index, refs in slots for v in observer.last_real_values(index, refs)]
    else:
        if not execution.step(steps):
            raise RuntimeError(f"libcosim refused to run {steps} steps")
        rows = rows[-1:]
        rows[0] = [v for index, refs in slots for v in observer.last_real_values(index, refs)]
    wall = time.perf_counter() - start
    shutil.rmtree(folder, ignore_errors=True)
    names = [f"{c}.{n}" for c, vs in outputs.items() for n, _ in vs]
    result = {n: rows[:, j] for j, n in enumerate(names)}
    result["time"] = step_size * np.arange(steps + 1 - len(rows), steps + 1)
    result["wall_time"] = np.array(wall)
    return result


def _initial_connector_values() -> None:
    """Patch fmpy's SSP master: after each FMU is instantiated and initialised, read its output
    connectors and pass the values along the system's connections (see the module docstring)."""
    from fmpy.ssp import simulation
    from fmpy.ssp.ssd import get_connections

    original = simulation.instantiate_fmu

    def instantiate_then_publish(component, *args, **kwargs):
        original(component, *args, **kwargs)
        for connector in component.connectors:
            if connector.kind == "output":
                connector.value = simulation.get_value(component, connector.name)
        for start, end in get_connections(component.parent):
            if start.parent is component:
                end.value = start.value

    simulation.instantiate_fmu = instantiate_then_publish


def bound_parameter_set(archive: str):
    """The archive's ParameterBindings as the one parameter set fmpy's master takes."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    combined = ParameterSet(name="bindings")
    for component in read_ssd(archive).system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    q = Parameter(name=f"{component.name}.{p.name}")
                    q.type, q.value, q.unit = p.type, p.value, getattr(p, "unit", None)
                    if p.type == "Boolean":
                        # fmpy 0.3.32's set_value sets a Boolean as `value != 0.0` ("TODO: convert
                        # literals"): the .ssv's "false" would become true. Hand it a number.
                        q.value = 1.0 if str(p.value).strip().lower() in ("true", "1") else 0.0
                    combined.parameters.append(q)
    return combined


def fly_fmpy(archive: str, steps: int, step_size: float, record: bool = True) -> dict[str, np.ndarray]:
    from fmpy.ssp.simulation import simulate_ssp

    _initial_connector_values()
    outputs = _real_outputs_by_component(archive)
    parameters = bound_parameter_set(archive)
    start = time.perf_counter()
    # fmpy's loop runs while time < stop_time with time += step: stop half a step early so that
    # exactly `steps` steps run whatever the rounding of the sum.
    rows = simulate_ssp(archive, stop_time=(steps - 0.5) * step_size, step_size=step_size,
                        parameter_set=parameters)
    wall = time.perf_counter() - start  # includes instantiation (fmpy offers no separate loop)
    if len(rows) != steps:
        raise RuntimeError(f"fmpy ran {len(rows)} steps, not {steps}")
    result = {f"{c}.{n}": np.asarray(rows[f"{c}.{n}"], dtype=float)
              for c, vs in outputs.items() for n, _ in vs if f"{c}.{n}" in rows.dtype.names}
    result["time"] = np.asarray(rows["time"]) + step_size  # fmpy labels a row with the step's start
    result["wall_time"] = np.array(wall)
    return result


def main(argv: list[str]) -> None:
    record = "--no-record" not in argv
    tool, archive, steps, out = [a for a in argv if a != "--no-record"]
    fly = {"libcosim": fly_libcosim, "fmpy": fly_fmpy}[tool]
    from fmpy.ssp.ssd import read_ssd  # noqa: F401  (fails early if fmpy is missing)
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(archive) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    step = float(root.find(".//{https://opensimulationplatform.com/SSP/1.0}FixedStepAlgorithm")
                 .get("baseStepSize"))
    np.savez(out, **fly(archive, int(steps), step, record))


if __name__ == "__main__":
    main(sys.argv[1:])
