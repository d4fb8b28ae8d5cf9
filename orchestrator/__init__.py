"""The host side of the suite: everything outside the FMUs.

    scenario/   what to fly: the TOML schema and its validation (schema), command profiles
                (profiles), the generated scenario reference (reference, docs/scenarios.md)
    cosim/      how it is flown: the system description (system), FMU instances by name
                (fmu_instance), the fixed-step master (master)
    analysis/   questions asked of the physics cores directly: trim, linearize,
                turbulence_spectra (Dryden PSDs and long turbulence records)
    io/         what a run leaves: run folders (results), plots, the SSP export and its hosts
    campaign    Monte Carlo campaigns over scenarios, on Dask
    run         one scenario end to end: build, fly, write the run folder and plots
    cli         the `f16sim` command
    testing, check_fmu   helpers for testing one FMU alone, and `f16sim check-fmu`

Dependencies point one way: cli and run use everything below them; scenario uses cosim to
check a scenario against the system; cosim, analysis and io never import the command line.
"""
