"""Questions asked of the physics cores directly, without FMI: trim, linearisation, the IMU's Allan
variance (allan.py: analysis helpers the FMUs do not ship)."""
