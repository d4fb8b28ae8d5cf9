"""A campaign's draws: run i's random inputs are a pure function of (campaign seed, i). Each drawn
quantity has its own numpy SeedSequence(campaign seed, spawn_key=(i, crc32(key))), so a run's
values depend on nothing else: not on the worker, the order of completion, the other runs, or the
other dispersions declared (docs/campaign.md, "Seeds").
"""
from __future__ import annotations

import zlib

import numpy as np

from ..scenario.campaign_spec import CampaignSpec

SEED_RANGE = (0, 2**31 - 1)  # the suite's FMUs take seeds in [0, 2147483647]


def run_generator(campaign_seed: int, run_index: int, key: str) -> np.random.Generator:
    """The random stream of quantity `key` ("Component.parameter") in run `run_index`:
    PCG64(SeedSequence(campaign_seed, spawn_key=(run_index, crc32(key))))."""
    sequence = np.random.SeedSequence(campaign_seed, spawn_key=(run_index, zlib.crc32(key.encode())))
    return np.random.Generator(np.random.PCG64(sequence))


def draw_run(spec: CampaignSpec, campaign_seed: int, run_index: int) -> dict[str, object]:
    """Run `run_index`'s drawn values, "Component.parameter" -> value: a pure function of its
    arguments (seeds first, then the dispersions in their declared order)."""
    values: dict[str, object] = {}
    for key in spec.seeds:
        values[key] = int(run_generator(campaign_seed, run_index, key).integers(SEED_RANGE[0],
                                                                                SEED_RANGE[1] + 1))
    for d in spec.dispersions:
        values[d.key] = d.draw(run_generator(campaign_seed, run_index, d.key))
    return values
