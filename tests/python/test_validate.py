"""fmpy.validate_fmu finds no problem in either FMU, and the declared interfaces are complete."""

import pytest
from fmpy.validation import validate_fmu
from fmpy.model_description import read_model_description

CTRL_OUTPUTS = {"u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"}
PLANT_INPUTS = {"u", "p_s", "F_ext", "M_ext"}
PLANT_OUTPUTS = {"x", "v", "beta", "omega", "p_A", "p_B", "p_A1", "p_B1", "p_P", "p_load", "F_cyl", "u_s",
                 "u_cbv_a", "u_cbv_b", "u_pc", "Q_in"}


@pytest.mark.parametrize("which", ["ctrl", "plant"])
def test_validate_fmu_reports_no_problem(fmus, which):
    problems = validate_fmu(str(fmus[which]))
    assert problems == [], "\n".join(problems)


def _by_causality(path, causality):
    md = read_model_description(str(path))
    return {v.name for v in md.modelVariables if v.causality == causality}, md


def test_controller_interface(ctrl_fmu):
    outputs, md = _by_causality(ctrl_fmu, "output")
    assert CTRL_OUTPUTS <= outputs
    inputs, _ = _by_causality(ctrl_fmu, "input")
    assert {"x", "x_ref_ext", "v_ref_ext"} <= inputs
    law = next(v for v in md.modelVariables if v.name == "law")
    assert law.type == "Enumeration"
    assert [i.name for i in law.declaredType.items] == [
        "fixed", "mit", "sign_sign", "mit_differential", "sign_sign_differential"]
    assert int(law.start) == 4  # mit_differential is the default
    calc, _ = _by_causality(ctrl_fmu, "calculatedParameter")
    assert {"k_ff_pos", "k_ff_neg"} <= calc


def test_plant_interface_has_no_direct_feedthrough(plant_fmu):
    outputs, md = _by_causality(plant_fmu, "output")
    assert PLANT_OUTPUTS <= outputs
    inputs, _ = _by_causality(plant_fmu, "input")
    assert PLANT_INPUTS <= inputs
    for unknown in md.outputs:
        # no dependencies attribute would mean "depends on all knowns": it must be given (empty)
        assert unknown.dependencies is not None, f"{unknown.variable.name}: dependencies not declared"
        deps = {d.name for d in unknown.dependencies}
        # Model Exchange evaluates p_P, u_pc, Q_in at the current p_s and F_cyl at the current
        # F_ext (conservative for co-simulation); the command u feeds through to no output.
        fed = {"p_P": {"p_s"}, "u_pc": {"p_s"}, "Q_in": {"p_s"}, "F_cyl": {"F_ext"}}
        want = fed.get(unknown.variable.name, set())
        assert deps & PLANT_INPUTS == want, f"{unknown.variable.name} depends on inputs {deps & PLANT_INPUTS}"
