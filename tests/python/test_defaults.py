"""A user's first run: fmpy's simulate_fmu with no arguments but the file, on both FMUs.

fmpy takes the stop time (1000 s) from the DefaultExperiment and picks its own output interval
(longer than the suggested 1 ms step); both FMUs must accept it and end in fmi2OK.
"""

import fmpy
import numpy as np
import pytest


@pytest.mark.parametrize("which", ["ctrl", "plant"])
def test_simulate_fmu_with_defaults(fmus, which):
    messages = []

    def logger(component, instance_name, status, category, message):
        messages.append((status, message.decode(errors="replace")))

    res = fmpy.simulate_fmu(str(fmus[which]), logger=logger)
    assert res["time"][0] == 0.0
    assert res["time"][-1] == pytest.approx(1000.0)
    problems = [m for m in messages if m[0] > 0]
    assert problems == [], problems
    for name in res.dtype.names:
        assert np.all(np.isfinite(res[name])), name
    if which == "plant":
        # u = 0 by default: the counterbalance valves hold the boom at x0 = 0.52 m.
        assert np.max(np.abs(res["x"] - 0.52)) < 1e-6
    else:
        # The controller's reference moves between x_hi and x_lo.
        assert res["x_ref"].min() < 0.1 and res["x_ref"].max() == pytest.approx(0.52)
