"""What to fly: scenario files read and validated (schema), their keys (keys), the checks of their
values (values), command profiles (profiles), the [campaign] and [dispersions] tables
(campaign_spec), the generated scenario reference (reference). Validating a scenario reads the FMUs'
variables from their facade classes: it loads neither a built FMU nor fmpy."""
