"""The tests' short run, for a test that needs a run folder rather than a flight: the document's
set-up (trimmed level flight, its commands) with an elevator doublet at 0.05 s, 0.2 s long by
default, as a scenario TOML named as the test asks."""
from __future__ import annotations

TINY_DURATION = 0.2  # s: 200 steps at the document's 1 ms


def tiny_toml(name: str = "tiny", duration: float = TINY_DURATION) -> str:
    """The short run's scenario TOML, named `name`, `duration` s long."""
    return f"""
name = "{name}"
duration = {duration!r}
base_commands = "document"
[commands.elevator_deg]
type = "doublet"
start = 0.05
width = 0.05
amplitude = 1.0
"""
