"""The command line, python -m knuckle_cosim: a bad argument or a parameter the FMU refuses gives
one line on stderr and exit status 2 (which variable, the value given, what is allowed, the FMU's
own message where it gave one), no traceback unless --debug; every subcommand has --help."""

import subprocess
import sys
from pathlib import Path

import pytest

from knuckle_cosim import cli


def one_line_error(capsys, argv):
    status = cli.main(argv)
    out, err = capsys.readouterr()
    assert status == 2, (status, out, err)
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and "fmi2Terminate" not in err
    return lines[0]


CASES = {
    # argv after "run": fragments the one line must contain
    # refused at fmi2ExitInitializationMode today, at fmi2SetReal once the plant declares its ranges
    "K_in=-1": (["--plant", "K_in=-1"], ["KnuckleCylinder.K_in = -1 refused", "allowed:", "FMU: fmi2"]),
    "v_max=10 (refused at initialization)": (["--ctrl", "v_max=10"], [
        "AdaptiveFeedforward.v_max = 10 refused", "allowed:", "m/s", "mm/s",
        "FMU: fmi2ExitInitializationMode", "v_max"]),
    "law=foo": (["--ctrl", "law=foo"], ["AdaptiveFeedforward.law = foo", "not an item of ControlLaw",
                                        "1 fixed", "2 mit", "4 mit_differential", "5 sign_sign_differential"]),
    "kp=abc": (["--ctrl", "kp=abc"], ["AdaptiveFeedforward.kp = abc", "not a number", "allowed:", "1/m"]),
    "ctrl nosuch=1": (["--ctrl", "nosuch=1"], ["AdaptiveFeedforward has no variable 'nosuch'"]),
    "plant nosuch=1": (["--plant", "nosuch=1"], ["KnuckleCylinder has no variable 'nosuch'"]),
    "kp=-1 (refused by fmi2SetReal)": (["--ctrl", "kp=-1"], ["AdaptiveFeedforward.kp = -1 refused", "allowed:",
                                                              "FMU: fmi2SetReal"]),
    "p_s=nan (unit and display unit)": (["--plant", "p_s=nan"], ["KnuckleCylinder.p_s = nan refused", "Pa", "bar",
                                                                  "FMU: fmi2SetReal"]),
    "unknown unit": (["--plant", "p_s=180psi"], ["unknown unit 'psi'", "Pa, bar"]),
    "output": (["--ctrl", "u=0.5"], ["AdaptiveFeedforward.u = 0.5", "cannot be set"]),
    "coupled input": (["--plant", "u=0.5"], ["plant input u", "driven by the master"]),
    "not NAME=VALUE": (["--ctrl", "kp"], ["expected NAME=VALUE"]),
    "argparse": (["--t-end", "abc"], ["--t-end", "abc"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_run_argument_is_one_line_and_exit_2(fmus, capsys, case):
    argv, fragments = CASES[case]
    if case == "argparse":  # argparse's own errors: SystemExit(2), one line too
        with pytest.raises(SystemExit) as e:
            cli.main(["run", *argv])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and all(f in err for f in fragments), err
        return
    line = one_line_error(capsys, ["run", *argv, "--t-end", "1", "--quiet"])
    for f in fragments:
        assert f in line, line


def test_bad_scenarios_law_is_one_line(fmus, capsys):
    line = one_line_error(capsys, ["scenarios", "--laws", "foo", "--t-end", "1", "--no-progress"])
    assert "foo" in line and "mit_differential" in line


def test_real_process_exit_status_and_debug_traceback(fmus):
    cmd = [sys.executable, "-m", "knuckle_cosim", "run", "--plant", "K_in=-1", "--t-end", "1"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.splitlines()) == 1 and p.stderr.count("K_in") == 2, p.stderr  # ours and the FMU's
    p = subprocess.run(cmd + ["--debug"], capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "Traceback" in p.stderr and "UserError" in p.stderr


def test_console_script_and_every_subcommand_help(capsys):
    for sub in ("run", "scenarios", "figures", "validate"):
        with pytest.raises(SystemExit) as e:
            cli.main([sub, "--help"])
        assert e.value.code == 0
        assert f"usage: knuckle_cosim {sub}" in capsys.readouterr().out
    script = Path(sys.executable).parent / "knuckle_cosim"
    p = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "scenarios" in p.stdout and "validate" in p.stdout


def test_good_run_prints_metrics(fmus, capsys):
    assert cli.main(["run", "--ctrl", "law=mit", "--plant", "p_s=180bar", "--t-end", "2", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "law                          mit\n" in out and "rms_e_mm" in out
