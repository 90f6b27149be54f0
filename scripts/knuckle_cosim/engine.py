"""Study points at engine speed: the closed loop run inside the FMU Manipulation Toolbox's container.

The container (PyPI ``fmu-manipulation-toolbox``, its ``FMUContainer`` builder and its C runtime)
holds both FMUs and couples them itself, at a fixed internal step of 1 ms:

* **Sequential** (``-sequential``): the components step one after the other in the order of the
  configuration, each with the outputs the ones before it have just produced. The controller is
  listed first: ctrl.x = plant.x(t); ctrl.doStep(t, h); plant.u = ctrl.u; plant.doStep(t, h). That
  is our master's Gauss-Seidel scheme (``cosim.run_closed_loop``), call for call.
* **Parameters** are exposed by the builder's ``auto_parameter`` rule as ``controller.NAME`` and
  ``plant.NAME`` (the controller's Enumeration ``law`` as an Integer, which is how FMI 2.0 sets an
  enumeration); the inputs the loop leaves free (the plant's ``p_s``, ``F_ext``, ``M_ext``, the
  controller's ``x_ref_ext``, ``v_ref_ext``) are container inputs of the same names. A point's
  values are parsed against the component's own model description (units, enumeration items, as
  on the ``run`` command line), turned into SI and set on the container before its
  initialization. The plant is initialized first (``_plant_initialized_first``).
* **Two modes** (``Engine.run``):
  * ``window`` (a study point): up to the last max(20 %, 2.2 path periods) of the run fmpy
    steps the container 0.1 s at a time and reads the states z+/z- (also at the instants T - jP
    the convergence time samples); over that span it steps and reads every 1 ms through the raw
    fmi2DoStep/fmi2GetReal. The metrics of the window, the verdict and t_conv come from exactly
    the samples our master gives; the 2 % band times of z, where the states leave the band before
    the span, from the 0.1 s samples (at most 0.1 s later than the master's).
  * ``datalog``: fmpy steps the container 10 s at a time; the container's datalog writes the
    recorded outputs after every internal step with every digit (``%.17g``) to a CSV file of the
    point, read back with numpy: the whole 1 ms record, bit for bit (the datalog configuration
    ``resources/datalog.txt`` is the builder's, cut down to the recorded outputs).

``engine_for`` is what a sweep worker calls: the container is built once per pair of FMUs (by
content) and machine, extracted once per process; each point gets its own instance.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import math
import os
import shutil
import tempfile
import time as _time
from pathlib import Path

import numpy as np

from .cosim import COUPLED, Result
from .errors import RunError, UserError

ENGINE = "fmu-manipulation-toolbox container (sequential, 1 ms)"
STEP = 1e-3  # the container's internal step = our master's communication step
CHUNK = 10.0  # s, fmpy's communication step over the container (datalog mode)
COARSE = 0.1  # s, the container's communication step before the recorded span (window mode)
COMPONENTS = ("controller", "plant")  # the order is the sequential order: controller first
LINKS = [("plant", "x", "controller", "x"), ("controller", "u", "plant", "u")]
# the outputs the container exposes; RECORD: the ones a study point's datalog writes every 1 ms
OUTPUTS = {"controller": ("u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"),
           "plant": ("x", "v", "p_A", "p_B", "u_s", "Q_in", "F_cyl")}
RECORD = {"controller": ("v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"), "plant": ()}


def _quiet():
    """The toolbox logs every rule it applies (INFO) and every output left unconnected (WARNING);
    keep its errors only."""
    logging.getLogger("fmu_manipulation_toolbox").setLevel(logging.ERROR)


def free_inputs(md, comp):
    """The inputs of component ``comp`` that the loop does not connect (the plant's p_s, F_ext,
    M_ext; the controller's external reference x_ref_ext, v_ref_ext)."""
    linked = {bp for _, _, b, bp in LINKS if b == comp}
    return [v.name for v in md.modelVariables if v.causality == "input" and v.name not in linked]


def build_container(path, ctrl_fmu, plant_fmu, identifier="ClosedLoop", outputs=OUTPUTS, datalog=False,
                    step=STEP, output_step=None, runtime_dir=None):
    """Write the container FMU of the closed loop to ``path`` with the toolbox's builder (FMI 2.0,
    sequential, controller first, ``step`` internal step); returns ``path``.

    The builder's archive is repacked: fixed time stamps and order, no ``generationDateAndTime``,
    a GUID derived from the two nested ones (the runtime does not check it), so that the same FMUs
    give the same bytes; the builder's names of the two links' local variables (``plant.x``,
    ``controller.u``, the same as the outputs) get the prefix ``link.``; the default experiment's
    step is ``output_step`` if given; the plant is initialized first (``_plant_initialized_first``).
    With ``runtime_dir`` (scripts/build_container.sh), its
    runtime replaces the builder's prebuilt one, and a platform it has no build for is left out.
    """
    import re
    import uuid
    import zipfile

    from fmpy.model_description import read_model_description
    from fmu_manipulation_toolbox.container import FMUContainer

    _quiet()
    path = Path(path).resolve()
    files = {"controller": Path(ctrl_fmu), "plant": Path(plant_fmu)}
    for f in files.values():
        if not f.is_file():
            raise UserError(f"FMU not found: {f} (build it with: bash scripts/build_fmus.sh)")
    mds = {c: read_model_description(str(f)) for c, f in files.items()}
    with tempfile.TemporaryDirectory(prefix="engine_build_") as tmp:
        tmp = Path(tmp)
        for c, f in files.items():  # the file name gives the component's name: controller.NAME
            shutil.copyfile(f, tmp / f"{c}.fmu")
        box = FMUContainer(identifier, tmp, fmi_version=2)
        for c in COMPONENTS:
            box.get_fmu(f"{c}.fmu")
        for a, ap, b, bp in LINKS:
            box.add_link(f"{a}.fmu", ap, f"{b}.fmu", bp)
        for c in COMPONENTS:
            for n in outputs.get(c, ()):
                box.add_output(f"{c}.fmu", n, f"{c}.{n}")
        for c in COMPONENTS:
            for n in free_inputs(mds[c], c):
                box.add_input(f"{c}.{n}", f"{c}.fmu", n)
        box.add_implicit_rule(auto_input=False, auto_output=False, auto_link=False, auto_parameter=True)
        box.make_fmu(f"{identifier}.fmu", step_size=step, sequential=True, datalog=datalog)
        guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, mds["controller"].guid + mds["plant"].guid)) + "}"
        links = {f"{a}.{ap}" for a, ap, _, _ in LINKS}
        path.parent.mkdir(parents=True, exist_ok=True)
        part = path.with_name(path.name + ".part")
        with zipfile.ZipFile(tmp / f"{identifier}.fmu") as src, zipfile.ZipFile(part, "w") as dst:
            for info in sorted(src.infolist(), key=lambda i: i.filename):
                n = info.filename
                if info.is_dir():
                    continue
                data = src.read(n)
                if n == "modelDescription.xml":
                    text = data.decode("utf-8")
                    text = re.sub(r'\s+generationDateAndTime="[^"]*"', "", text, count=1)
                    text = re.sub(r'\bguid="[^"]*"', f'guid="{guid}"', text, count=1)
                    text = re.sub(r'name="([^"]+)"( valueReference="\d+" causality="local")',
                                  lambda m: (f'name="link.{m[1]}"' if m[1] in links else m[0][:-len(m[2])]) + m[2],
                                  text)
                    if output_step is not None:
                        text = re.sub(r'(<DefaultExperiment\b[^>]*\bstepSize=")[^"]*"', rf'\g<1>{output_step}"',
                                      text, count=1)
                    data = text.encode("utf-8")
                elif n == "resources/container.txt":
                    data = _plant_initialized_first(data.decode("utf-8")).encode("utf-8")
                elif runtime_dir is not None and n.startswith("binaries/") and n.count("/") == 2:
                    ours = Path(runtime_dir) / n.split("/")[1] / ("container" + Path(n).suffix)
                    if not ours.is_file():
                        continue
                    data = ours.read_bytes()
                dst.writestr(zipfile.ZipInfo(n, date_time=(1980, 1, 1, 0, 0, 0)), data, zipfile.ZIP_DEFLATED)
        part.replace(path)
    return path


def _plant_initialized_first(txt):
    """container.txt with the initialization order "1 0": the builder cuts the loop before the
    first FMU of the configuration (the controller, which must step first), so the controller would
    be initialized with x = 0 instead of the plant's initial x. Initialized after the plant, it gets
    the plant's x through the link, as our master gives it; the step order stays the
    configuration's (controller, plant)."""
    lines = txt.split("\n")
    i = lines.index("# Initialization order of the embedded FMU's")
    if lines[i + 1].split() != ["0", "1"]:
        raise RunError(f"container.txt: initialization order {lines[i + 1]!r}, expected '0 1'")
    lines[i + 1] = "1 0"
    return "\n".join(lines)


class _Described:
    """A component's model description, with Slave's parsing (units, items), no instance."""

    from .fmu import Slave as _S

    parse = _S.parse
    var = _S.var

    def __init__(self, path):
        from fmpy.model_description import read_model_description

        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.name = self.md.modelName


def _si(desc, name, text):
    from .system import _to_si

    return _to_si(desc.md, desc.var(name), desc.parse(name, text))


def _datalog_config(text, csv_path, keep):
    """The builder's datalog.txt with another file name and only the variables named in ``keep``
    (the sections: a comment, a count, then one ``VR NAME`` line per variable)."""
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines) and lines[i].startswith("#"):
        out.append(lines[i])
        i += 1
    out.append(str(csv_path))  # the file name line
    i += 1
    kept = []
    while i < len(lines):
        if lines[i].startswith("#"):
            out.append(lines[i])
            i += 1
            continue
        n = int(lines[i])
        entries = [ln for ln in lines[i + 1:i + 1 + n] if ln.split(" ", 1)[1] in keep]
        kept += [ln.split(" ", 1)[1] for ln in entries]
        out += [str(len(entries))] + entries
        i += 1 + n
    return "\n".join(out) + "\n", kept


def read_datalog(path, names):
    """The datalog CSV as {column: array}; the header must be ``time`` and ``names`` (any order)."""
    data = Path(path).read_bytes()
    head, _, body = data.partition(b"\n")
    cols = head.decode().strip().split(",")
    if cols[0] != "time" or set(cols[1:]) != set(names):
        raise RunError(f"{path}: datalog columns {cols}, expected time and {sorted(names)}")
    values = np.fromstring(body.replace(b"\n", b","), sep=",")  # noqa: NPY201 (text mode)
    if values.size % len(cols):
        raise RunError(f"{path}: {values.size} values, not a multiple of {len(cols)} columns")
    table = values.reshape(-1, len(cols))
    return {c: table[:, j] for j, c in enumerate(cols)}


def _span(t_end, period, window=0.2):
    """Seconds at the end of a run that the window mode records every 1 ms: the metrics window
    (the last ``window`` of the run) and at least 2.2 path periods (the verdict's last two periods
    and the path period measured from v_ref), all of the run if that is longer."""
    return min(t_end, max(window * t_end, 2.2 * period if math.isfinite(period) else t_end))


class Engine:
    """The container of one pair of FMUs, built and extracted once; ``run`` runs one point."""

    def __init__(self, ctrl_fmu, plant_fmu, workdir=None, record=RECORD, container=None):
        import fmpy
        from fmpy.model_description import read_model_description

        self.desc = {"controller": _Described(ctrl_fmu), "plant": _Described(plant_fmu)}
        self.workdir = Path(workdir or tempfile.mkdtemp(prefix="engine_"))
        if container is None:
            container = build_container(self.workdir / "ClosedLoop.fmu", ctrl_fmu, plant_fmu, outputs=record,
                                        datalog=True)
        self.fmu = Path(container)
        self.unzipdir = Path(fmpy.extract(str(self.fmu), unzipdir=str(self.workdir / "unzipped")))
        self.md = read_model_description(str(self.fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.record = [f"{c}.{n}" for c in COMPONENTS for n in record.get(c, ())]
        self._datalog_txt = (self.unzipdir / "resources" / "datalog.txt").read_text()

    def _typed(self, comp, name, text):
        """(container variable, SI value) of ``comp.name = text``."""
        full = f"{comp}.{name}"
        if full not in self.vars:
            raise UserError(f"{full}: not a parameter or free input of the engine's container")
        return self.vars[full], _si(self.desc[comp], name, text)

    def _period(self, ctrl_params):
        """The path period of the controller's generator (reference.Path) with the point's values."""
        from .reference import Path as Trapezoid

        g = {}
        for k in ("x_hi", "x_lo", "v_max", "t_ramp", "t_dwell", "t_hold"):
            text = ctrl_params.get(k, self.desc["controller"].var(k).start)
            g[k] = float(_si(self.desc["controller"], k, text))
        ext = str(ctrl_params.get("external_reference", "false")).lower() in ("1", "true", "yes", "on")
        if ext or g["v_max"] <= 0 or g["v_max"] * g["t_ramp"] > g["x_hi"] - g["x_lo"]:
            return math.nan  # no trapezoid path: the window mode records the whole run
        return Trapezoid(**g).period

    def run(self, ctrl_params, plant_params, t_end, h=STEP, chunk=CHUNK, label="engine", mode="window"):
        """The closed loop of one point; returns a ``cosim.Result`` with the recorded outputs
        (``RECORD``) and ``ctrl_info['law']`` / ``['law_name']`` read back.

        ``mode="datalog"``: fmpy steps the container ``chunk`` seconds at a time and the
        container's datalog writes every 1 ms sample; the Result holds all of them.
        ``mode="window"`` (faster, what a study point uses): up to the last ``_span`` seconds the
        container runs in steps of ``COARSE`` (and to the instants T - j*P that the convergence
        time samples, for the three step counts round(P/h) - 1, 0, +1 one of which the measured
        period gives); over the span fmpy steps it every 1 ms and reads the outputs. The
        Result's rows before the span are NaN, except z_ff_pos/z_ff_neg, which hold the last
        coarse sample (``extra["sampled"]`` marks the rows that are samples)."""
        from fmpy import calloc, free
        from fmpy.fmi1 import FMICallException
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        from .fmu import _raw, _unescape

        if mode not in ("window", "datalog"):
            raise UserError(f"engine mode {mode!r}: allowed: window, datalog")
        if abs(h - STEP) > 1e-15:
            raise UserError(f"h = {h} s: the engine's container steps at 1 ms (use --engine python for another h)")
        n = int(round(t_end / STEP))
        if n < 1 or abs(n * STEP - t_end) > 1e-9:
            raise UserError(f"t-end = {t_end} s: must be a positive multiple of {STEP} s")
        for which, params in (("ctrl", ctrl_params), ("plant", plant_params)):
            for name in COUPLED[which]:
                if name in params:
                    raise UserError(f"{which} input {name} = {params[name]}: driven by the loop, cannot be set")
        values = [self._typed("controller", k, v) for k, v in ctrl_params.items()]
        values += [self._typed("plant", k, v) for k, v in plant_params.items()]
        texts = [*ctrl_params.values(), *plant_params.values()]
        point_dir = Path(tempfile.mkdtemp(prefix="point_", dir=self.workdir))
        csv = point_dir / "datalog.csv"
        dl = self.unzipdir / "resources" / "datalog.txt"
        if mode == "datalog":
            cfg, kept = _datalog_config(self._datalog_txt, csv, set(self.record))
            if sorted(kept) != sorted(self.record):
                raise RunError(f"datalog: found {kept} of {self.record}")
            dl.write_text(cfg)
        else:
            dl.unlink(missing_ok=True)  # no datalog.txt: the container writes no datalog
        # window mode: where the 1 ms record starts (i0), and the coarse communication points
        P = self._period(ctrl_params)
        i0 = 0 if mode == "datalog" else n - int(math.ceil(_span(t_end, P) / STEP - 1e-9))
        coarse = np.arange(0, i0, int(round(COARSE / STEP)))
        if math.isfinite(P) and i0 > 0:
            k0 = int(round(P / STEP))
            extra = [n - np.arange(1, n // kc + 1) * kc for kc in (k0 - 1, k0, k0 + 1)]
            coarse = np.union1d(coarse, np.concatenate(extra))
        coarse = np.union1d(coarse[(coarse >= 0) & (coarse < i0)], [0, i0] if i0 > 0 else []).astype(int)
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.unzipdir),
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="loop")
        log = []

        def on_log(env, instance, status, category, message):
            log.append(_unescape(message.decode("utf-8", "replace") if message else ""))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(on_log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        given = ", ".join(f"{k}={v}" for k, v in {**ctrl_params, **plant_params}.items()) or "defaults"
        rec_vrs = (ctypes.c_uint * len(self.record))(*[self.vars[c].valueReference for c in self.record])
        nr = len(self.record)
        zcols = [self.record.index(f"controller.{z}") for z in ("z_ff_pos", "z_ff_neg")]
        z_vrs = (ctypes.c_uint * 2)(*[rec_vrs[j] for j in zcols])
        span = np.full((n - i0 + 1, nr), np.nan)
        zs = np.full((len(coarse), 2), np.nan)
        law = None
        stage = "fmi2Instantiate"
        try:
            fmu.instantiate(callbacks=callbacks, loggingOn=False)
            try:
                stage = "fmi2SetupExperiment"
                fmu.setupExperiment(startTime=0.0, stopTime=t_end)
                for (var, value), text in zip(values, texts):
                    stage = f"{var.name} = {text} refused"
                    setter = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean,
                              "Enumeration": fmu.setInteger}[var.type]
                    setter([var.valueReference], [int(value) if var.type in ("Integer", "Enumeration")
                                                  else value])
                stage = f"initialization refused ({given})"
                fmu.enterInitializationMode()
                fmu.exitInitializationMode()
                stage = "fmi2DoStep"
                vp, cd, ci, sz = ctypes.c_void_p, ctypes.c_double, ctypes.c_int, ctypes.c_size_t
                do = _raw(fmu.dll, "fmi2DoStep", [vp, cd, cd, ci])
                get = _raw(fmu.dll, "fmi2GetReal", [vp, vp, sz, vp])
                c = fmu.component
                wall0 = _time.perf_counter()
                if mode == "datalog":
                    k, done = int(round(chunk / STEP)), 0
                    while done < n:
                        m = min(k, n - done)
                        if do(c, done * STEP, m * STEP, 1):
                            raise FMICallException(3)
                        done += m
                else:
                    prev = 0
                    za, zrow = zs.ctypes.data, zs.strides[0]
                    for j, i in enumerate(coarse.tolist()):  # coarse[0] = 0: the states after initialization
                        if (i > prev and do(c, prev * STEP, (i - prev) * STEP, 1)) or get(c, z_vrs, 2, za + j * zrow):
                            raise FMICallException(3)
                        prev = i
                    a, row = span.ctypes.data, span.strides[0]
                    if get(c, rec_vrs, nr, a):
                        raise FMICallException(3)
                    for i in range(i0, n):
                        a += row
                        if do(c, i * STEP, STEP, 1) or get(c, rec_vrs, nr, a):
                            raise FMICallException(3)
                wall = _time.perf_counter() - wall0
                if "controller.law" in self.vars:
                    law = fmu.getInteger([self.vars["controller.law"].valueReference])[0]
                fmu.terminate()
            finally:
                fmu.freeInstance()  # closes the datalog file
            if mode == "datalog":
                rec = read_datalog(csv, self.record)
                span = np.column_stack([rec[c] for c in self.record])
                tlog = rec["time"]
                if len(tlog) != n + 1 or abs(tlog[-1] - t_end) > 1e-9:
                    raise RunError(f"engine datalog: {len(tlog)} rows to t = {tlog[-1] if len(tlog) else None}, "
                                   f"expected {n + 1} to {t_end}")
        except FMICallException:
            # the runtime passes its components' messages as a format with arguments ("%s", ...),
            # which a ctypes callback cannot read: only messages of their own are quoted
            msgs = [m for m in log if m.strip() and m.strip() != "%s"]
            raise RunError(f"engine: {stage}" + (f"; FMU: {msgs[-1]}" if msgs else "")) from None
        finally:
            shutil.rmtree(point_dir, ignore_errors=True)
        full = np.full((n + 1, nr), np.nan)
        full[i0:] = span
        sampled = np.zeros(n + 1, dtype=bool)
        sampled[i0:] = True
        if i0 > 0:  # the states before the span: the coarse samples, each held until the next one
            sampled[coarse] = True
            idx = np.searchsorted(coarse, np.arange(i0), side="right") - 1
            for jz, col in enumerate(zcols):
                held = np.where(idx >= 0, zs[np.maximum(idx, 0), jz], np.nan)
                full[:i0, col] = held
        if i0 > 0 and math.isfinite(P):
            from .sweep import path_period

            vr = full[:, self.record.index("controller.v_ref")]
            km = round(path_period(np.arange(n + 1) * STEP, vr) / STEP) if "controller.v_ref" in self.record else -1
            if km not in (k0 - 1, k0, k0 + 1):  # the states were not sampled at T - j*P: the whole record
                return self.run(ctrl_params, plant_params, t_end, h, chunk, label, mode="datalog")
        ctrl = {c.split(".", 1)[1]: full[:, j] for j, c in enumerate(self.record) if c.startswith("controller.")}
        plant = {c.split(".", 1)[1]: full[:, j] for j, c in enumerate(self.record) if c.startswith("plant.")}
        info = {}
        if law is not None:
            info["law"] = law
            items = {int(i.value): i.name for i in self.desc["controller"].var("law").declaredType.items}
            info["law_name"] = items.get(law, str(law))
        return Result(t=np.arange(n + 1) * STEP, ctrl=ctrl, plant=plant, h=STEP, scheme="gauss-seidel",
                      ctrl_params=dict(ctrl_params), plant_params=dict(plant_params), ctrl_info=info,
                      wall_time=wall, label=label,
                      extra={"engine": ENGINE, "mode": mode, "span_start": i0, "sampled": sampled})

    def close(self):
        shutil.rmtree(self.workdir, ignore_errors=True)


_ENGINES: dict = {}


def engine_for(ctrl_fmu, plant_fmu):
    """This process's Engine of the pair of FMUs (by content). The container FMU is built once per
    content and machine (in the temporary directory, written under another name and renamed);
    each process extracts its own copy, since a point rewrites its datalog configuration."""
    data = Path(ctrl_fmu).read_bytes() + Path(plant_fmu).read_bytes()
    key = hashlib.sha256(data + Path(__file__).read_bytes()).hexdigest()[:16]  # the FMUs and this builder
    eng = _ENGINES.get(key)
    if eng is None or not eng.unzipdir.is_dir():
        built = Path(tempfile.gettempdir()) / f"knuckle_cosim_engine_{key}.fmu"
        if not built.is_file():
            part = built.with_name(f"{built.name}.{os.getpid()}")
            build_container(part, ctrl_fmu, plant_fmu, outputs=RECORD, datalog=True)
            part.replace(built)
        eng = _ENGINES[key] = Engine(ctrl_fmu, plant_fmu, container=built)
    return eng
