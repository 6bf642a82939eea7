"""Binding a scenario to model descriptions (biouuv.cosim.binding) on synthetic descriptions: what the bound
system holds (converted values, unit factors, expanded signals, events) and the errors (exit 2) it raises."""

from __future__ import annotations

import pytest
from synthetic import Description, bound, variable

from biouuv.scenario import ScenarioError

M = ((1, 0, 0, 0, 0, 0, 0, 0), 1.0, 0.0)  # SI exponents (m, kg, s, …), factor, offset of the metre
MM = ((1, 0, 0, 0, 0, 0, 0, 0), 1e-3, 0.0)


def _descriptions() -> dict[str, Description]:
    plant = Description.of(
        "plant",
        variable("m", "parameter", 1, start=1.0, unit="kg", minimum=0.0),
        variable("F", "input", 2, start=0.0, unit="N"),
        *(variable(f"q[{i}]", "output", 2 + i, unit="m", unit_base=M) for i in (1, 2, 3)),
        variable("mode", "parameter", 9, type="Integer", start=0, maximum=3),
        variable("name", "parameter", 10, type="String", start="", variability="tunable"),
        variable("gain", "parameter", 11, start=1.0, variability="tunable"),
    )
    sensor = Description.of(
        "sensor",
        *(variable(f"q[{i}]", "input", i, start=0.0, unit="mm", unit_base=MM) for i in (1, 2, 3)),
        variable("x", "input", 4, unit="mm", unit_base=MM),  # no start value
        *(variable(f"y[{i}]", "output", 10 + i, unit="mm", unit_base=MM) for i in (1, 2, 3)),
    )
    return {"plant": plant, "sensor": sensor}


SCENARIO = """\
name: b
experiment: {stop: 1.0, step: 0.01}
components:
  plant:
    fmu: X
    parameters: {m: {value: 500, unit: g}, mode: 2, name: tail}
  sensor: {fmu: X, start: {x: {value: 0.5, unit: m}}}
connections:
  - plant.q[*] -> sensor.q[*]
record:
  - sensor.y[*]
events:
  - {time: 0.5, set: {plant.gain: 2}}
  - {time: 0.2, bias: {plant.F: 1}}
checks:
  - {name: track, signal: "sensor.y[*]", reference: "plant.q[*]", max_abs_error: 1.0}
"""


def test_a_bound_system_holds_converted_values_factors_and_expanded_signals(tmp_path):
    system = bound(tmp_path, SCENARIO, _descriptions())
    assert system.components["plant"].values == {"m": 0.5, "mode": 2, "name": "tail"}  # 500 g in kg
    assert system.components["sensor"].values == {"x": 500.0}  # 0.5 m in mm
    assert [str(c) for c in system.connections] == [f"plant.q[{i}] -> sensor.q[{i}]" for i in (1, 2, 3)]
    assert all(c.factor == pytest.approx(1000.0) and c.offset == 0.0 for c in system.connections)
    assert [c.name for c in system.checks] == ["track[1]", "track[2]", "track[3]"]
    assert [c.reference for c in system.checks] == ["plant.q[1]", "plant.q[2]", "plant.q[3]"]
    # recorded: the record list, then what the checks need
    assert system.record == [*(f"sensor.y[{i}]" for i in (1, 2, 3)), *(f"plant.q[{i}]" for i in (1, 2, 3))]
    assert [(e.time, e.action) for e in system.events] == [(0.2, "bias"), (0.5, "set")]  # in time order
    assert system.events[1].targets[0].value == 2.0 and isinstance(system.events[1].targets[0].value, float)
    assert system.plan.order == ["plant", "sensor"] and system.experiment.n_steps == 100


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("mode: 2", "mode: 7", "mode = 7 is above its maximum 3"),
        ("mode: 2", "mode: 2.5", "mode is Integer; 2.5 (float) is not a valid value"),
        ("{value: 500, unit: g}", "{value: 500, unit: s}", "unit mismatch: 's' cannot be converted to m's unit 'kg'"),
        ("name: tail", "name: tail, nope: 1", "component 'plant' (plant.fmu) has no parameter 'nope'"),
        ("mode: 2,", "F: 2.0, mode: 2,", "'F' is not a parameter but an input — give inputs' initial values under"),
        ("start: {x: {value: 0.5, unit: m}}", "start: {}", "input sensor.x is not connected and has no start value"),
        ("set: {plant.gain: 2}", "set: {plant.m: 2}", "plant.m is a fixed parameter (only tunable ones change"),
        ("bias: {plant.F: 1}", "bias: {plant.name: 1}", "plant.name is String: only Real variables take a bias"),
        ("  - sensor.y[*]", "  - sensor.z[*]", "'sensor.z[*]' matches no variable"),
        ("plant.q[*] -> sensor.q[*]", "plant.q[*] -> sensor.x", "use [*] on both ends of a connection, or on neither"),
    ],
)
def test_binding_errors_name_the_line_key_and_cause(tmp_path, old, new, message):
    assert old in SCENARIO
    with pytest.raises(ScenarioError) as error:
        bound(tmp_path, SCENARIO.replace(old, new), _descriptions())
    assert message in str(error.value)
    assert str(tmp_path / "synthetic.yaml") in str(error.value) and error.value.line


def test_command_line_overrides_follow_the_scenario_s_rules(tmp_path):
    descriptions = _descriptions()
    assert bound(tmp_path, SCENARIO, descriptions, step=0.02).experiment.n_steps == 50
    with pytest.raises(ScenarioError, match=r"--step: the step must be positive"):
        bound(tmp_path, SCENARIO, descriptions, step=-1.0)
    with pytest.raises(ScenarioError, match=r"--algorithm: unknown algorithm 'gauss'"):
        bound(tmp_path, SCENARIO, descriptions, algorithm="gauss")
    text = SCENARIO.replace("step: 0.01}", "step: 0.01, record_interval: 0.05}")
    assert bound(tmp_path, text, descriptions).experiment.record_every == 5
    with pytest.raises(ScenarioError, match=r"experiment.record_interval: 0.05 s is not a whole multiple of the step"):
        bound(tmp_path, text, descriptions, step=0.02)  # rounding it silently would record every 0.04 s


def test_retrying_a_discarded_step_needs_fmu_state(tmp_path):
    descriptions = _descriptions()
    descriptions["sensor"].can_get_set_state = False
    text = SCENARIO.replace("sensor: {fmu: X,", "sensor: {fmu: X, retry_on_discard: 2,")
    with pytest.raises(ScenarioError, match="cannot get and set its FMU state"):
        bound(tmp_path, text, descriptions)


def test_an_enumeration_value_is_one_of_its_items(tmp_path):
    """An Enumeration parameter of type items 1 ('low'), 5 ('high'): 5 and 'low' bind (the name to its value),
    3 is refused naming the variable, the value and the allowed items, at the scenario's line."""
    import dataclasses

    level = dataclasses.replace(
        variable("level", "parameter", 1, type="Integer", start=1),
        fmi_type="Enumeration",
        items=(("low", 1), ("high", 5)),
    )
    descriptions = {"e": Description.of("e", level)}
    head = "name: e\nexperiment: {stop: 1.0, step: 0.1}\ncomponents:\n  e:\n    fmu: X\n"
    assert bound(tmp_path, head + "    parameters: {level: 5}\n", descriptions).components["e"].values == {"level": 5}
    assert bound(tmp_path, head + "    parameters: {level: low}\n", descriptions).components["e"].values == {"level": 1}
    with pytest.raises(ScenarioError) as caught:
        bound(tmp_path, head + "    parameters: {level: 3}\n", descriptions)
    text = str(caught.value)
    assert "level is Enumeration: 3 is not one of the items its type declares: 1 ('low'), 5 ('high')" in text
    assert "synthetic.yaml:6" in text and "components.e.parameters.level" in text
