"""SSP 1.0 export and import: what other SSP tools read (fmpy.ssp, with its XML schema), round trips that
reproduce a scenario run byte for byte, SSPs written by another tool, unsupported features named in a clear
error, and archives treated as untrusted input."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from interop_helpers import event_free, shipped_scenario
from lxml import etree
from support import SCENARIOS, run_cli

from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.ssp import SSC, SSD, SspError, export_ssp, fmpy_parameter_set, load_ssp

NS = {"ssd": SSD, "ssc": SSC, "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


def _ssd(path):
    with zipfile.ZipFile(path) as zf:
        return etree.fromstring(zf.read("SystemStructure.ssd"))


def test_export_is_schema_valid_ssp_that_fmpy_reads(fmu_dir, tmp_path):
    from fmpy.ssp.ssd import read_ssd, read_ssv

    ssp = tmp_path / "spring_pid.ssp"
    warnings = []
    result = export_ssp(shipped_scenario("spring_pid"), ssp, warn=warnings.append)
    assert any("timed event" in w for w in warnings)
    with zipfile.ZipFile(ssp) as zf:
        assert sorted(zf.namelist()) == [
            "SystemStructure.ssd",
            "resources/MassSpringDamper.fmu",
            "resources/PidController.fmu",
            "resources/ctrl.ssv",
            "resources/plant.ssv",
        ]
        assert zf.read("resources/PidController.fmu") == (fmu_dir / "PidController.fmu").read_bytes()
    ssd = read_ssd(str(ssp), validate=True)  # fmpy validates against the SSP 1.0 schema
    comps = {c.name: c for c in ssd.system.elements}
    assert set(comps) == {"plant", "ctrl"}
    assert {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections} == {
        ("plant", "x", "ctrl", "y"),
        ("ctrl", "u", "plant", "F"),
    }
    assert {(c.name, c.kind) for c in comps["ctrl"].connectors} == {("y", "input"), ("u", "output")}
    ctrl = read_ssv(str(ssp), "resources/ctrl.ssv", validate=True)
    assert {p.name: float(p.value) for p in ctrl.parameters} == {
        "kp": 40.0, "ki": 30.0, "kd": 8.0, "tf": 0.01, "u_min": -50.0, "u_max": 50.0,
    }  # fmt: skip
    root = _ssd(ssp)
    assert [u.get("unit") for u in root.iterfind(".//ssd:Connector[@name='u']/ssc:Real", NS)] == ["N"]
    alg = root.find(".//ssd:DefaultExperiment//{*}FixedStepAlgorithm", NS)
    assert alg.get("baseStepSize") == "0.001"  # OSP's annotation: libcosim takes the step from it
    payload = json.loads(root.find(".//ssc:Annotation[@type='org.biouuv.scenario']/*", NS).text)
    assert payload["events"] == [{"time": 1.0, "set": {"ctrl.setpoint": 0.5}}]
    assert result.record == ["plant.x", "plant.v", "ctrl.u", "ctrl.setpoint"]


def test_export_converts_units_explicitly(fmu_dir, c_fixtures, tmp_path):
    """A unit conversion our master derives (m → mm) is written as an explicit linear transformation with
    suppressUnitConversion, so tools that ignore units (libcosim) apply the same factor; parameter values
    given with units are written in the FMU variable's own unit."""
    ssp = tmp_path / "third_party.ssp"
    export_ssp(shipped_scenario("spring_pid_third_party"), ssp)
    root = _ssd(ssp)
    con = root.find(".//ssd:Connection[@endConnector='measurement']", NS)
    assert con.get("suppressUnitConversion") == "true"
    assert float(con.find("ssc:LinearTransformation", NS).get("factor")) == pytest.approx(1000.0, rel=1e-15)
    with zipfile.ZipFile(ssp) as zf:
        ssv = etree.fromstring(zf.read("resources/ctrl.ssv"))
    kp = ssv.find(".//ssv:Parameter[@name='Kp']/ssv:Real", NS)
    assert (float(kp.get("value")), kp.get("unit")) == (pytest.approx(0.04, rel=1e-15), "N/mm")


def test_round_trip_reproduces_the_scenario_byte_for_byte(fmu_dir, tmp_path):
    """``biouuv run FILE.ssp`` of an exported scenario gives the same results.csv bytes and the same check
    verdicts as the YAML scenario (events, checks and the record list travel in our annotation)."""
    ssp = tmp_path / "spring_pid.ssp"
    r = run_cli("export-ssp", str(SCENARIOS / "spring_pid.yaml"), "-o", str(ssp))
    assert r.returncode == 0, r.stderr
    assert "warning: 1 timed event(s)" in r.stderr
    for source, out in ((SCENARIOS / "spring_pid.yaml", "yaml"), (ssp, "ssp")):
        r = run_cli("run", str(source), "--out", str(tmp_path / out), "--no-plot", "--no-progress")
        assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "yaml" / "results.csv").read_bytes() == (tmp_path / "ssp" / "results.csv").read_bytes()
    checks = [json.loads((tmp_path / o / "summary.json").read_text())["checks"] for o in ("yaml", "ssp")]
    assert checks[0] == checks[1]


def test_round_trip_of_a_tail_scenario(fmu_dir, tmp_path):
    """The nominal tail scenario (4 FMUs, vector signals, start values in ft/s) survives the round trip."""
    scenario = shipped_scenario("vcuuv_tracking")
    options = RunOptions(stop=0.2, plot=False, progress=False)
    export_ssp(scenario, tmp_path / "tail.ssp", options)
    a = run_scenario(shipped_scenario("vcuuv_tracking"), RunOptions(out_dir=tmp_path / "a", stop=0.2, plot=False))
    b = run_scenario(load_ssp(tmp_path / "tail.ssp"), RunOptions(out_dir=tmp_path / "b", plot=False))
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()
    assert [c.as_dict() for c in a.checks] == [c.as_dict() for c in b.checks]
    hydro_u = load_ssp(tmp_path / "tail.ssp").components["hydro"].start["U"]
    assert hydro_u == pytest.approx(8.0 * 0.3048, rel=1e-15)  # 8 ft/s, stored in the FMU's m/s


def test_fmpy_simulate_ssp_runs_the_export(fmu_dir, tmp_path):
    """fmpy's own SSP simulator runs the archive. fmpy 0.3.32 reads ParameterBindings but does not apply them
    (hence :func:`fmpy_parameter_set`), starts every connection at 0 instead of initialising, and stamps each
    row with the time at the start of the step it ends; with that accounted for it follows our Jacobi run
    to 2 % of the response's range (the residue is its first step, taken with a zero force: 0.02 m/s)."""
    from fmpy.ssp.simulation import simulate_ssp

    scenario = event_free(shipped_scenario("spring_pid"))
    ssp = tmp_path / "sp.ssp"
    export_ssp(scenario, ssp)
    rows = simulate_ssp(str(ssp), stop_time=10.0, step_size=0.001, parameter_set=fmpy_parameter_set(ssp))
    run_scenario(load_ssp(ssp), RunOptions(out_dir=tmp_path / "ours", algorithm="jacobi", plot=False))
    ours = read_results(tmp_path / "ours" / "results.csv")
    assert np.allclose(rows["time"][:-1] + 0.001, ours["time"][1:])
    for name in ("plant.x", "plant.v"):
        deviation = np.max(np.abs(rows[name][:-1] - ours[name][1:])) / np.ptp(ours[name])
        assert deviation < 2e-2, (name, deviation)
    assert abs(rows["plant.x"][-1] - 0.5) < 1e-3  # the parameters were applied: the PID settles the mass
    # without the parameter set, fmpy runs the FMUs' defaults (kp = 1 N/m): a different system
    default = simulate_ssp(str(ssp), stop_time=10.0, step_size=0.001)
    assert abs(default["plant.x"][-1] - rows["plant.x"][-1]) > 0.1


# ---- SSPs written by other tools ------------------------------------------------------------------------
FOREIGN_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="Mass spring demo">
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="Plant-1" source="resources/MassSpringDamper.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="F" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ElementGeometry x1="0" y1="0" x2="1" y2="1"/>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="params/plant.ssv" prefix="Plant."/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="controller" source="./resources/PidController.fmu" implementation="CoSimulation">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="input"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="u" kind="output"><ssc:Real unit="N"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Annotations>
          <ssc:Annotation type="com.example.layout"><Layout colour="blue"/></ssc:Annotation>
        </ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="Plant-1" startConnector="x" endElement="controller" endConnector="y"/>
      <ssd:Connection startElement="Plant-1" startConnector="F" endElement="controller" endConnector="u"/>
    </ssd:Connections>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="system">
            <ssv:Parameters>
              <ssv:Parameter name="controller.kp"><ssv:Real value="40"/></ssv:Parameter>
              <ssv:Parameter name="controller.ki"><ssv:Real value="30"/></ssv:Parameter>
              <ssv:Parameter name="controller.kd"><ssv:Real value="8"/></ssv:Parameter>
              <ssv:Parameter name="controller.u_min"><ssv:Real value="-50"/></ssv:Parameter>
              <ssv:Parameter name="controller.u_max"><ssv:Real value="50"/></ssv:Parameter>
              <ssv:Parameter name="controller.setpoint"><ssv:Real value="0.5"/></ssv:Parameter>
              <ssv:Parameter name="controller.no_such_gain"><ssv:Real value="1"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="3"/>
</ssd:SystemStructureDescription>
"""

FOREIGN_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="plant">
  <ssv:Parameters>
    <ssv:Parameter name="Plant.m"><ssv:Real value="1000" unit="g"/></ssv:Parameter>
    <ssv:Parameter name="Plant.c"><ssv:Real value="0.5"/></ssv:Parameter>
    <ssv:Parameter name="Plant.k"><ssv:Real value="4"/></ssv:Parameter>
    <ssv:Parameter name="Other.k"><ssv:Real value="99"/></ssv:Parameter>
  </ssv:Parameters>
  <ssv:Units><ssc:Unit name="g"><ssc:BaseUnit kg="1" factor="0.001"/></ssc:Unit></ssv:Units>
</ssv:ParameterSet>
"""


def _foreign(tmp_path, fmu_dir, ssd=FOREIGN_SSD, ssv=FOREIGN_SSV, extra=None, name="foreign.ssp"):
    path = tmp_path / name
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.writestr("params/plant.ssv", ssv)
        zf.write(fmu_dir / "MassSpringDamper.fmu", "resources/MassSpringDamper.fmu")
        zf.write(fmu_dir / "PidController.fmu", "resources/PidController.fmu")
        for member, data in (extra or {}).items():
            zf.writestr(member, data)
    return path


def test_foreign_ssp_runs(fmu_dir, tmp_path):
    """An SSP in another tool's style: a component name that is not an identifier, a parameter file with a
    prefix and a value in grams, a system-level binding with component.variable names (and one naming no
    variable), a connection written input-first, geometry, an unknown annotation, no step size (the FMUs'
    default step is used). It runs and matches the same system written as a biouuv scenario."""
    warnings = []
    scenario = load_ssp(_foreign(tmp_path, fmu_dir), warn=warnings.append)
    text = "\n".join(warnings)
    assert "ignored annotation of type 'com.example.layout'" in text
    assert "component 'Plant-1' is called 'Plant_1' here" in text
    assert "has no variable 'no_such_gain': parameter ignored" in text
    assert "names no step size: using 0.001 s" in text
    assert scenario.components["Plant_1"].parameters == {"m": pytest.approx(1.0, rel=1e-15), "c": 0.5, "k": 4.0}
    assert scenario.components["controller"].start == {"setpoint": 0.5}
    assert [str(c) for c in scenario.connections] == ["Plant_1.x -> controller.y", "controller.u -> Plant_1.F"]
    run_scenario(scenario, RunOptions(out_dir=tmp_path / "ssp", plot=False))
    reference = event_free(shipped_scenario("spring_pid"))
    run_scenario(reference, RunOptions(out_dir=tmp_path / "yaml", stop=3.0, plot=False))
    a, b = read_results(tmp_path / "yaml" / "results.csv"), read_results(tmp_path / "ssp" / "results.csv")
    assert np.array_equal(a["plant.x"], b["Plant_1.x"])
    assert np.array_equal(a["ctrl.u"], b["controller.u"])


UNSUPPORTED = {
    "signal dictionary": (
        "</ssd:Elements>",
        '<ssd:SignalDictionaryReference name="bus" dictionary="d"/></ssd:Elements>',
        "signal dictionaries",
    ),
    "unknown system connector": (
        '<ssd:Connection startElement="Plant-1" startConnector="F" endElement="controller" endConnector="u"/>',
        '<ssd:Connection startElement="Plant-1" startConnector="F" endConnector="force_in"/>',
        "SystemStructure.ssd: line 29: system 'Root' has no connector 'force_in'",
    ),
    "empty mapping transformation": (
        '<ssd:ParameterBinding source="params/plant.ssv" prefix="Plant."/>',
        '<ssd:ParameterBinding source="params/plant.ssv" prefix="Plant."><ssd:ParameterMapping>'
        '<ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping">'
        '<ssm:MappingEntry source="Plant.m" target="Plant.m"><ssc:IntegerMappingTransformation/></ssm:MappingEntry>'
        "</ssm:ParameterMapping></ssd:ParameterMapping></ssd:ParameterBinding>",
        "SystemStructure.ssd: line 14: <IntegerMappingTransformation> has no MapEntry element",
    ),
    "boolean mapping on a Real connection": (
        'endElement="controller" endConnector="y"/>',
        'endElement="controller" endConnector="y"><ssc:BooleanMappingTransformation>'
        '<ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation></ssd:Connection>',
        "SystemStructure.ssd: line 28: a boolean transformation on the connection from Plant_1.x, which is Real",
    ),
    "unknown transformation": (
        'endElement="controller" endConnector="y"/>',
        'endElement="controller" endConnector="y"><ssc:SplineTransformation/></ssd:Connection>',
        "SystemStructure.ssd: line 28: transformation <SplineTransformation> is not supported",
    ),
    "connector unit": (
        '<ssd:Connector name="y" kind="input"><ssc:Real unit="m"/>',
        '<ssd:Connector name="y" kind="input"><ssc:Real unit="mm"/>',
        "declares unit 'mm' but the FMU variable is in 'm'",
    ),
    "nested SSP component": (
        '<ssd:Component name="controller" source="./resources/PidController.fmu"',
        '<ssd:Component name="controller" type="application/x-ssp-package" source="./resources/PidController.fmu"',
        "only FMU components",
    ),
    "model exchange": (
        'implementation="CoSimulation"',
        'implementation="ModelExchange"',
        "model-exchange implementation",
    ),
}


@pytest.mark.parametrize("feature", list(UNSUPPORTED))
def test_unsupported_features_are_named(feature, fmu_dir, tmp_path):
    old, new, message = UNSUPPORTED[feature]
    assert old in FOREIGN_SSD
    path = _foreign(tmp_path, fmu_dir, ssd=FOREIGN_SSD.replace(old, new, 1))
    with pytest.raises(SspError) as info:
        load_ssp(path)
    assert message in str(info.value)


def test_unsupported_feature_exits_2_with_one_paragraph(fmu_dir, tmp_path):
    old, new, _ = UNSUPPORTED["signal dictionary"]
    path = _foreign(tmp_path, fmu_dir, ssd=FOREIGN_SSD.replace(old, new, 1))
    r = run_cli("run", str(path), "--out", str(tmp_path / "out"), "--no-plot")
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and "unsupported SSP feature(s): signal dictionaries" in last
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"../escape.txt": "x"}, "escapes the target folder"),
        ({"ssd": FOREIGN_SSD.replace("<ssd:System ", '<!DOCTYPE x [<!ENTITY e "boom">]><ssd:System ', 1)}, "DTD"),
        ({"ssd": FOREIGN_SSD.replace("./resources/PidController.fmu", "../../etc/passwd")}, "outside the archive"),
        ({"ssd": FOREIGN_SSD.replace("./resources/PidController.fmu", "/etc/passwd")}, "outside the archive"),
        ({"ssd": FOREIGN_SSD.replace("./resources/PidController.fmu", "http://x.org/a.fmu")}, "URI scheme"),
        ({"ssd": FOREIGN_SSD.replace('source="params/plant.ssv"', 'source="../plant.ssv"')}, "outside the archive"),
    ],
    ids=["zip-slip", "entities", "source-escape", "source-absolute", "source-url", "ssv-escape"],
)
def test_archive_is_untrusted_input(change, message, fmu_dir, tmp_path):
    ssd = change.pop("ssd", FOREIGN_SSD)
    path = _foreign(tmp_path, fmu_dir, ssd=ssd, extra=change)
    with pytest.raises(SspError, match="refused"):
        try:
            load_ssp(path)
        except SspError as exc:
            assert message in str(exc), str(exc)
            raise
