"""SSP files written by OMSimulator (../shared/thirdparty/ssp) read and run by ``biouuv run FILE.ssp``, their
results checked by hand: linear transformations on connections, parameter precedence (SSP 1.0 §5.3.4),
``ssc:Enumeration`` connectors. Where a test needs a value the archive does not set, it writes a modified
copy into its temporary folder (the third-party files themselves are never changed or copied into the
project)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from biouuv.cli import main
from biouuv.cosim.recorder import read_results

pytestmark = pytest.mark.thirdparty

SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["run", *args, "--no-plot", "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def _with_ssd(source: Path, target: Path, edit) -> Path:
    """A copy of the SSP archive ``source`` with its SystemStructure.ssd passed through ``edit``."""
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "SystemStructure.ssd":
                data = edit(data.decode()).encode()
            dst.writestr(info, data)
    return target


def _inline(values: dict[str, float]) -> str:
    params = "".join(f'<ssv:Parameter name="{n}"><ssv:Real value="{v}"/></ssv:Parameter>' for n, v in values.items())
    return (
        f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet xmlns:ssv="{SSV}" '
        f'version="1.0" name="p"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
        "</ssd:ParameterBinding></ssd:ParameterBindings>"
    )


def test_linear_transformation_as_written(thirdparty, tmp_path, capsys):
    """Gain1.y → Add1.u1 through y = 2·x + 3, nothing else set: Gain1.u = 0, so Add1.y = k1·3 = 3. The SSP
    names no step: the FMUs' smallest default step (0.002 s) is used, with a warning that says so; the
    stop comes from its DefaultExperiment (1 s)."""
    code, _, err = _run(capsys, str(thirdparty / "ssp" / "LinearTransformation.ssp"), "--out", str(tmp_path))
    assert code == 0, err
    assert "the SSP names no step size: using 0.002 s, the smallest default step of its FMUs" in err
    data = read_results(tmp_path / "results.csv")
    assert data["time"][-1] == pytest.approx(1.0) and len(data["time"]) == 501
    np.testing.assert_array_equal(data["Add1.y"], 3.0)


def test_linear_transformation_and_parameter_precedence(thirdparty, tmp_path, capsys):
    """With bindings added: on Gain1 u = 2 and k = 1.5, on the system Gain1.k = 4 and Add1.k1 = 0.5. SSP 1.0
    §5.3.4 gives the system's binding precedence, so k = 4: Gain1.y = 4·2 = 8, Add1.u1 = 2·8 + 3 = 19,
    Add1.y = 0.5·19 + 1·0 = 9.5 (before: the component's k = 1.5 won, and the transformation was refused)."""

    def edit(ssd: str) -> str:
        ssd = ssd.replace(
            'source="resources/Gain.fmu">', 'source="resources/Gain.fmu">' + _inline({"u": 2.0, "k": 1.5}), 1
        )
        return ssd.replace("</ssd:Connections>", "</ssd:Connections>" + _inline({"Gain1.k": 4.0, "Add1.k1": 0.5}))

    ssp = _with_ssd(thirdparty / "ssp" / "LinearTransformation.ssp", tmp_path / "lt.ssp", edit)
    code, out, err = _run(capsys, str(ssp), "--plan")
    assert code == 0, err
    assert "Gain1.y -> Add1.u1" in out and "[y = 2·x + 3]" in out
    code, _, err = _run(capsys, str(ssp), "--out", str(tmp_path / "out"))
    assert code == 0, err
    data = read_results(tmp_path / "out" / "results.csv")
    np.testing.assert_array_equal(data["Gain1.y"], 8.0)
    np.testing.assert_array_equal(data["Add1.y"], 9.5)


def test_enumeration_connectors_match_enumeration_variables(thirdparty, tmp_path, capsys):
    """An SSD (written here, in the form OMSimulator writes for ``stateSelect``-like connectors) declaring
    ``ssc:Enumeration`` connectors on the Reference FMU Feedthrough's Enumeration variables: read and run
    (before: "declared Enumeration but the FMU variable is Enumeration"); the enumeration passes through."""
    fmu = thirdparty / "reference-fmus-fmi2" / "Feedthrough.fmu"
    connectors = (
        '<ssd:Connector name="Enumeration_input" kind="input"><ssc:Enumeration name="Option"/></ssd:Connector>'
        '<ssd:Connector name="Enumeration_output" kind="output"><ssc:Enumeration name="Option"/></ssd:Connector>'
    )
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="{SSV}" version="1.0" name="enum">
  <ssd:System name="enum">
    <ssd:Elements>
      <ssd:Component name="a" type="application/x-fmu-sharedlibrary" source="resources/Feedthrough.fmu">
        <ssd:Connectors>{connectors}</ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="b" type="application/x-fmu-sharedlibrary" source="resources/Feedthrough.fmu">
        <ssd:Connectors>{connectors}</ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="Enumeration_output" endElement="b"
          endConnector="Enumeration_input"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
"""
    ssp = tmp_path / "enum.ssp"
    with zipfile.ZipFile(ssp, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.write(fmu, "resources/Feedthrough.fmu")
    code, _, err = _run(capsys, str(ssp), "--step", "0.1", "--out", str(tmp_path / "out"))
    assert code == 0, err
    data = read_results(tmp_path / "out" / "results.csv")
    np.testing.assert_array_equal(data["b.Enumeration_output"], 1.0)  # the start value 1 passed through a → b


def test_parameter_mapping_resolved_then_refused_for_want_of_a_linux64_binary(thirdparty, tmp_path, capsys):
    """replaceSubmodel4 binds root.ssv through root.ssm (SSP 1.0 §5.3.5): inputA → A.u, inputB → B.u1 and
    paramA → both A.t and B.z. The values land where the mapping says (read from the files by hand:
    inputA = 10, inputB = −13, paramA = −15); neither the SSP nor its FMUs name a step, so the default one
    is named; then the run is refused before stepping, naming the FMU without a linux64 binary."""
    from biouuv.ssp import load_ssp

    warnings: list[str] = []
    path = thirdparty / "ssp" / "replaceSubmodel4.ssp"
    scenario = load_ssp(path, warn=warnings.append)
    assert scenario.components["A"].start == {"u": 10.0} and scenario.components["A"].parameters == {"t": -15.0}
    assert scenario.components["B"].start == {"u1": -13.0} and scenario.components["B"].parameters == {"z": -15.0}
    assert any("using (stop − start)/500 = 0.002 s" in w for w in warnings), warnings
    code, _, err = _run(capsys, str(path), "--out", str(tmp_path))
    assert code == 2
    assert "component 'B': 0002_B.fmu has no co-simulation binary for this platform (linux64" in err, err
    assert "it has win64" in err


def test_nested_systems_and_system_parameters_run_as_fmpy_computes_them(thirdparty, tmp_path, capsys):
    """import_export_parameters1: the system co_sim holds a nested system foo (no component, one parameter
    connector) and three OpenModelica blocks, and binds resources/import_export_parameters.ssv. Read from the
    files by hand — the .ssv: k_cref = 30 (line 4), T_cref = 20 (line 7), Input_cref = −20 (line 10),
    foo.F_cref = 40 (line 13), addP.k2 = −1 (line 16), addP.k1 = 10 (line 19), addI.k2 = 2 (line 22); the
    SSD's connections (lines 109–112): T_cref → addI.k2, k_cref → addP.k1, Input_cref → addP.u1, addP.y →
    Output_cref. A connection says what its end is, so addP.k1 = k_cref = 30 (not the direct 10), addI.k2 =
    20, addP.u1 = −20; foo.F_cref reaches no component. addP is Modelica.Blocks.Math.Add, y = k1·u1 + k2·u2:
    y = 30·(−20) + (−1)·0 = −600 (what OMSimulator's own test prints for the same model,
    testsuite/simulation/import_export_parameters_inline.lua: "addP.y : -600.0", "addI.k2 : 20.0").
    The reference run: fmpy.simulate_fmu of each FMU taken from the archive with those values."""
    import fmpy

    path = thirdparty / "ssp" / "import_export_parameters1.ssp"
    code, out, err = _run(capsys, str(path), "--plan")
    assert code == 0, err
    assert "system connector co_sim.k_cref (parameter) = 30.0" in out and "reaches addP.k1" in out
    assert "system connector co_sim.foo.F_cref (parameter) = 40.0" in out and "reaches no component" in out
    assert (
        "addP.k1 (parameter) = 30.0" in out and "replaces 10.0 (resources/import_export_parameters.ssv line 19" in out
    )
    code, _, err = _run(capsys, str(path), "--out", str(tmp_path / "out"))
    assert code == 0, err
    assert "using (stop − start)/500 = 0.008 s" in err  # the SSP names no step (only OMSimulator's annotation)
    data = read_results(tmp_path / "out" / "results.csv")
    assert data["time"][-1] == pytest.approx(4.0)
    np.testing.assert_array_equal(data["addP.y"], -600.0)  # by hand
    starts = {
        "0001_addP.fmu": ("addP", {"k1": 30.0, "k2": -1.0, "u1": -20.0}),
        "0003_addI.fmu": ("addI", {"k2": 20.0}),
        "0002_P.fmu": ("P", {}),
    }
    with zipfile.ZipFile(path) as zf:
        for member, (name, values) in starts.items():
            fmu = tmp_path / member
            fmu.write_bytes(zf.read(f"resources/{member}"))
            ref = fmpy.simulate_fmu(
                str(fmu), start_time=0.0, stop_time=4.0, step_size=0.008, output_interval=0.008, start_values=values
            )
            np.testing.assert_allclose(data[f"{name}.y"], ref["y"], rtol=1e-12, atol=0, err_msg=name)
            np.testing.assert_allclose(data["time"], ref["time"], rtol=1e-12, atol=1e-15)


def test_start_values_of_nested_systems_without_components(thirdparty, capsys):
    """importStartValues holds the system root (connector C1) with the nested System1 (connectors C1, C2, C3)
    and binds two .ssv files on root, but has no component. ``--plan`` lists what it resolves; by hand from
    the archive: resources/Root.ssv line 4 sets C1 = −10.5 (root's own connector); resources/System1.ssv line
    4 sets System1.C2 = 3.5 and line 7 System1.C1 = −13.5 (System1's connectors, named from root). System1.C3
    is an output and nothing sets it. Without --plan there is nothing to simulate: exit 2, one message naming
    the root system (its start tag spans lines 10-11 of the SSD; libxml2 gives the line where it ends)."""
    import re

    path = thirdparty / "ssp" / "importStartValues.ssp"
    code, out, err = _run(capsys, str(path), "--plan")
    assert code == 0, err
    kinds = {name: kind for name, kind, _ in re.findall(r"system connector (\S+) \((\w+)\) = (\S+)", out)}
    values = {name: float(v) for name, _, v in re.findall(r"system connector (\S+) \((\w+)\) = (\S+)", out)}
    assert values == {"root.C1": -10.5, "root.System1.C2": 3.5, "root.System1.C1": -13.5}, out
    assert kinds == {"root.C1": "input", "root.System1.C2": "parameter", "root.System1.C1": "input"}
    sources = re.findall(r"from (\S+) line (\d+), bound on system '(\S+)' \(level (\d)\)", out)
    assert sources == [
        ("resources/Root.ssv", "4", "root", "0"),
        ("resources/System1.ssv", "4", "root", "0"),
        ("resources/System1.ssv", "7", "root", "0"),
    ]
    code, _, err = _run(capsys, str(path))
    assert code == 2
    assert (
        "importStartValues.ssp!SystemStructure.ssd: line 11: the system 'root' and the systems inside it hold no "
        in err
    )
    assert "component (no FMU): there is nothing to simulate" in err
    assert "Traceback" not in err
