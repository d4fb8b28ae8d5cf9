"""Questions asked of the physics cores directly, without FMI: trim, linearisation, and the
references the statistics tests compare with, which the FMUs do not ship: the IMU's Allan variance
(allan) and the Dryden turbulence spectra and long records (turbulence_spectra)."""
