"""A campaign's worker flies run after run, campaign after campaign, in memory that does not grow:
nothing a run makes is kept once its record is returned, and a process that instantiates the
FMUs again (the serial path's next campaign, a run after a failed one) loads nothing again.
"""
from __future__ import annotations

import dataclasses
import gc
import sys
import tomllib
import tracemalloc
from pathlib import Path

import pytest
from fmu_harness import built_fmu
from test_campaign import CAMPAIGN

from f16sim.orchestrator import campaign
from f16sim.orchestrator.campaign import worker
from f16sim.orchestrator.campaign.client import _job
from f16sim.orchestrator.cosim.ports import fmu_file
from f16sim.orchestrator.scenario import schema as scenario


MODELS = ("Actuators", "Environment", "Airframe", "Sensors")


def _build_dir() -> Path:
    """The tests' build folder, every FMU of the campaign built there."""
    return Path(built_fmu(MODELS[0])).parent if all(built_fmu(m) for m in MODELS) else None


def _tiny_campaign(duration: float, runs: int) -> dict:
    data = tomllib.loads(CAMPAIGN)
    data["duration"] = duration
    data["campaign"]["runs"] = runs
    return data


def _deep_size(value) -> int:
    """Bytes of `value` and what it holds (sys.getsizeof over dicts, lists, tuples, arrays)."""
    size = sys.getsizeof(value)
    if isinstance(value, dict):
        size += sum(_deep_size(k) + _deep_size(v) for k, v in value.items())
    elif isinstance(value, (list, tuple)):
        size += sum(_deep_size(v) for v in value)
    return size


def test_a_worker_keeps_nothing_per_run_or_per_campaign(tmp_path):
    """Campaign after campaign (each its own seed, so its own job and scenario key) of 10 runs,
    run_one as a worker calls it, the records dropped as the client drops them once written. First
    enough campaigns to fill what a worker keeps by design (its instances; the scenarios of the
    last SCENARIOS_KEPT jobs); then, over 20 more campaigns, 200 runs, the memory traced by
    tracemalloc may grow by 24 kB, what the last run's objects and the allocator's free lists
    hold when the memory is read (6 to 15 kB measured, whatever the number of runs), and 32 bytes
    a run: a twentieth of the smallest thing a run makes that a leak would keep (its record,
    whose dictionaries alone are asserted larger than 640 bytes; a scenario kept per campaign is
    tens of kB: 316 kB over these 200 runs when a worker kept one per campaign)."""
    build_dir = _build_dir()
    data = _tiny_campaign(0.02, 10)  # 20 steps: what is measured is what a run leaves, not its flight
    sc = scenario.from_dict(data)
    digests = {m: fmu_file(m, build_dir).digest for m in sorted(set(sc.system.components.values()))}

    def fly(seed: int) -> int:
        """The campaign of `seed`, its 10 runs; the deep size of its last record."""
        job = _job(sc, dataclasses.replace(sc.campaign, seed=seed), None, build_dir.resolve(), digests)
        for index in range(10):
            record = worker.run_one(job, index)
            assert record["status"] == "completed", record
        return _deep_size(record)

    campaigns = 20
    fly(0)  # the instances: made before tracing, as they last as long as the process
    tracemalloc.start()
    try:
        for seed in range(1, worker.SCENARIOS_KEPT + 2):  # the scenarios kept, traced
            fly(seed)
        gc.collect()
        before = tracemalloc.get_traced_memory()[0]
        record_size = max(fly(seed) for seed in range(101, 101 + campaigns))
        gc.collect()
        grown = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    runs = campaigns * 10
    assert record_size > 640, record_size
    assert grown < 24 * 1024 + 32 * runs, f"{grown} bytes over {runs} runs ({grown / runs:.0f} a run)"


def _mapped_libraries() -> set[str]:
    """The shared libraries mapped into this process, by path."""
    return {line.split(None, 5)[5].strip() for line in Path("/proc/self/maps").read_text().splitlines()
            if len(line.split(None, 5)) == 6 and ".so" in line.rsplit("/", 1)[-1]}


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="reads the process's mappings (Linux)")
def test_serial_campaigns_load_the_fmus_binaries_once_per_process(tmp_path):
    """Three serial campaigns in this process: each instantiates the four FMUs and frees them at
    its end. Every shared library the second and third map (the FMU binaries, their export
    library's Python extension) was already mapped by the first: a library loaded from a new
    folder each time is a new copy, which stays mapped for the process's life."""
    build_dir = _build_dir()
    data = _tiny_campaign(0.02, 2)
    mapped = []
    for k in range(3):
        data["campaign"]["seed"] = 100 + k
        result = campaign.run_campaign(data, serial=True, out=tmp_path / f"c{k}", build_dir=build_dir,
                                       plots=False)
        assert result.totals["completed"] == 2, result.totals
        assert worker.worker_counts()["held"] == 0  # the serial path frees its instances
        mapped.append(_mapped_libraries())
    assert mapped[1] == mapped[0] and mapped[2] == mapped[0], sorted((mapped[1] | mapped[2]) - mapped[0])
