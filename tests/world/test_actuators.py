"""omrctl.world.actuators: the supply limit, the actuator hook of the closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.world.actuators import Actuator, SupplyLimit


def test_the_supply_clips_each_wheel_to_plus_minus_volts() -> None:
    limit: Actuator = SupplyLimit(6)
    u = np.array([-9.0, 3.0, 6.5])
    out = limit(0.0, u)
    np.testing.assert_array_equal(out, [-6.0, 3.0, 6.0])
    np.testing.assert_array_equal(u, [-9.0, 3.0, 6.5])  # the command is not changed in place
    batch = np.array([[7.0, -7.0, 0.0], [1.0, -1.0, 5.999]])
    np.testing.assert_array_equal(limit(1.0, batch), [[6.0, -6.0, 0.0], [1.0, -1.0, 5.999]])
    assert limit.volts == 6.0 and isinstance(limit.volts, float) and repr(limit) == "SupplyLimit(6)"


@pytest.mark.parametrize("volts", [0.0, -1.0, float("nan")])
def test_a_supply_of_no_volts_is_refused(volts: float) -> None:
    with pytest.raises(ValueError, match="SupplyLimit: volts must be > 0"):
        SupplyLimit(volts)
