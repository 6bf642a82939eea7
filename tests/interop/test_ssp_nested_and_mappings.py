"""SSP import of nested systems and of mapping transformations, on SSP archives built here (SSP 1.0 §5.3:
systems inside systems, §5.3.3 transformations, §5.3.4 parameter precedence, §5.3.5 parameter mappings).

The FMUs are OpenModelica's ``Modelica.Blocks.Math.Gain`` (y = k·u, ../shared/thirdparty), the Reference
FMU ``Feedthrough`` (every FMI 2 type passed straight through: output = input) and our PidController and
MassSpringDamper (units). Every expected value is worked out by hand in the test from those models' equations;
none is copied from a run."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from support import run_cli

from biouuv.cosim.recorder import read_results
from biouuv.ssp import SspError, load_ssp

HEAD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0" name="nested">
"""
TAIL = """  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
"""


def _values(values: dict[str, object]) -> str:
    """An inline parameter binding; a value's SSV type from its Python type (a str: an enumeration item)."""
    params = []
    for name, v in values.items():
        if isinstance(v, bool):
            typed = f'<ssv:Boolean value="{str(v).lower()}"/>'
        elif isinstance(v, int):
            typed = f'<ssv:Integer value="{v}"/>'
        elif isinstance(v, str):
            typed = f'<ssv:Enumeration value="{v}"/>'
        else:
            typed = f'<ssv:Real value="{v}"/>'
        params.append(f'<ssv:Parameter name="{name}">{typed}</ssv:Parameter>')
    return (
        '<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" '
        f'name="p"><ssv:Parameters>{"".join(params)}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
        "</ssd:ParameterBinding></ssd:ParameterBindings>"
    )


def _gain(name: str, bindings: str = "") -> str:
    return (
        f'<ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="resources/Gain.fmu">'
        f"{bindings}</ssd:Component>"
    )


def _archive(path: Path, ssd: str, fmus: dict[str, Path], extra: dict[str, str] | None = None) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for member, fmu in fmus.items():
            zf.write(fmu, member)
        for member, text in (extra or {}).items():
            zf.writestr(member, text)
    return path


def _connection(start: str, start_connector: str, end: str, end_connector: str, inner: str = "") -> str:
    tail = f">{inner}</ssd:Connection>" if inner else "/>"
    return (
        f'<ssd:Connection startElement="{start}" startConnector="{start_connector}" endElement="{end}" '
        f'endConnector="{end_connector}"{tail}'
    )


def _three_levels() -> str:
    """top ⊃ {g1, sub1 ⊃ {g2, sub2 ⊃ {g3}}, g4}, wired u_top → g1 → sub1.in → sub2.in2 (×10 + 1) → g3 →
    sub2.out2 → g2 → sub1.out → g4, with g2.k fed by the parameter connector sub1.k_sub."""
    sub2 = (
        '<ssd:System name="sub2"><ssd:Connectors>'
        '<ssd:Connector name="in2" kind="input"><ssc:Real/></ssd:Connector>'
        '<ssd:Connector name="out2" kind="output"><ssc:Real/></ssd:Connector>'
        f"</ssd:Connectors><ssd:Elements>{_gain('g3', _values({'k': 100.0}))}</ssd:Elements><ssd:Connections>"
        f"{_connection('', 'in2', 'g3', 'u')}{_connection('g3', 'y', '', 'out2')}</ssd:Connections></ssd:System>"
    )
    linear = '<ssc:LinearTransformation factor="10" offset="1"/>'
    sub1 = (
        '<ssd:System name="sub1"><ssd:Connectors>'
        '<ssd:Connector name="in" kind="input"><ssc:Real/></ssd:Connector>'
        '<ssd:Connector name="out" kind="output"><ssc:Real/></ssd:Connector>'
        '<ssd:Connector name="k_sub" kind="parameter"><ssc:Real/></ssd:Connector>'
        f"</ssd:Connectors>{_values({'g2.k': 5.0, 'k_sub': 3.0})}<ssd:Elements>{_gain('g2')}{sub2}</ssd:Elements>"
        f"<ssd:Connections>{_connection('', 'in', 'sub2', 'in2', linear)}{_connection('sub2', 'out2', 'g2', 'u')}"
        f"{_connection('g2', 'y', '', 'out')}{_connection('', 'k_sub', 'g2', 'k')}</ssd:Connections></ssd:System>"
    )
    top_values = _values({"u_top": 2.0, "g1.k": 1.5, "sub1.sub2.g3.k": 4.0, "sub1.k_sub": 7.0})
    return (
        f'{HEAD}  <ssd:System name="top"><ssd:Connectors>'
        '<ssd:Connector name="u_top" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>'
        f"{top_values}<ssd:Elements>{_gain('g1')}{sub1}{_gain('g4')}</ssd:Elements><ssd:Connections>"
        f"{_connection('', 'u_top', 'g1', 'u')}{_connection('sub1', 'in', 'g1', 'y')}"
        f"{_connection('sub1', 'out', 'g4', 'u')}</ssd:Connections></ssd:System>\n{TAIL}"
    )


@pytest.mark.thirdparty
def test_three_levels_of_systems_flattened_with_precedence_at_each_level(thirdparty, tmp_path):
    """By hand, y = k·u for each Gain: g1.u = u_top = 2, g1.k = 1.5 → g1.y = 3. Through sub1.in and the
    linear transformation into sub2: g3.u = 10·3 + 1 = 31; g3.k = 4 (the top system's binding
    ``sub1.sub2.g3.k`` wins over g3's own k = 100, SSP 1.0 §5.3.4) → g3.y = 124 = g2.u. g2.k comes through the
    parameter connector k_sub: the top's ``sub1.k_sub = 7`` wins over sub1's ``k_sub = 3``, and the connection
    wins over sub1's direct ``g2.k = 5`` → g2.y = 7·124 = 868 = g4.u; g4.k = 1 (its default) → g4.y = 868."""
    ssp = _archive(
        tmp_path / "nested.ssp",
        _three_levels(),
        {"resources/Gain.fmu": thirdparty / "openmodelica/Modelica.Blocks.Math.Gain.fmu"},
    )
    warnings: list[str] = []
    scenario = load_ssp(ssp, warn=warnings.append)
    assert list(scenario.components) == ["g1", "g4", "sub1__g2", "sub1__sub2__g3"]
    assert scenario.components["g1"].parameters == {"k": 1.5} and scenario.components["g1"].start == {"u": 2.0}
    assert scenario.components["sub1__sub2__g3"].parameters == {"k": 4.0}
    assert scenario.components["sub1__g2"].parameters == {"k": 7.0}
    assert sorted(str(c) for c in scenario.connections) == [
        "g1.y -> sub1__sub2__g3.u",
        "sub1__g2.y -> g4.u",
        "sub1__sub2__g3.y -> sub1__g2.u",
    ]
    assert any("nested system 'top.sub1.sub2' flattened" in w for w in warnings), warnings
    r = run_cli("run", str(ssp), "--plan")
    assert r.returncode == 0, r.stderr
    assert "g1.y -> sub1__sub2__g3.u" in r.stdout and "[y = 10·x + 1]" in r.stdout
    assert "sub1__g2.k (parameter, 1) = 7.0" in r.stdout
    assert "replaces 5.0 (SystemStructure.ssd line" in r.stdout  # the direct binding the connection overrides
    r = run_cli("run", str(ssp), "--out", str(tmp_path / "out"), "--no-plot", "--no-progress", "--step", "0.1")
    assert r.returncode == 0, r.stderr
    data = read_results(tmp_path / "out" / "results.csv")
    np.testing.assert_array_equal(data["g1.y"], 3.0)
    np.testing.assert_array_equal(data["sub1__sub2__g3.y"], 124.0)
    np.testing.assert_array_equal(data["sub1__g2.y"], 868.0)
    np.testing.assert_array_equal(data["g4.y"], 868.0)


@pytest.mark.thirdparty
def test_flattened_names_never_clash(thirdparty, tmp_path):
    """A root component already called ``sub__g`` keeps its name; the component ``g`` of system ``sub``, which
    would be ``sub__g`` too, becomes ``sub__g_2`` and the warning says so."""
    ssd = (
        f'{HEAD}  <ssd:System name="top"><ssd:Elements>{_gain("sub__g")}<ssd:System name="sub"><ssd:Elements>'
        f"{_gain('g')}</ssd:Elements></ssd:System></ssd:Elements></ssd:System>\n{TAIL}"
    )
    fmus = {"resources/Gain.fmu": thirdparty / "openmodelica/Modelica.Blocks.Math.Gain.fmu"}
    warnings: list[str] = []
    scenario = load_ssp(_archive(tmp_path / "clash.ssp", ssd, fmus), warn=warnings.append)
    assert list(scenario.components) == ["sub__g", "sub__g_2"]
    assert any("component 'sub.g' is called 'sub__g_2' here" in w for w in warnings), warnings


def test_units_of_system_connectors_at_each_level(fmu_dir, tmp_path):
    """Units declared on system connectors are honoured at every level. The set point: the top system's
    connector ``sp`` is in mm (``ssc:Real unit="mm"``) and bound to 250, so ctrl.setpoint (in m) = 0.25.
    The measurement: plant.x [m] reaches the nested system's connector ``meas`` [mm] (× 1000), the inner
    connection doubles it (a linear transformation in mm), ctrl.y is in m (× 0.001): ctrl.y = 2·x, so the
    PID's error = setpoint − y = 0.25 − 2·x at every recorded point (x0 = 0.1 m: 0.05 at t = 0)."""
    double = '<ssc:LinearTransformation factor="2"/>'
    loop = (
        '<ssd:System name="loop"><ssd:Connectors>'
        '<ssd:Connector name="meas" kind="input"><ssc:Real unit="mm"/></ssd:Connector>'
        '<ssd:Connector name="sp_in" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors><ssd:Elements>'
        '<ssd:Component name="ctrl" source="resources/PidController.fmu"/></ssd:Elements><ssd:Connections>'
        f"{_connection('', 'meas', 'ctrl', 'y', double)}"
        f"{_connection('', 'sp_in', 'ctrl', 'setpoint')}</ssd:Connections></ssd:System>"
    )
    ssd = (
        f'{HEAD}  <ssd:System name="top"><ssd:Connectors>'
        '<ssd:Connector name="sp" kind="parameter"><ssc:Real unit="mm"/></ssd:Connector></ssd:Connectors>'
        f"{_values({'sp': 250.0, 'plant.x0': 0.1})}<ssd:Elements>"
        f'<ssd:Component name="plant" source="resources/MassSpringDamper.fmu"/>{loop}</ssd:Elements>'
        f"<ssd:Connections>{_connection('plant', 'x', 'loop', 'meas')}{_connection('', 'sp', 'loop', 'sp_in')}"
        f"</ssd:Connections></ssd:System>\n"
        '  <ssd:Units><ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit></ssd:Units>\n'
        f"{TAIL}"
    )
    fmus = {f"resources/{n}.fmu": fmu_dir / f"{n}.fmu" for n in ("PidController", "MassSpringDamper")}
    ssp = _archive(tmp_path / "units.ssp", ssd, fmus)
    scenario = load_ssp(ssp)
    assert scenario.components["loop__ctrl"].start == {"setpoint": pytest.approx(0.25, rel=1e-15)}
    r = run_cli("run", str(ssp), "--out", str(tmp_path / "out"), "--no-plot", "--no-progress")
    assert r.returncode == 0, r.stderr
    data = read_results(tmp_path / "out" / "results.csv")
    assert data["loop__ctrl.error"][0] == pytest.approx(0.05, rel=1e-12)
    np.testing.assert_allclose(data["loop__ctrl.error"], 0.25 - 2.0 * data["plant.x"], rtol=0, atol=1e-12)
    assert np.ptp(data["plant.x"]) > 0.05  # the plant moves: the relation is tested on changing values


def _feedthrough_pair(inner: dict[str, str], values: dict[str, object]) -> str:
    """Two Reference FMU Feedthrough instances, a's outputs to b's inputs; ``inner`` holds a transformation
    per connected type."""
    conns = "\n".join(
        _connection("a", f"{kind}_output", "b", f"{kind}_input", inner.get(kind, ""))
        for kind in ("Boolean", "Int32", "Enumeration")
    )
    comps = "".join(
        f'<ssd:Component name="{n}" source="resources/Feedthrough.fmu">{_values(values) if n == "a" else ""}'
        "</ssd:Component>"
        for n in ("a", "b")
    )
    return (
        f'{HEAD}  <ssd:System name="pair"><ssd:Elements>{comps}</ssd:Elements><ssd:Connections>\n{conns}\n'
        f"</ssd:Connections></ssd:System>\n{TAIL}"
    )


MAPS = {
    "Boolean": "<ssc:BooleanMappingTransformation><ssc:MapEntry source='true' target='false'/>"
    "<ssc:MapEntry source='false' target='true'/></ssc:BooleanMappingTransformation>",
    "Int32": "<ssc:IntegerMappingTransformation><ssc:MapEntry source='3' target='7'/>"
    "<ssc:MapEntry source='4' target='9'/></ssc:IntegerMappingTransformation>",
    "Enumeration": "<ssc:EnumerationMappingTransformation><ssc:MapEntry source='Option 1' target='Option 2'/>"
    "</ssc:EnumerationMappingTransformation>",
}


@pytest.mark.thirdparty
@pytest.mark.parametrize(
    ("values", "expected"),
    [
        # Boolean true → false; Int32 3 → 7 (listed); Enumeration "Option 1" (value 1) → "Option 2" (value 2)
        ({"Boolean_input": True, "Int32_input": 3, "Enumeration_input": "Option 1"}, (0.0, 7.0, 2.0)),
        # false → true; 5 is not in the table and passes unchanged; Option 2 is not mapped: the same item
        ({"Boolean_input": False, "Int32_input": 5, "Enumeration_input": "Option 2"}, (1.0, 5.0, 2.0)),
    ],
)
def test_mapping_transformations_on_connections(thirdparty, tmp_path, values, expected):
    """Feedthrough passes each input to its output, so b's outputs show what each connection's table made
    of a's inputs (SSP 1.0 §5.3.3: Boolean, integer and enumeration mapping transformations)."""
    fmus = {"resources/Feedthrough.fmu": thirdparty / "reference-fmus-fmi2/Feedthrough.fmu"}
    ssp = _archive(tmp_path / "maps.ssp", _feedthrough_pair(MAPS, values), fmus)
    r = run_cli("run", str(ssp), "--plan")
    assert r.returncode == 0, r.stderr
    assert "a.Boolean_output -> b.Boolean_input" in r.stdout and "[map True→False, False→True]" in r.stdout
    assert "[map 3→7, 4→9]" in r.stdout and "[map 1→2]" in r.stdout
    r = run_cli("run", str(ssp), "--out", str(tmp_path / "out"), "--no-plot", "--no-progress", "--step", "0.5")
    assert r.returncode == 0, r.stderr
    data = read_results(tmp_path / "out" / "results.csv")
    for kind, want in zip(("Boolean", "Int32", "Enumeration"), expected, strict=True):
        np.testing.assert_array_equal(data[f"b.{kind}_output"], want, err_msg=kind)


@pytest.mark.thirdparty
def test_mapping_transformations_in_a_parameter_mapping(thirdparty, tmp_path):
    """An ``.ssm`` file (SSP 1.0 §5.3.5) maps the parameter set's flag/count/mode onto a's inputs through a
    Boolean, an integer and an enumeration table: flag = true → false, count = 2 → 5, mode = "Option 2" →
    "Option 1" (value 1); the unmapped ``Int32_input`` name of the set would be ignored, it is not bound."""
    ssv = (
        '<?xml version="1.0"?><ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"'
        ' version="1.0" name="p"><ssv:Parameters>'
        '<ssv:Parameter name="flag"><ssv:Boolean value="true"/></ssv:Parameter>'
        '<ssv:Parameter name="count"><ssv:Integer value="2"/></ssv:Parameter>'
        '<ssv:Parameter name="mode"><ssv:Enumeration value="Option 2"/></ssv:Parameter>'
        "</ssv:Parameters></ssv:ParameterSet>"
    )
    ssm = (
        '<?xml version="1.0"?><ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"'
        ' xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0">'
        '<ssm:MappingEntry source="flag" target="Boolean_input"><ssc:BooleanMappingTransformation>'
        '<ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation></ssm:MappingEntry>'
        '<ssm:MappingEntry source="count" target="Int32_input"><ssc:IntegerMappingTransformation>'
        '<ssc:MapEntry source="2" target="5"/></ssc:IntegerMappingTransformation></ssm:MappingEntry>'
        '<ssm:MappingEntry source="mode" target="Enumeration_input"><ssc:EnumerationMappingTransformation>'
        '<ssc:MapEntry source="Option 2" target="Option 1"/></ssc:EnumerationMappingTransformation></ssm:MappingEntry>'
        "</ssm:ParameterMapping>"
    )
    binding = (
        '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/a.ssv">'
        '<ssd:ParameterMapping source="resources/a.ssm"/></ssd:ParameterBinding></ssd:ParameterBindings>'
    )
    ssd = (
        f'{HEAD}  <ssd:System name="one"><ssd:Elements><ssd:Component name="a" source="resources/Feedthrough.fmu">'
        f"{binding}</ssd:Component></ssd:Elements></ssd:System>\n{TAIL}"
    )
    fmus = {"resources/Feedthrough.fmu": thirdparty / "reference-fmus-fmi2/Feedthrough.fmu"}
    ssp = _archive(tmp_path / "ssm.ssp", ssd, fmus, {"resources/a.ssv": ssv, "resources/a.ssm": ssm})
    scenario = load_ssp(ssp)
    assert scenario.components["a"].start == {"Boolean_input": False, "Int32_input": 5, "Enumeration_input": 1}
    r = run_cli("run", str(ssp), "--out", str(tmp_path / "out"), "--no-plot", "--no-progress", "--step", "0.5")
    assert r.returncode == 0, r.stderr
    data = read_results(tmp_path / "out" / "results.csv")
    np.testing.assert_array_equal(data["a.Boolean_output"], 0.0)
    np.testing.assert_array_equal(data["a.Int32_output"], 5.0)
    np.testing.assert_array_equal(data["a.Enumeration_output"], 1.0)


@pytest.mark.thirdparty
@pytest.mark.parametrize(
    ("inner", "message"),
    [
        (  # an item the source's enumeration does not have
            {"Enumeration": MAPS["Enumeration"].replace("'Option 1'", "'Option 9'")},
            "line 9: 'Option 9' is no item of Enumeration_output's enumeration",
        ),
        (  # a Boolean table on an integer connection
            {"Int32": MAPS["Boolean"]},
            "line 8: a boolean transformation on the connection from a.Int32_output, which is Integer",
        ),
        (  # a source value listed twice
            {"Int32": MAPS["Int32"].replace("source='4'", "source='3'")},
            "line 8: the IntegerMappingTransformation maps source '3' twice",
        ),
    ],
)
def test_wrong_mapping_transformations_named_with_file_and_line(thirdparty, tmp_path, inner, message):
    """The SSD of :func:`_feedthrough_pair` has the Boolean connection on line 7, the Int32 one on line 8 and
    the Enumeration one on line 9 (HEAD is lines 1-5, the system and its components line 6)."""
    fmus = {"resources/Feedthrough.fmu": thirdparty / "reference-fmus-fmi2/Feedthrough.fmu"}
    ssp = _archive(tmp_path / "bad.ssp", _feedthrough_pair(inner, {}), fmus)
    with pytest.raises(SspError) as info:
        load_ssp(ssp)
    assert "bad.ssp!SystemStructure.ssd: " + message in str(info.value)


@pytest.mark.thirdparty
@pytest.mark.parametrize(
    ("change", "message"),
    [
        (  # a connection naming a connector the nested system does not declare
            ("sub1.in", "sub1.nope"),
            "system 'top.sub1' has no connector 'nope'",
        ),
        (  # a connection between two of the system's inputs (two sources)
            (_connection("sub1", "out", "g4", "u"), _connection("", "u_top", "sub1", "out")),
            "the connection joins two sources (top.u_top and top.sub1.out)",
        ),
        (  # one input fed twice: g1.u by u_top and by g4.y
            (_connection("sub1", "out", "g4", "u"), _connection("g4", "y", "g1", "u")),
            "g1.u is fed twice",
        ),
        (  # a Boolean value bound to a connector declared Real
            (
                '<ssv:Parameter name="u_top"><ssv:Real value="2.0"/>',
                '<ssv:Parameter name="u_top"><ssv:Boolean value="true"/>',
            ),
            "parameter 'u_top' is a Boolean value, but the connector top.u_top (line 6) is declared Real",
        ),
    ],
)
def test_wrong_connections_through_systems_named_with_file_and_line(thirdparty, tmp_path, change, message):
    old, new = change
    if old == "sub1.in":
        old, new = _connection("sub1", "in", "g1", "y"), _connection("sub1", "nope", "g1", "y")
    ssd = _three_levels()
    assert old in ssd
    fmus = {"resources/Gain.fmu": thirdparty / "openmodelica/Modelica.Blocks.Math.Gain.fmu"}
    ssp = _archive(tmp_path / "bad.ssp", ssd.replace(old, new), fmus)
    r = run_cli("run", str(ssp), "--plan")
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: {ssp}!SystemStructure.ssd: line ") and message in last, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.thirdparty
def test_value_table_in_a_scenario_runs_and_round_trips_through_ssp(thirdparty, tmp_path):
    """A scenario's ``map`` on a connection: Feedthrough a passes 4 and true, the tables make b see −4 and
    false (b passes them on). ``export-ssp`` writes the tables as SSP integer and Boolean mapping
    transformations, and the exported archive runs to the same values."""
    fmu = thirdparty / "reference-fmus-fmi2" / "Feedthrough.fmu"
    scenario = tmp_path / "maps.yaml"
    scenario.write_text(
        f"""name: maps
experiment: {{start: 0.0, stop: 1.0, step: 0.5}}
components:
  a: {{fmu: {fmu}, start: {{Int32_input: 4, Boolean_input: true}}}}
  b: {{fmu: {fmu}}}
connections:
  - {{from: a.Int32_output, to: b.Int32_input, map: [[4, -4], [5, -5]]}}
  - {{from: a.Boolean_output, to: b.Boolean_input, map: [[true, false]]}}
record: [b.Int32_output, b.Boolean_output]
"""
    )
    for source in (scenario, tmp_path / "maps.ssp"):
        if source.suffix == ".ssp":
            r = run_cli("export-ssp", str(scenario), "-o", str(source))
            assert r.returncode == 0, r.stderr
            with zipfile.ZipFile(source) as zf:
                ssd = zf.read("SystemStructure.ssd").decode()
            assert '<ssc:MapEntry source="4" target="-4"/>' in ssd and "IntegerMappingTransformation" in ssd
            assert '<ssc:MapEntry source="true" target="false"/>' in ssd and "BooleanMappingTransformation" in ssd
        out = tmp_path / f"out_{source.suffix[1:]}"
        r = run_cli("run", str(source), "--out", str(out), "--no-plot", "--no-progress")
        assert r.returncode == 0, r.stderr
        data = read_results(out / "results.csv")
        np.testing.assert_array_equal(data["b.Int32_output"], -4.0)
        np.testing.assert_array_equal(data["b.Boolean_output"], 0.0)


@pytest.mark.thirdparty
@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("[[1, true]]", "a map takes Booleans to Booleans or integers to integers, not a mix"),
        ("[[1.5, 2]]", "a map is a list of [source value, target value] pairs of Booleans or of integers"),
        ("[[1, 2], [1, 3]]", "a map lists a source value twice"),
        ("[[true, false]]", "a map of Boolean values on an Integer connection (a.Int32_output)"),
    ],
)
def test_wrong_value_tables_in_a_scenario_named_with_the_line(thirdparty, tmp_path, table, message):
    fmu = thirdparty / "reference-fmus-fmi2" / "Feedthrough.fmu"
    scenario = tmp_path / "bad.yaml"
    scenario.write_text(
        f"name: bad\nexperiment: {{start: 0.0, stop: 1.0, step: 0.5}}\ncomponents:\n  a: {{fmu: {fmu}}}\n"
        f"  b: {{fmu: {fmu}}}\nconnections:\n  - {{from: a.Int32_output, to: b.Int32_input, map: {table}}}\n"
    )
    r = run_cli("run", str(scenario), "--plan")
    assert r.returncode == 2
    assert f"error: {scenario}:7: connections[0]" in r.stderr and message in r.stderr, r.stderr
