"""Monte Carlo campaigns: one scenario flown many times with drawn seeds and dispersed parameters.

    from f16sim.orchestrator.campaign import run_campaign
    result = run_campaign("monte-carlo-elevator-doublet", runs=20)     # Dask LocalCluster
    result = run_campaign(path, serial=True)                           # in this process, no Dask

The pieces, in the order a run meets them (docs/campaign.md):
- the spec: the scenario's [campaign] and [dispersions.<Component>] tables, validated with the
  rest of the scenario (orchestrator/scenario/campaign_spec.py; a campaign depends on scenarios,
  never the other way round);
- draws: run i's random inputs, a pure function of (campaign seed, i) (`draw_run`);
- worker: `run_one` flies one run in a worker process, with the process's built FMUs and FMI
  instances kept between runs in one WorkerCache (reused with fmi2Reset, closed by a Dask
  WorkerPlugin when the worker stops);
- store: the campaign folder, written as runs complete (`CampaignWriter`) and read back
  (`read_metrics`, `read_signals`), and its percentile-band plots;
- client: `run_campaign` on a Dask LocalCluster, an existing scheduler or the serial path.
"""
from ..scenario.campaign_spec import CampaignSpec, Dispersion
from .client import (SCHEDULER_CONNECT_TIMEOUT, CampaignResult, SchedulerError, connect, local_cluster,
                     run_campaign, summary)
from .draws import SEED_RANGE, draw_run, run_generator
from .store import (EXECUTION_COLUMNS, FORMATS, TEXT_COLUMNS, CampaignWriter, metrics_columns, read_metrics,
                    read_signals, write_band_plots, write_metrics_csv)
from .worker import InstanceCachePlugin, WorkerCache, close_instances, run_one, time_grid, worker_counts

__all__ = ["CampaignSpec", "Dispersion", "SCHEDULER_CONNECT_TIMEOUT", "CampaignResult", "SchedulerError",
           "connect", "local_cluster", "run_campaign", "summary", "SEED_RANGE", "draw_run",
           "run_generator", "EXECUTION_COLUMNS", "FORMATS", "TEXT_COLUMNS", "CampaignWriter",
           "metrics_columns", "read_metrics", "read_signals", "write_band_plots", "write_metrics_csv",
           "InstanceCachePlugin", "WorkerCache", "close_instances", "run_one", "time_grid", "worker_counts"]
