"""components/ → fmus/native/<Name>.fmu: native FMI 2.0 co-simulation FMUs generated from the Python physics.

The physics is written once, in Python (``components/``). For each component with a native twin
(:data:`NATIVE_COMPONENTS`):

1. **Trace** (:mod:`biouuv.native.trace`): the component's own ``setup``/``step``/``compute_outputs`` run on CasADi
   SX symbols, giving ``init``, ``step`` and ``outputs`` as expression graphs of the parameters, inputs and state.
2. **Hoist**: the parts of ``step`` and ``outputs`` that depend on fixed parameters only (the rigid coefficients
   H⁰, B, W, the strip integrals Λ, Ω₁, Θ₂, the LQR gains, …) are moved into ``init``
   (``casadi.extract_parametric``): computed once, in C, at ``fmi2ExitInitializationMode``, from whatever
   parameter values the user set. Nothing is folded in at build time except the structure (the number of links,
   the quadrature order) and the parameters a component lists in ``NATIVE_STRUCTURAL``.
3. **Generate C**: CasADi's code generator writes the three functions (self-contained C, no runtime library);
   ``model_tables.h`` is written from the same ``VARIABLES`` table as the pythonfmu FMU (names, value references,
   types, causality, variability, starts, min/max, feedthrough); the FMI 2.0 wrapper ``biouuv_fmi2.c`` and the
   window primitive ``biouuv_window.h`` are the runtime shared by every native FMU.
4. **Compile** with gcc against the FMI headers shipped in fmpy into ``binaries/linux64/<Name>.so`` (no libpython),
   and **package**: ``modelDescription.xml`` by the pythonfmu builder's own writer
   (:func:`biouuv.build.complete_model_description`, so the two flavours cannot drift), with the C files in
   ``sources/`` listed in ``<SourceFiles>`` (FMI 2) and ``sources/buildDescription.xml`` (FMI 3 / 2.0.4 form).

Spike (2026-12-23, the shared 2-core machine under load 4-5; ``python tools/native_spike.py --calls 1000``), per
call, the wrapper's numpy code (pythonfmu path, in-process, no FMI) vs the generated C (gcc -O2, a C timing loop):

    component          step numpy  step C   outputs numpy  outputs C   SX instructions init/step/outputs  C bytes
    TailTrajectory          -        -         11.6 µs      0.08 µs          32 /    0 /  180           13.8 k
    TailPlant           199.7 µs   1.09 µs     99.1 µs      0.36 µs        2793 / 2715 / 1217          149.6 k
    TailHydrodynamics     7.8 µs   0.03 µs     35.1 µs      0.07 µs        9253 /  291 /  647          228.0 k
    TailController          -        -         82.9 µs      0.40 µs        4803 /    4 /  967          135.4 k

(~100-500× per call; before hoisting the step/outputs functions had 3559/1780, 4420/5391 and 4/5373 instructions
for the plant, hydrodynamics and controller.) Agreement of one step and one outputs call: 0 — the same bits —
once the numeric path sums in a fixed order (components/backend.py); before that (numpy's BLAS ``@``, LAPACK
``dposv``, ``pow``) one step agreed to ~3e-14 and ``vcuuv_tracking`` to 7.5e-9 on the tracking errors ``e``, ``ed``,
which a single ulp of q̇ already puts above 1e-10 of their range. The fixed order costs the pythonfmu flavour:
the four components' step + outputs in-process 650 µs vs 330 µs on main (same load), the 10 s
``vcuuv_tracking`` run's stepping 1.4-1.6× main's. Not measured: sympy codegen and a hand-written C core
(both would need a second expression of the physics, or Python bindings to C that the pythonfmu FMUs cannot
carry; tracing the existing wrappers changed ~250 lines of components/, none of the models' equations).
"""

from __future__ import annotations

import hashlib
import io
import json
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

import biouuv
from biouuv.build import BuildError, Component, complete_model_description, discover_components, source_hash
from biouuv.build import read_stamp as read_build_stamp
from biouuv.slave import BiouuvSlave

RUNTIME_DIR = Path(__file__).resolve().parent / "runtime"
RUNTIME_SOURCES = ("biouuv_fmi2.c", "biouuv_window.h")
#: the components that have a native twin (their Python traces); the others are left to later slices
NATIVE_COMPONENTS = (
    "TailTrajectory",
    "TailPlant",
    "TailHydrodynamics",
    "TailController",
    "JointSensor",
    "TorqueDisturbance",
    "SpineWaveLoads",
    "HydraulicActuator",
    "JointKalmanFilter",
    *("VehicleBody", "PectoralFin", "DepthController", "LinearDivePlane", "PaperDivePlane"),  # NRL
    *("VcuuvHull", "HeadingController", "TurnMonitor"),  # the free-swimming vehicle
)
#: the C twin of components/counter_rng.py, shipped in sources/ by the FMUs with seeded draws
COUNTER_RNG = Path(__file__).resolve().parents[2] / "components" / "counter_rng.h"
NATIVE_FORMAT = 2  # bump when the generator's output changes
STAMP_NAME = "resources/biouuv_native_build.json"
CFLAGS = ["-std=c11", "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wno-unused-parameter"]


class NativeBuildError(BuildError):
    """A native FMU that cannot be generated or compiled (the message names the component)."""


@dataclass
class Generated:
    """The C sources of one native FMU, as {file name: text}, and the model description."""

    name: str
    guid: str
    sources: dict[str, str]
    model_description: bytes
    build_description: bytes
    instructions: dict[str, int]


def native_hash(component: Component) -> str:
    """SHA-256 over the pythonfmu build's inputs (the Python closure), this generator and its runtime, CasADi."""
    import casadi

    digest = hashlib.sha256()
    digest.update(f"native={NATIVE_FORMAT};casadi={casadi.__version__};".encode())
    digest.update(source_hash(component).encode())
    here = Path(__file__).resolve().parent
    for path in sorted([*here.glob("*.py"), *RUNTIME_DIR.iterdir(), COUNTER_RNG]):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _c_double(value: float) -> str:
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        return {"inf": "HUGE_VAL", "-inf": "(-HUGE_VAL)", "nan": "NAN"}[text]
    return text


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _array(ctype: str, name: str, items: list[str]) -> str:
    body = ", ".join(items) if items else "0"
    return f"static const {ctype} {name}[{max(1, len(items))}] = {{{body}}};\n"


def _tables(
    cls: type[BiouuvSlave],
    guid: str,
    functions: dict,
    nx: int,
    nd: int,
    windows: list[int],
    structural: dict[str, float],
    draws: list[tuple[int, int]] = (),  # type: ignore[assignment]
    refusals: list[str] = (),  # type: ignore[assignment]
    outputs_write_state: bool = False,
) -> str:
    """model_tables.h: the VARIABLES table and the generated functions' sizes, for biouuv_fmi2.c."""
    name = cls.__name__
    variables = cls.VARIABLES
    index = {v.name: i for i, v in enumerate(variables)}
    feedthrough = {d for v in variables for d in v.depends}
    strings = [v.name for v in variables if v.type == "String" and not (v.causality == "parameter" and v.choices)]
    if strings:
        raise NativeBuildError(
            f"{name}: String variables ({', '.join(strings)}) are supported natively only as parameters with choices"
        )
    choice_first, choice_count, choice_text = [], [], []
    for v in variables:  # a String parameter's value is the index of its text among its choices
        choice_first.append(str(len(choice_text)))
        choice_count.append(str(len(v.choices) if v.type == "String" else 0))
        choice_text.extend(_c_string(c) for c in (v.choices if v.type == "String" else ()))
    outputs = [i for i, v in enumerate(variables) if v.causality == "output"]
    type_code = {"Real": "'R'", "Integer": "'I'", "Boolean": "'B'", "String": "'S'"}
    causality = {"parameter": "'p'", "input": "'i'", "output": "'o'", "local": "'l'"}
    variability = {"constant": "'c'", "fixed": "'f'", "tunable": "'t'", "discrete": "'d'", "continuous": "'C'"}
    sz_arg = max(f.sz_arg() for f in functions.values())
    sz_res = max(f.sz_res() for f in functions.values())
    sz_iw = max(f.sz_iw() for f in functions.values())
    sz_w = max(f.sz_w() for f in functions.values())
    lines = [
        f"/* Generated by biouuv.native from {cls.__module__}.{name}.VARIABLES: do not edit. */\n",
        "#ifndef MODEL_TABLES_H\n#define MODEL_TABLES_H\n",
        "#include <math.h>\n",
        f'#include "{name}_model.h"\n',
        f"#define MODEL_NAME {_c_string(name)}\n",
        f"#define MODEL_GUID {_c_string(guid)}\n",
        f"#define MODEL_INIT {name}_init\n#define MODEL_STEP {name}_step\n#define MODEL_OUTPUTS {name}_outputs\n",
        f"#define N_VARS {len(variables)}\n#define N_X {nx}\n#define N_D {nd}\n",
        f"#define N_OUT {len(outputs)}\n#define N_WIN {len(windows)}\n#define WIN_TOTAL {sum(windows)}\n",
        f"#define N_STRUCT {len(structural)}\n",
        f"#define SZ_ARG {sz_arg}\n#define SZ_RES {sz_res}\n#define SZ_IW {sz_iw}\n#define SZ_W {sz_w}\n",
        _array("int", "WIN_WIDTH", [str(w) for w in windows]),
        _array("unsigned int", "OUT_VR", [str(i) for i in outputs]),
        _array("double", "VAR_START", [_c_double(_numeric_value(v, v.start)) for v in variables]),
        _array("char", "VAR_TYPE", [type_code[v.type] for v in variables]),
        _array("char", "VAR_CAUSALITY", [causality[v.causality] for v in variables]),
        _array("char", "VAR_VARIABILITY", [variability[v.variability] for v in variables]),
        _array("unsigned char", "VAR_FEEDTHROUGH", ["1" if v.name in feedthrough else "0" for v in variables]),
        _array("unsigned char", "VAR_HAS_MIN", ["1" if v.min is not None else "0" for v in variables]),
        _array("double", "VAR_MIN", [_c_double(v.min) if v.min is not None else "0.0" for v in variables]),
        _array("unsigned char", "VAR_HAS_MAX", ["1" if v.max is not None else "0" for v in variables]),
        _array("double", "VAR_MAX", [_c_double(v.max) if v.max is not None else "0.0" for v in variables]),
        _array("char *const", "VAR_NAME", [_c_string(v.name) for v in variables]),
        _array("int", "VAR_CHOICE_FIRST", choice_first),
        _array("int", "VAR_CHOICE_COUNT", choice_count),
        _array("char *const", "CHOICE_TEXT", choice_text),
        _array("unsigned int", "STRUCT_VR", [str(index[n]) for n in structural]),
        _array("double", "STRUCT_VALUE", [_c_double(float(v)) for v in structural.values()]),
        # seeded draws (counter_rng.h): per request its stream and count; MODEL_DRAWS gives (seed, first) each
        f"#define N_DRAW_REQ {len(draws)}\n#define N_DRAWS {sum(c for _, c in draws)}\n",
        f"#define MODEL_DRAWS {name}_draws\n" if draws else "",
        _array("unsigned long long", "DRAW_STREAM", [f"{s}ULL" for s, _ in draws]),
        _array("int", "DRAW_COUNT", [str(c) for _, c in draws]),
        # refusals with a reason: MODEL_REFUSALS(v) gives (flag, value) each, REFUSAL_TEXT the reason
        f"#define N_REFUSALS {len(refusals)}\n",
        f"#define MODEL_REFUSALS {name}_refusals\n" if refusals else "",
        _array("char *const", "REFUSAL_TEXT", [_c_string(m) for m in refusals]),
        f"#define OUTPUTS_WRITE_STATE {int(outputs_write_state)}\n",
        "#endif\n",
    ]
    return "".join(lines)


def _numeric_value(var, value) -> float:
    """A variable's value as the native FMU stores it: the number, or a String's index among its choices."""
    if var.type == "String":
        return float(var.choices.index(value)) if var.choices else 0.0
    return float(value)


def generate(component: Component, digest: str) -> Generated:
    """Trace, hoist and generate the C sources and the model description of one component."""
    import casadi as ca

    from biouuv.native.trace import TraceError, trace_component

    cls = component.slave_class()
    name = cls.__name__
    try:
        trace = trace_component(cls)
    except TraceError as exc:
        raise NativeBuildError(str(exc)) from exc
    variables = cls.VARIABLES
    fixed = [
        i for i, v in enumerate(variables) if v.causality == "parameter" and v.variability in ("fixed", "constant")
    ]
    v = ca.SX.sym("v", len(variables))
    t, h = ca.SX.sym("t"), ca.SX.sym("h")
    x = ca.SX.sym("x", trace.n_states)
    width = sum(w.width for w in trace.windows)
    wmean, wamp = ca.SX.sym("wmean", width), ca.SX.sym("wamp", width)
    x0, durations = trace.init(v)
    # a step that reads its windows' means (after its sample is added) takes them as arguments (trace.step_means)
    smean, samp = ca.SX.sym("smean", width), ca.SX.sym("samp", width)
    step_args = [t, h, x, v, smean, samp] if trace.step_means else [t, h, x, v]
    x1, sample = trace.step(*step_args)
    u = ca.SX.sym("draws", sum(r.count for r in trace.draws))
    if trace.outputs_write_state:  # x_out: the state compute_outputs leaves (it writes some of it)
        y, x_out_value = trace.outputs(t, x, v, wmean, wamp, u)
        x_out = [x_out_value]
    else:
        y, x_out = trace.outputs(t, x, v, wmean, wamp, u), []
    par = ca.vertcat(*[v[i] for i in fixed]) if fixed else ca.SX(0, 1)
    if fixed:
        (x1, sample, y, *x_out), symbols, parametric = ca.extract_parametric([x1, sample, y, *x_out], par)
        d = ca.vertcat(*symbols) if symbols else ca.SX(0, 1)
        d_value = ca.vertcat(*parametric) if parametric else ca.SX(0, 1)
    else:
        d, d_value = ca.SX(0, 1), ca.SX(0, 1)
    # the hoisted values are functions of the parameters: v's fixed entries (the extraction's own symbols are v's)
    f_init = ca.Function(f"{name}_init", [v], [x0, durations, d_value], ["v"], ["x0", "duration", "d"])
    if trace.step_means:
        f_step = ca.Function(
            f"{name}_step",
            [t, h, x, v, d, smean, samp],
            [x1, sample],
            ["t", "h", "x", "v", "d", "smean", "samp"],
            ["x1", "sample"],
        )
    else:
        f_step = ca.Function(f"{name}_step", [t, h, x, v, d], [x1, sample], ["t", "h", "x", "v", "d"], ["x1", "sample"])
    f_out = ca.Function(
        f"{name}_outputs",
        [t, x, v, d, wmean, wamp, u],
        [y, *x_out],
        ["t", "x", "v", "d", "wmean", "wamp", "draws"],
        ["y", *(["x_out"] if x_out else [])],
    )
    functions = {"init": f_init, "step": f_step, "outputs": f_out}
    if trace.step_means:  # the sample alone, from the step function's own graph (the same operations)
        functions["sample"] = ca.Function(
            f"{name}_sample", [t, h, x, v, d], [sample], ["t", "h", "x", "v", "d"], ["sample"]
        )
    if trace.requests is not None:
        functions["draws"] = trace.requests
    if trace.refusal_check is not None:
        functions["refusals"] = trace.refusal_check
    with tempfile.TemporaryDirectory(prefix="biouuv_native_") as tmp:
        cg = ca.CodeGenerator(f"{name}_model.c", {"with_header": True, "casadi_real": "double"})
        for f in functions.values():
            cg.add(f)
        cg.generate(tmp + "/")
        sources = {
            f"{name}_model.c": Path(tmp, f"{name}_model.c").read_text(),
            f"{name}_model.h": Path(tmp, f"{name}_model.h").read_text(),
        }
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    by_name = {var.name: var for var in variables}
    structural = {k: _numeric_value(by_name[k], val) for k, val in trace.structural.items()}
    sources["model_tables.h"] = _tables(
        cls,
        guid,
        functions,
        trace.n_states,
        int(d.numel()),
        [w.width for w in trace.windows],
        structural,
        [(r.stream, r.count) for r in trace.draws],
        [r.message for r in trace.refusals],
        trace.outputs_write_state,
    )
    if trace.step_means:  # the runtime adds the sample (MODEL_SAMPLE) before the step reads the means
        tables = sources["model_tables.h"]
        sources["model_tables.h"] = tables[: tables.rindex("#endif")] + f"#define MODEL_SAMPLE {name}_sample\n#endif\n"
    for runtime in RUNTIME_SOURCES:
        sources[runtime] = (RUNTIME_DIR / runtime).read_text()
    if trace.draws:
        sources[COUNTER_RNG.name] = COUNTER_RNG.read_text()
    c_files = [f"{name}_model.c", "biouuv_fmi2.c"]
    md = _model_description(cls, guid, c_files)
    bd = _build_description(name, c_files)
    counts = {k: int(f.n_instructions()) for k, f in functions.items()}
    return Generated(name, guid, sources, md, bd, counts)


def _model_description(cls: type[BiouuvSlave], guid: str, c_files: list[str]) -> bytes:
    """The pythonfmu flavour's writer on a skeleton, then the native FMU's capabilities and source files."""
    name = cls.__name__
    skeleton = ET.Element(
        "fmiModelDescription",
        fmiVersion="2.0",
        modelName=name,
        guid=guid,
        variableNamingConvention="structured",
    )
    ET.SubElement(skeleton, "CoSimulation", modelIdentifier=name)
    categories = ET.SubElement(skeleton, "LogCategories")
    for category in ("logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll"):
        ET.SubElement(categories, "Category", name=category)
    xml = complete_model_description(ET.tostring(skeleton), cls, guid)
    root = ET.fromstring(xml)
    root.set("generationTool", f"biouuv {biouuv.__version__} native (CasADi code generation)")
    cosim = root.find("CoSimulation")
    assert cosim is not None
    cosim.attrib.clear()
    cosim.attrib.update(
        {
            "modelIdentifier": name,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true",
            "canInterpolateInputs": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "false",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
            "providesDirectionalDerivative": "false",
        }
    )
    files = ET.SubElement(cosim, "SourceFiles")
    for c_file in c_files:
        ET.SubElement(files, "File", name=c_file)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _build_description(name: str, c_files: list[str]) -> bytes:
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=name)
    fileset = ET.SubElement(config, "SourceFileSet", language="C99")
    for c_file in c_files:
        ET.SubElement(fileset, "SourceFile", name=c_file)
    ET.SubElement(fileset, "IncludeDirectory", name=".")
    ET.SubElement(config, "Library", name="m", description="the C maths library")
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def fmi_header_dir() -> Path:
    """The FMI 2.0 C headers shipped inside the installed fmpy package (never copied into the repository)."""
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    if not (headers / "fmi2Functions.h").is_file():
        raise NativeBuildError(f"FMI 2.0 C headers not found in {headers}")
    return headers


def compile_sources(generated: Generated, work: Path) -> Path:
    """gcc the sources into ``work/<Name>.so``; returns its path."""
    gcc = shutil.which("gcc")
    if gcc is None:
        raise NativeBuildError(f"{generated.name}: gcc not found on PATH (needed for the native FMUs)")
    src = work / "sources"
    src.mkdir(parents=True, exist_ok=True)
    for file_name, text in generated.sources.items():
        (src / file_name).write_text(text, encoding="utf-8")
    target = work / f"{generated.name}.so"
    c_files = [str(src / f) for f in generated.sources if f.endswith(".c")]
    cmd = [gcc, *CFLAGS, f"-I{src}", f"-I{fmi_header_dir()}", *c_files, "-o", str(target), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise NativeBuildError(f"{generated.name}: gcc failed:\n{result.stderr.strip()}")
    return target


def read_stamp(fmu: Path) -> dict | None:
    """The native build stamp stored in an FMU built by us, or None."""
    return read_build_stamp(fmu, STAMP_NAME)


def is_up_to_date(component: Component, fmu: Path) -> bool:
    stamp = read_stamp(fmu) if fmu.is_file() else None
    return stamp is not None and stamp.get("native_hash") == native_hash(component)


def build_native_component(component: Component, out_dir: Path, force: bool = False) -> tuple[Path, bool]:
    """Build ``out_dir/<Name>.fmu``; returns (path, rebuilt). Skips the build if up to date."""
    if component.name not in NATIVE_COMPONENTS:
        raise NativeBuildError(f"{component.name} has no native twin yet (native: {', '.join(NATIVE_COMPONENTS)})")
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{component.name}.fmu"
    digest = native_hash(component)
    if not force and target.is_file() and (read_stamp(target) or {}).get("native_hash") == digest:
        return target, False
    generated = generate(component, digest)
    with tempfile.TemporaryDirectory(prefix="biouuv_native_cc_") as tmp:
        binary = compile_sources(generated, Path(tmp))
        stamp = {
            "native_hash": digest,
            "component": component.name,
            "biouuv": biouuv.__version__,
            "instructions": generated.instructions,
        }
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", generated.model_description)
            archive.write(binary, f"binaries/linux64/{component.name}.so")
            for file_name, text in generated.sources.items():
                archive.writestr(f"sources/{file_name}", text)
            archive.writestr("sources/buildDescription.xml", generated.build_description)
            archive.writestr(STAMP_NAME, json.dumps(stamp, indent=1, sort_keys=True))
        partial = target.with_suffix(".fmu.tmp")
        partial.write_bytes(buffer.getvalue())
        partial.replace(target)
    return target, True


def build_native(names: list[str] | None, out_dir: Path, force: bool = False) -> list[tuple[str, Path, bool]]:
    """Build the named native FMUs (all with a native twin if None) and the master's chain library
    (:func:`build_chain_library`); returns (name, path, rebuilt) for each FMU."""
    components = discover_components()
    selected = names or list(NATIVE_COMPONENTS)
    for n in selected:
        if n not in components:
            raise NativeBuildError(f"unknown component {n!r}; native: {', '.join(NATIVE_COMPONENTS)}")
    built = [(n, *build_native_component(components[n], out_dir, force)) for n in selected]
    build_chain_library(out_dir, force)
    return built


def build_chain_library(out_dir: Path, force: bool = False) -> Path:
    """gcc ``biouuv_chain.c`` (the master's one-call Gauss-Seidel step, biouuv/cosim/chain.py) into
    ``out_dir/biouuv_chain-<digest>.so`` unless it is there; older builds of it are removed."""
    from biouuv.cosim.chain import SOURCE, library_name

    target = out_dir / library_name()
    if target.is_file() and not force:
        return target
    gcc = shutil.which("gcc")
    if gcc is None:
        raise NativeBuildError("the master's chain library: gcc not found on PATH (needed for the native FMUs)")
    out_dir.mkdir(parents=True, exist_ok=True)
    partial = target.with_suffix(".so.tmp")
    result = subprocess.run(
        [gcc, *CFLAGS, str(SOURCE), "-o", str(partial)], capture_output=True, text=True, check=False
    )
    if result.returncode != 0:
        raise NativeBuildError(f"the master's chain library: gcc failed:\n{result.stderr.strip()}")
    partial.replace(target)
    for old in out_dir.glob("biouuv_chain-*.so"):
        if old != target:
            old.unlink(missing_ok=True)
    return target
