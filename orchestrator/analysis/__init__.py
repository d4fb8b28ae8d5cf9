"""Questions asked of the physics cores directly, without FMI: trim and linearisation."""
