"""Questions asked of the physics cores directly, without FMI: trim, linearisation, and the
Dryden turbulence spectra and long records (turbulence_spectra)."""
