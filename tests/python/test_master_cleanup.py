"""The master's cleanup makes only the calls the state allows (FMI 2.0 §4.2.4): after a failed
initialization, a refused set or a failed step the instance is freed without fmi2Terminate, so the
FMU logs the real error and nothing else; a healthy instance is terminated, then freed."""

import pytest

from knuckle_cosim.cosim import run_closed_loop
from knuckle_cosim.errors import RunError, UserError
from knuckle_cosim.fmu import Slave


def errors(log):
    return [(r.instance, r.message) for r in log if r.status >= 2]  # Discard, Error, Fatal


@pytest.mark.parametrize("case", ["failed initialization", "refused set", "controller step", "plant step"])
def test_only_the_real_error_is_logged(fmus, case):
    ctrl, plant, kw, exc = {}, {}, {}, RunError
    if case == "failed initialization":  # a v_max the valve cannot deliver: a relation between parameters
        ctrl, exc, want = {"v_max": "10"}, UserError, ("controller", "fmi2ExitInitializationMode")
    elif case == "refused set":  # below the declared min
        ctrl, exc, want = {"kp": "-1"}, UserError, ("controller", "fmi2SetReal")
    elif case == "controller step":  # the step at 0.5 s would pass the declared stop time
        kw, want = {"stop_time": 0.5}, ("controller", "fmi2DoStep")
    else:  # a force the plant cannot integrate: non-finite state, fmi2Error from fmi2DoStep
        plant, want = {"F_ext": "1e12"}, ("plant", "fmi2DoStep")
    log = []
    with pytest.raises(exc) as e:
        run_closed_loop(ctrl, plant, t_end=1.0, log=log, ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"], **kw)
    got = errors(log)
    assert len(got) == 1, got
    assert got[0][0] == want[0] and got[0][1].startswith(want[1]), got
    assert got[0][1] in str(e.value)  # the FMU's message is in the one-line error


class Counting(Slave):
    """A Slave that counts fmi2Terminate calls."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.terminations = 0
        terminate = self.fmu.terminate

        def counted():
            self.terminations += 1
            return terminate()

        self.fmu.terminate = counted


def test_terminate_only_from_step_complete(fmus):
    log = []
    ok = Counting(fmus["plant"], log=log)
    ok.initialize(0.0, 1.0)
    ok.close()
    assert ok.terminations == 1 and ok.state == "freed"
    bad = Counting(fmus["ctrl"], log=log)
    with pytest.raises(UserError):
        bad.initialize(0.0, 1.0, {"v_max": "10"})
    bad.close()
    assert bad.terminations == 0 and bad.state == "freed"
    never = Counting(fmus["ctrl"], log=log)  # instantiated only: fmi2Terminate is not allowed there
    never.close()
    assert never.terminations == 0
    assert len(errors(log)) == 1
