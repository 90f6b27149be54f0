"""The closed loop as a system, for tools other than our master.

* ``target/ssp/ClosedLoop.ssp`` (SSP 1.0): written from the two model descriptions with lxml.
  ``SystemStructure.ssd`` (the default variant, nominal parameters) and ``ClosedLoop_lab.ssd``
  (the lab scenario of plant spec §7) hold the same system: the components ``controller``
  (``resources/AdaptiveFeedforward.fmu``) and ``plant`` (``resources/KnuckleCylinder.fmu``), their
  connectors, the connections plant.x -> controller.x and controller.u -> plant.u, the units and
  the default experiment of the FMUs (0-1000 s). Each binds one parameter set at system level
  (names ``controller.NAME`` / ``plant.NAME``): ``resources/nominal.ssv`` or ``resources/lab.ssv``.
  The parameters and their lab values are those of ``scenarios.SCENARIOS`` (typed from the model
  descriptions); the nominal values are the FMUs' start values of the same parameters.

  Connectors: every output of both FMUs, and of the inputs only the two the system connects. The
  plant's unconnected inputs ``p_s``, ``F_ext`` and ``M_ext`` are left out on purpose: fmpy's SSP
  master sets every input connector each step from its connection, 0 when it has none, which
  would run the plant at zero supply pressure instead of its start value of 200 bar.

* ``target/fmu/ClosedLoop.fmu``: the loop as one FMI 2.0 co-simulation FMU, made by the FMU
  Manipulation Toolbox's container builder (``engine.build_container``: sequential, controller
  first, our Gauss-Seidel scheme), with the container runtime that scripts/build_container.sh
  builds from the toolbox's sources (glibc 2.17, win64, darwin64). See ``write_container_fmu``.

"""

from __future__ import annotations

import zipfile
from pathlib import Path

from lxml import etree
from fmpy.model_description import read_model_description

from . import CTRL_FMU, PLANT_FMU, REPO, __version__
from .errors import UserError
from .fmu import Slave, num

SSP_PATH = REPO / "target" / "ssp" / "ClosedLoop.ssp"
LOOP_FMU = REPO / "target" / "fmu" / "ClosedLoop.fmu"

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
# component name -> (FMU, scenario key, inputs the system connects)
COMPONENTS = {"controller": (CTRL_FMU, "ctrl", ("x",)), "plant": (PLANT_FMU, "plant", ("u",))}
# (start component, connector) -> (end component, connector)
CONNECTIONS = [(("plant", "x"), ("controller", "x")), (("controller", "u"), ("plant", "u"))]
# variant name -> (SSD file in the archive, parameter set, scenario of scenarios.SCENARIOS)
VARIANTS = {
    "nominal": ("SystemStructure.ssd", "resources/nominal.ssv", "nominal"),
    "lab": ("ClosedLoop_lab.ssd", "resources/lab.ssv", "lab"),
}


def _q(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


def _el(parent, prefix, tag, **attrib):
    return etree.SubElement(parent, _q(prefix, tag), {k: str(v) for k, v in attrib.items()})


def _unit(md, var):
    return var.unit or (var.declaredType.unit if var.declaredType is not None else None)


def _type_element(parent, md, var):
    """The connector's type (ssc:Real with its unit, ssc:Integer, ...)."""
    t = var.type
    if t == "Real":
        u = _unit(md, var)
        return _el(parent, "ssc", "Real", **({"unit": u} if u else {}))
    if t == "Enumeration":
        return _el(parent, "ssc", "Enumeration", name=var.declaredType.name)
    return _el(parent, "ssc", t)


def _units_element(parent, prefix, names, mds):
    """ssc:Unit elements with their SI base units, from the model descriptions' UnitDefinitions."""
    units = {}
    for md in mds:
        for u in md.unitDefinitions:
            units.setdefault(u.name, u)
    if not names:
        return None
    el = _el(parent, prefix, "Units")
    for name in sorted(names):
        u = units.get(name)
        if u is None:
            raise UserError(f"unit {name!r} is used but not defined in the model descriptions")
        ue = _el(el, "ssc", "Unit", name=name)
        b = u.baseUnit
        attrs = {k: getattr(b, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad") if getattr(b, k)}
        if b.factor != 1.0:
            attrs["factor"] = num(b.factor)
        if b.offset != 0.0:
            attrs["offset"] = num(b.offset)
        _el(ue, "ssc", "BaseUnit", **attrs)
    return el


def connectors(md, connected_inputs):
    """The variables a component exposes as connectors: its outputs and the connected inputs."""
    return [v for v in md.modelVariables
            if v.causality == "output" or (v.causality == "input" and v.name in connected_inputs)]


def _to_si(md, var, value):
    """A parsed value (``Slave.parse``) in the variable's own unit: (value, display unit) -> SI."""
    if isinstance(value, tuple):
        value, du_name = value
        for u in md.unitDefinitions:
            for d in u.displayUnits:
                if u.name == _unit(md, var) and d.name == du_name:
                    return (value - d.offset) / d.factor
        raise UserError(f"{var.name}: unknown display unit {du_name!r}")
    return value


def parameter_values(scenario):
    """{component: {name: (fmpy variable, typed value)}} of ``scenario``, for every parameter that
    any scenario sets: the scenario's value, typed by the FMU's model description (Slave.parse), or
    the FMU's start value where the scenario leaves it."""
    from .scenarios import SCENARIOS

    if scenario not in SCENARIOS:
        raise UserError(f"scenario {scenario!r}: allowed: {', '.join(SCENARIOS)}")
    out = {}
    for comp, (fmu, key, _) in COMPONENTS.items():
        names = sorted({n for sc in SCENARIOS.values() for n in sc[key]})
        given = SCENARIOS[scenario][key]
        slave = Slave(fmu, instance_name=f"ssp_{comp}")
        try:
            vals = {}
            for n in names:
                var = slave.var(n)
                text = given[n] if n in given else var.start
                vals[n] = (var, _to_si(slave.md, var, slave.parse(n, text)))
            out[comp] = vals
        finally:
            slave.close()
    return out


def ssv_tree(scenario, mds):
    """The ParameterSet of ``scenario`` (ssv 1.0) as an lxml element."""
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={k: NS[k] for k in ("ssv", "ssc")},
                         version="1.0", name=scenario)
    params = _el(root, "ssv", "Parameters")
    used_units = set()
    for comp, vals in parameter_values(scenario).items():
        for n, (var, value) in vals.items():
            p = _el(params, "ssv", "Parameter", name=f"{comp}.{n}")
            if var.type == "Real":
                u = _unit(mds[comp], var)
                attrs = {"value": repr(float(value))}
                if u:
                    attrs["unit"] = u
                    used_units.add(u)
                _el(p, "ssv", "Real", **attrs)
            elif var.type == "Boolean":
                _el(p, "ssv", "Boolean", value="true" if value else "false")
            elif var.type == "Enumeration":
                item = next(i.name for i in var.declaredType.items if int(i.value) == int(value))
                _el(p, "ssv", "Enumeration", value=item)
            elif var.type == "Integer":
                _el(p, "ssv", "Integer", value=int(value))
            else:
                _el(p, "ssv", "String", value=value)
    _units_element(root, "ssv", used_units, mds.values())
    return root


def ssd_tree(variant, mds, connections=CONNECTIONS):
    """The SystemStructureDescription of ``variant`` as an lxml element."""
    _, ssv, scenario = VARIANTS[variant]
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=dict(NS), version="1.0",
                         name=f"ClosedLoop_{variant}",
                         generationTool=f"knuckle_cosim {__version__} (python -m knuckle_cosim system)")
    system = _el(root, "ssd", "System", name="ClosedLoop",
                 description=f"AdaptiveFeedforward controller and KnuckleCylinder plant in a closed loop, "
                             f"{scenario} parameters ({ssv})")
    pb = _el(system, "ssd", "ParameterBindings")  # TElement: Connectors, geometry, ParameterBindings
    _el(pb, "ssd", "ParameterBinding", type="application/x-ssp-parameter-set", source=ssv)
    elements = _el(system, "ssd", "Elements")
    used_units = set()
    for comp, (fmu, _, connected) in COMPONENTS.items():
        md = mds[comp]
        c = _el(elements, "ssd", "Component", name=comp, type="application/x-fmu-sharedlibrary",
                source=f"resources/{Path(fmu).name}", description=md.description or md.modelName)
        cs = _el(c, "ssd", "Connectors")
        for v in connectors(md, connected):
            kind = v.causality
            cn = _el(cs, "ssd", "Connector", name=v.name, kind=kind,
                     **({"description": v.description} if v.description else {}))
            _type_element(cn, md, v)
            if v.type == "Real" and _unit(md, v):
                used_units.add(_unit(md, v))
    conns = _el(system, "ssd", "Connections")
    for (a, ac), (b, bc) in connections:
        _el(conns, "ssd", "Connection", startElement=a, startConnector=ac, endElement=b, endConnector=bc)
    _units_element(root, "ssd", used_units, mds.values())
    de = mds["controller"].defaultExperiment
    if de is not None:
        attrs = {k: num(float(getattr(de, k))) for k in ("startTime", "stopTime") if getattr(de, k) is not None}
        _el(root, "ssd", "DefaultExperiment", **attrs)
    return root


def _xml(tree):
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def write_ssp(path=SSP_PATH, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU, connections=CONNECTIONS):
    """Write the SSP archive: both SSD variants, both parameter sets, both FMUs under resources/.
    ``connections`` exists for the tests (a deliberately miswired system)."""
    fmus = {"controller": Path(ctrl_fmu), "plant": Path(plant_fmu)}
    for f in fmus.values():
        if not f.is_file():
            raise UserError(f"FMU not found: {f} (build it with: bash scripts/build_fmus.sh)")
    mds = {c: read_model_description(str(f)) for c, f in fmus.items()}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".ssp.tmp")
    def put(z, name, data):  # fixed time stamps: the same FMUs give the same archive
        z.writestr(zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0)), data, zipfile.ZIP_DEFLATED)

    with zipfile.ZipFile(tmp, "w") as z:
        for variant, (ssd_name, ssv_name, scenario) in VARIANTS.items():
            put(z, ssd_name, _xml(ssd_tree(variant, mds, connections)))
            put(z, ssv_name, _xml(ssv_tree(scenario, mds)))
        for comp, f in fmus.items():
            put(z, f"resources/{COMPONENTS[comp][0].name}", f.read_bytes())
    tmp.replace(path)
    return path


def schema_errors(xml_bytes, xsd_name):
    """Errors of an SSP document against fmpy's copy of the SSP 1.0 XSD ``xsd_name`` ([] if valid)."""
    import fmpy.ssp

    schema = etree.XMLSchema(file=str(Path(fmpy.ssp.__file__).parent / "schema" / xsd_name))
    doc = etree.fromstring(xml_bytes)
    if schema.validate(doc):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]


def validate_ssp(path=SSP_PATH):
    """{member: [errors]} for every .ssd and .ssv member of the archive, against the SSP 1.0 XSDs."""
    xsd = {".ssd": "SystemStructureDescription.xsd", ".ssv": "SystemStructureParameterValues.xsd"}
    out = {}
    with zipfile.ZipFile(path) as z:
        for name in z.namelist():
            suffix = Path(name).suffix
            if suffix in xsd:
                out[name] = schema_errors(z.read(name), xsd[suffix])
    return out


# The container's outputs: (component, variable), exposed as ``component.variable``. Every
# parameter of both FMUs is a parameter of the container too (the builder's auto_parameter rule),
# and the plant's inputs the loop leaves free are container inputs.
LOOP_OUTPUTS = [("controller", n) for n in ("u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg")] + [
    ("plant", n) for n in ("x", "v", "p_A", "p_B", "u_s", "Q_in", "F_cyl")]
LOOP_STEP = 1e-3  # the container's fixed internal step = our master's communication step
LOOP_OUTPUT_STEP = 0.1  # the default experiment's communication step (a multiple of LOOP_STEP)
# the container runtime built from the toolbox's sources by scripts/build_container.sh
RUNTIME_DIR = REPO / "target" / "container"
RUNTIME = {"linux64": "so", "win64": "dll", "darwin64": "dylib"}


def write_container_fmu(path=LOOP_FMU, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU, runtime_dir=RUNTIME_DIR):
    """ClosedLoop.fmu, made by the FMU Manipulation Toolbox's container builder from the two FMUs
    (``engine.build_container``: FMI 2.0, sequential, controller first, 1 ms internal step,
    repacked so that the same FMUs give the same bytes), with the container runtime of
    ``runtime_dir`` (scripts/build_container.sh: glibc 2.17 floor, win64, universal darwin64) in the
    place of the prebuilt ones of the toolbox's wheel (whose linux64 one needs GLIBC_2.34).

    The sequential container steps the controller with the plant's x of the last point, then the
    plant with the controller's fresh u: our master's Gauss-Seidel scheme (the default), call for
    call. A platform is packed where both nested FMUs and the runtime build have it.
    """
    from .engine import build_container

    lib = Path(runtime_dir) / "linux64" / "container.so"
    if not lib.is_file():
        raise UserError(f"container runtime not found: {lib} (build it with: bash scripts/build_container.sh)")
    outputs = {c: tuple(n for cc, n in LOOP_OUTPUTS if cc == c) for c in COMPONENTS}
    return build_container(path, ctrl_fmu, plant_fmu, identifier="ClosedLoop", outputs=outputs, step=LOOP_STEP,
                           output_step=LOOP_OUTPUT_STEP, runtime_dir=runtime_dir)


def add_arguments(ap):
    ap.add_argument("--ssp", type=Path, default=SSP_PATH, help=f"SSP archive to write (default {SSP_PATH.relative_to(REPO)})")
    ap.add_argument("--fmu", type=Path, default=LOOP_FMU, help=f"container FMU to write (default {LOOP_FMU.relative_to(REPO)})")
    ap.add_argument("--no-fmu", action="store_true", help="write only the SSP, not the container FMU")


def run(a):
    p = write_ssp(a.ssp)
    bad = {k: v for k, v in validate_ssp(p).items() if v}
    if bad:
        raise UserError(f"{p}: not valid against the SSP 1.0 XSDs: " + "; ".join(f"{k}: {v[0]}" for k, v in bad.items()))
    print(f"wrote {p} (valid against the SSP 1.0 XSDs)")
    if not a.no_fmu:
        print(f"wrote {write_container_fmu(a.fmu)}")
    return 0
