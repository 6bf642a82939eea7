"""The NRL FMUs on their own (fmpy): clean model descriptions, exact state round trips, the stroke latch of
PectoralFin, the stroke averaging of DepthController, and runs without this repository."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import zipfile

import control
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from biouuv.components.nrl.fins import fin_pair_load
from biouuv.components.nrl.linearise import paper_loop
from biouuv.components.nrl.paper_plant import PAPER_LOOP, PAPER_TF_GAIN, PAPER_TF_POLES, PAPER_TF_ZEROS
from biouuv.components.nrl.parameters import PARAMETER_SETS, parameter_set
from biouuv.components.nrl.trim import find_trim, hover_bias, linearise_dive_plane
from biouuv.validate import validate

NRL_FMUS = ("VehicleBody", "PectoralFin", "DepthController", "LinearDivePlane", "PaperDivePlane")
P = parameter_set("identified")
H = 0.01


class Fmu:
    """An fmpy FMU2Slave opened with parameters/start values, with name-based get/set."""

    def __init__(self, fmu_dir, name, **start):
        path = fmu_dir / f"{name}.fmu"
        md = read_model_description(str(path))
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=extract(str(path)),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        for key, value in start.items():
            self.set(key, value)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        var = self.vars[name]
        if var.type == "String":
            self.fmu.setString([var.valueReference], [value])
        elif var.type == "Boolean":
            self.fmu.setBoolean([var.valueReference], [value])
        else:
            self.fmu.setReal([var.valueReference], [float(value)])

    def get(self, *names):
        return self.fmu.getReal([self.vars[n].valueReference for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.mark.parametrize("name", NRL_FMUS)
def test_fmus_validate_clean(fmu_dir, name):
    path = fmu_dir / f"{name}.fmu"
    assert validate_fmu(str(path)) == []
    problems, _ = validate(path)
    assert problems == []


def test_every_nrl_fmu_takes_the_parameter_set_and_biouuv_info_shows_it(fmu_dir):
    for name in NRL_FMUS:
        md = read_model_description(str(fmu_dir / f"{name}.fmu"))
        var = {v.name: v for v in md.modelVariables}["parameter_set"]
        assert var.causality == "parameter" and var.type == "String" and var.start == "identified"
        out = subprocess.run(
            [sys.executable, "-m", "biouuv", "info", str(fmu_dir / f"{name}.fmu")],
            capture_output=True,
            text=True,
            check=False,
        )
        assert out.returncode == 0 and "parameter_set" in out.stdout and "'identified'" in out.stdout
    # a name outside the sets is refused at initialisation, naming the variable
    with pytest.raises(FMICallException):
        Fmu(fmu_dir, "VehicleBody", parameter_set="tuned")


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_parameter_set_reaches_every_fmu(fmu_dir, name):
    """The trim speed differs between the sets (k_T), the controller's start δ is the set's trim δ."""
    params = parameter_set(name)
    trim = find_trim(params)
    body = Fmu(fmu_dir, "VehicleBody", parameter_set=name, mode="dive_plane", start_at_trim=True)
    lin = Fmu(fmu_dir, "LinearDivePlane", parameter_set=name)
    ctrl = Fmu(fmu_dir, "DepthController", parameter_set=name)
    fins = Fmu(fmu_dir, "PectoralFin", parameter_set=name, mode="mean", delta_left=0.5, delta_right=0.5)
    assert body.get("u") == pytest.approx([trim["u"]], rel=1e-12) and lin.get("u") == pytest.approx([trim["u"]])
    assert ctrl.get("delta") == pytest.approx([trim["delta"]], abs=1e-12)
    assert fins.get("thrust_mean") == pytest.approx([0.12 * params.fins.thrust_scale], rel=1e-12)
    for f in (body, lin, ctrl, fins):
        f.close()


def test_model_descriptions_declare_units_ranges_and_feedthrough(fmu_dir):
    md = {n: read_model_description(str(fmu_dir / f"{n}.fmu")) for n in NRL_FMUS}
    body = {v.name: v for v in md["VehicleBody"].modelVariables}
    assert body["tau[1]"].unit == "N" and body["tau[5]"].unit == "N.m" and body["q"].unit == "rad/s"
    assert float(body["substep"].min) == pytest.approx(1e-6) and body["mode"].start == "6dof"
    # the body's outputs are states: no input feeds through (no false algebraic loop through the fins)
    assert all(u.dependencies == [] for u in md["VehicleBody"].outputs)
    assert all(u.dependencies == [] for u in md["LinearDivePlane"].outputs)
    assert all(u.dependencies == [] for u in md["DepthController"].outputs)
    assert all(u.dependencies == [] for u in md["PaperDivePlane"].outputs)
    # the fin loads depend on the δ inputs (at a stroke start the new command latches at once); phase not
    fins = {u.variable.name: {d.name for d in u.dependencies} for u in md["PectoralFin"].outputs}
    assert fins["tau[3]"] == {"delta_left", "delta_right"} and fins["phase"] == set()
    fin_vars = {v.name: v for v in md["PectoralFin"].modelVariables}
    assert float(fin_vars["delta_left"].max) == 1.0 and float(fin_vars["delta_left"].min) == 0.0
    with zipfile.ZipFile(fmu_dir / "PectoralFin.fmu") as archive:
        csv = [n for n in archive.namelist() if n.endswith("components/nrl/data/fin_force_history.csv")]
        assert len(csv) == 1 and b"SYNTHETIC" in archive.read(csv[0])


def _drive_body(fmu, n0, n):
    out = []
    for i in range(n0, n0 + n):
        fmu.set("tau[1]", 0.12 + 0.05 * math.sin(0.3 * i))
        fmu.set("tau[3]", -0.33 + 0.1 * math.sin(0.11 * i))
        fmu.set("tau[5]", 0.01 * math.cos(0.2 * i))
        fmu.set("tau[6]", 0.002 * math.sin(0.07 * i))
        fmu.fmu.doStep(i * H, H)
        out.append(tuple(fmu.get("x", "y", "depth", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")))
    return out


@pytest.mark.parametrize("mode", ["6dof", "dive_plane"])
def test_vehicle_body_state_round_trip_reproduces_the_trajectory(fmu_dir, mode):
    a = Fmu(fmu_dir, "VehicleBody", mode=mode, start_at_trim=True, depth0=2.0)
    _drive_body(a, 0, 40)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    first = _drive_body(a, 40, 60)
    a.fmu.setFMUstate(state)
    assert _drive_body(a, 40, 60) == first  # bit for bit
    b = Fmu(fmu_dir, "VehicleBody", mode=mode, u0=0.5)  # another instance in another state
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    assert _drive_body(b, 40, 60) == first
    assert first[-1] != first[0]  # it moved
    a.fmu.freeFMUstate(state)
    a.close()
    b.close()


def test_fin_and_controller_hidden_state_round_trips(fmu_dir):
    fins = Fmu(fmu_dir, "PectoralFin", mode="time_history")
    ctrl = Fmu(fmu_dir, "DepthController")

    def run(n0, n):
        out = []
        for i in range(n0, n0 + n):
            t = i * H
            ctrl.set("depth", 0.5 + 0.03 * math.sin(0.7 * t))
            ctrl.set("q", 0.01 * math.cos(0.5 * t))
            ctrl.set("depth_ref", 0.5)
            ctrl.fmu.doStep(t, H)
            (delta,) = ctrl.get("delta")
            fins.set("delta_left", delta)
            fins.set("delta_right", 1.0 - delta)
            fins.fmu.doStep(t, H)
            out.append((delta, *fins.get("tau[1]", "tau[3]", "tau[4]", "delta_left_latched", "phase")))
        return out

    run(0, 173)  # mid-stroke and mid-sample
    states = (fins.fmu.getFMUstate(), ctrl.fmu.getFMUstate())
    first = run(173, 250)
    fins.fmu.setFMUstate(states[0])
    ctrl.fmu.setFMUstate(states[1])
    assert run(173, 250) == first
    assert len({row[4] for row in first}) > 2  # the latch moved
    fins.close()
    ctrl.close()


def test_pectoral_fin_latches_the_command_per_stroke(fmu_dir):
    # the estimated set has no actuation lag: the force follows the latched δ at once (the lag: the next test)
    fins = Fmu(fmu_dir, "PectoralFin", parameter_set="estimated", mode="mean", delta_left=0.2, delta_right=0.2)
    assert fins.get("delta_left_latched") == [0.2]  # the first stroke takes the command at its start
    t = 0.0
    for _ in range(20):  # to t = 0.2 s
        fins.fmu.doStep(t, H)
        t += H
    fins.set("delta_left", 0.9)  # mid-stroke: waits for the stroke starting at 0.5 s
    for _ in range(29):  # to t = 0.49 s
        fins.fmu.doStep(t, H)
        t += H
        assert fins.get("delta_left_latched") == [0.2]
    fins.fmu.doStep(t, H)  # reaches the boundary t = 0.5 s
    tau = fins.get(*(f"tau[{i}]" for i in range(1, 7)))
    assert fins.get("delta_left_latched", "delta_right_latched") == [0.9, 0.2]
    assert np.allclose(tau, fin_pair_load(0.9, 0.2, 0.0, parameter_set("estimated"), "mean"), rtol=1e-12, atol=1e-15)
    # at a stroke start the outputs follow the input set at that instant (declared feedthrough) ...
    fins.set("delta_right", 0.7)
    assert fins.get("delta_right_latched") == [0.7]
    fins.fmu.doStep(0.5, H)
    fins.set("delta_right", 0.1)  # ... and once the stroke has begun, not any more
    assert fins.get("delta_right_latched") == [0.7]
    fins.close()


def test_pectoral_fin_actuation_lag(fmu_dir):
    """Identified set: the stroke starting at 0.5 s latches the new command, the force follows it 0.1655 s later
    (at the first communication point at or after the lag's end)."""
    fins = Fmu(fmu_dir, "PectoralFin", mode="mean", delta_left=0.2, delta_right=0.2)
    t, applied = 0.0, []
    for _ in range(100):
        if abs(t - 0.3) < 1e-9:
            fins.set("delta_left", 0.9)
            fins.set("delta_right", 0.9)
        fins.fmu.doStep(t, H)
        t += H
        applied.append((round(t, 6), *fins.get("delta_left_latched", "delta_left_applied", "lift_mean")))
    latched = {tt: (lat, app, lift) for tt, lat, app, lift in applied}
    assert latched[0.5][:2] == (0.9, 0.2) and latched[0.66][1] == 0.2 and latched[0.67][1] == 0.9
    assert latched[0.67][2] == pytest.approx(0.1914 + 0.2742 * 0.9, rel=1e-12)
    fins.close()


def test_depth_controller_samples_whole_strokes_and_holds(fmu_dir):
    ctrl = Fmu(fmu_dir, "DepthController", kp=2.0, ki=0.0, kd=0.0, kq=0.0, sampling="mean")
    deltas, avgs = [], []
    for i in range(300):
        t = i * H
        # 2 Hz fin ripple on a constant depth: the 1 s means see none of it
        ctrl.set("depth", 1.0 + 0.2 * math.sin(4 * math.pi * t + 0.4) + 0.05 * math.sin(8 * math.pi * t))
        ctrl.set("depth_ref", 1.1)
        ctrl.fmu.doStep(t, H)
        d, z = ctrl.get("delta", "depth_avg")
        deltas.append(d)
        avgs.append(z)
    d = np.array(deltas)
    # held between samples; updated at t = 1, 2, 3 s only
    changes = np.flatnonzero(np.abs(np.diff(d)) > 0) + 1
    assert list(changes) in ([99], [99, 199], [99, 199, 299])
    assert avgs[99] == pytest.approx(1.0, abs=1e-12)
    # the output starts at delta_init, by default the parameter set's level-flight trim δ (0.5: the budget trims
    # it level at the hover bias); with Ki = 0 there is no integral to preset, so after the first sample
    # δ = δ0 - Kp e with the hover bias δ0 and e = 0.1 m (too shallow → less lift)
    assert d[0] == pytest.approx(find_trim(P)["delta"], abs=1e-12)
    assert d[150] == pytest.approx(hover_bias(P) - 2.0 * 0.1, abs=1e-12)


def test_depth_controller_instant_sampling_takes_the_value_at_the_sample(fmu_dir):
    ctrl = Fmu(fmu_dir, "DepthController", kp=2.0, ki=0.0, kd=0.0, kq=0.0)  # sampling "instant" by default
    for i in range(100):
        t = i * H
        ctrl.set("depth", 1.0 + 0.2 * math.sin(4 * math.pi * (t + H) + 0.4))  # the value at the step's end
        ctrl.set("depth_ref", 1.1)
        ctrl.fmu.doStep(t, H)
    (z, d) = ctrl.get("depth_avg", "delta")
    assert z == pytest.approx(1.0 + 0.2 * math.sin(4 * math.pi * 1.0 + 0.4), abs=1e-12)
    assert d == pytest.approx(hover_bias(P) - 2.0 * (1.1 - z), abs=1e-12)
    ctrl.close()


def test_depth_controller_rejects_a_sample_time_that_is_not_whole_strokes(fmu_dir):
    # 0.75 s = 1.5 strokes at 2 Hz: the averages would alias the ripple. A failed initialisation is fatal
    # for a pythonfmu instance (it frees itself), so there is nothing to free afterwards.
    with pytest.raises(FMICallException):
        Fmu(fmu_dir, "DepthController", ts=0.75)


def test_linear_dive_plane_holds_trim_and_matches_the_linear_model(fmu_dir):
    lin = linearise_dive_plane(P)
    trim = find_trim(P)
    fmu = Fmu(fmu_dir, "LinearDivePlane", depth0=1.5)
    assert fmu.get("u", "theta", "depth") == pytest.approx([trim["u"], trim["theta"], 1.5], abs=1e-15)
    tau = lin["tau0"] + np.array([0.01, -0.02, 0.001])
    for k, i in enumerate((1, 3, 5)):
        fmu.set(f"tau[{i}]", tau[k])
    for i in range(100):
        fmu.fmu.doStep(i * H, H)
    # reference: the same linear ODE by a fine RK4 (1 ms), from the same start
    x = lin["x0"] + np.array([0, 1.5, 0, 0, 0, 0])

    def f(x):
        return lin["A"] @ (x - lin["x0"]) + lin["B_tau"] @ (tau - lin["tau0"]) + lin["E"]

    for _ in range(1000):
        k1 = f(x)
        k2 = f(x + 5e-4 * k1)
        k3 = f(x + 5e-4 * k2)
        k4 = f(x + 1e-3 * k3)
        x = x + 1e-3 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert fmu.get("x", "z", "theta", "u", "w", "q") == pytest.approx(list(x), rel=1e-9, abs=1e-12)
    fmu.close()


def test_fmus_run_without_the_repository_or_python_control(fmu_dir, tmp_path):
    """Everything the NRL FMUs import is bundled (the CSV too, found beside the wrapper), and none of them
    needs python-control (their requirements are numpy and scipy)."""
    tau0 = linearise_dive_plane(P)["tau0"]
    trim_load = {f"tau[{i}]": float(v) for i, v in zip((1, 3, 5), tau0, strict=True)}
    script = textwrap.dedent(
        f"""
        import sys, importlib.abc
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("biouuv", "control"):
                    raise ImportError(name + " must not be imported by an FMU")
        sys.meta_path.insert(0, Block())
        from fmpy import simulate_fmu
        d = {str(fmu_dir)!r}
        fins = simulate_fmu(d + "/PectoralFin.fmu", stop_time=1.0, step_size=0.01, output_interval=0.01,
                            start_values={{"mode": "time_history", "delta_left": 1.0, "delta_right": 1.0}})
        body = simulate_fmu(d + "/VehicleBody.fmu", stop_time=1.0, step_size=0.01, output_interval=0.1,
                            start_values={{"start_at_trim": True, **{trim_load!r}}})
        lin = simulate_fmu(d + "/LinearDivePlane.fmu", stop_time=1.0, step_size=0.01, output_interval=0.1,
                           start_values={trim_load!r})
        ctrl = simulate_fmu(d + "/DepthController.fmu", stop_time=2.0, step_size=0.01, output_interval=0.1,
                            start_values={{"depth_ref": 1.0}})
        paper = simulate_fmu(d + "/PaperDivePlane.fmu", stop_time=2.0, step_size=0.01, output_interval=0.1,
                             start_values={{"delta": 0.4}})
        print(max(fins["thrust"]) - min(fins["thrust"]), body["u"][-1], lin["u"][-1], ctrl["delta"][-1],
              paper["depth"][-1])
        """
    )
    out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    ripple, u_body, u_lin, delta, depth = map(float, out.stdout.split())
    trim = find_trim(P)
    assert ripple == pytest.approx(0.6 * P.fins.thrust_scale, rel=0.02)  # thrust p2p at δ = 1: k_T (0.3 + 0.2 + 0.1) N
    # held at trim by the trim load (the mean fin load at the hover bias)
    assert u_body == pytest.approx(trim["u"], rel=1e-9) and u_lin == pytest.approx(trim["u"], rel=1e-12)
    assert delta == pytest.approx(hover_bias(P) - PAPER_LOOP["kp"] * 1.0, abs=1e-12)  # 1 m too shallow: less lift
    # eq. 6.3 under δ held at 0.4 from the start (the lag's window before t = 0 takes the first value): the unit
    # step response of the printed transfer function at its second sample, times u = δ0 - δ (python-control)
    eq_6_3 = control.tf(PAPER_TF_GAIN * np.poly(PAPER_TF_ZEROS), np.poly(PAPER_TF_POLES), 1.0)
    step = np.squeeze(control.step_response(eq_6_3, T=np.arange(3.0)).outputs)
    assert depth == pytest.approx((hover_bias(P) - 0.4) * step[2], rel=1e-9)


def test_fin_table_is_found_in_each_instances_own_resources(fmu_dir):
    """Two PectoralFin instances extracted to different folders in one process, the first folder deleted
    before the second loads: the CSV is read from each instance's own resources, not the shared module's
    ``__file__`` (slave.resource_path)."""
    import shutil

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = str(fmu_dir / "PectoralFin.fmu")
    thrusts = []
    for k in range(2):
        md = read_model_description(path)
        folder = extract(path)
        fmu = FMU2Slave(
            guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"fin{k}"
        )
        refs = {v.name: v.valueReference for v in md.modelVariables}
        fmu.instantiate()
        fmu.setString([refs["mode"]], ["time_history"])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.01)
        thrusts.append(fmu.getReal([refs["thrust"]])[0])
        fmu.terminate()
        fmu.freeInstance()
        shutil.rmtree(folder)
    assert thrusts[0] == thrusts[1] and thrusts[0] > 0


def test_paper_dive_plane_closes_the_papers_loop_like_the_transfer_functions(fmu_dir):
    """PaperDivePlane + DepthController (kq = 0: K_q is inside eq. 6.3), stepped by hand at 0.01 s: the depth at
    the samples equals the unit step of the closed loop eq. 6.3 × PI × lag computed by python-control (tf
    algebra, no time stepping), one sample later (the controller's first sample is at 1 s)."""
    plant = Fmu(fmu_dir, "PaperDivePlane")
    ctrl = Fmu(fmu_dir, "DepthController", kq=0.0)
    ctrl.set("depth_ref", 1.0)
    depths = []
    for i in range(3000):
        t = i * H
        plant.fmu.doStep(t, H)
        ctrl.set("depth", plant.get("depth")[0])
        ctrl.fmu.doStep(t, H)
        plant.set("delta", ctrl.get("delta")[0])
        if (i + 1) % 100 == 0:
            depths.append(plant.get("depth")[0])
    loop = paper_loop(PAPER_LOOP["kp"], PAPER_LOOP["ki"], PAPER_LOOP["lag"])
    y = np.squeeze(control.step_response(control.feedback(loop, 1), T=np.arange(30.0)).outputs)
    assert np.allclose(depths[:29], y[:29], atol=1e-9)  # depths[k] is at t = k + 1 s
    assert max(depths) == pytest.approx(1.1738, abs=1e-4)  # regression guard (next to the test above): 17.4 %
    plant.close()
    ctrl.close()


def test_paper_dive_plane_refuses_steps_across_its_samples(fmu_dir):
    plant = Fmu(fmu_dir, "PaperDivePlane")
    plant.fmu.doStep(0.0, 0.6)
    with pytest.raises(FMICallException):
        plant.fmu.doStep(0.6, 0.6)  # crosses the sample at t = 1 s
