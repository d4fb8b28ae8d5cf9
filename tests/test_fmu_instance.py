"""The host-side FMU wrapper: messages reach the instance that logged them."""
import math

import pytest
from f16sim.orchestrator.cosim.fmu_instance import FmuError
from fmu_harness import FmuInstance, built_fmu


def test_log_messages_are_routed_to_the_instance_that_logged_them():
    """fmpy's native logger proxy keeps one Python logger per process; routing by the
    componentEnvironment pointer must still deliver each message to its own instance."""
    fmu = built_fmu("Actuators")
    with FmuInstance(fmu, instance_name="first") as first, FmuInstance(fmu, instance_name="second") as second:
        first.initialize()
        second.initialize()
        first.set({"rudder_cmd": math.nan})
        with pytest.raises(FmuError, match="first: rudder_cmd = nan"):
            first.step(1e-3)
        second.step(1e-3)
        assert any("rudder_cmd = nan" in m.text for m in first.messages)
        assert second.messages == []
