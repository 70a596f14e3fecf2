"""The Python module against closed forms (free fall, a spring's period, energy) and its
contracts (arrays, errors, where relative files resolve). Run by ctest (python_tests)
with PYTHONPATH at the build's python/ folder."""
import json
import math
import os
import pathlib

import numpy as np
import pytest

import drape

SOURCE = pathlib.Path(os.environ.get("DRAPE_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


def falling(integrator="verlet", steps=100, dt=0.01):
    return {
        "name": "fall",
        "time": {"dt": dt, "steps": steps, "integrator": integrator},
        "gravity": [0, -9.81, 0],
        "particles": [{"positions": [[0, 10, 0], [2, 0, 1]], "velocities": [[1, 2, 0], [0, 20, -1]],
                       "mass": 1.0, "radius": 0.1}],
    }


def oscillator(integrator, dt, steps, k=100.0, m=1.0):
    """A mass on an undamped spring to a pinned anchor, stretched 0.5 m: omega = sqrt(k/m)."""
    return {
        "time": {"dt": dt, "steps": steps, "integrator": integrator},
        "gravity": [0, 0, 0],
        "particles": [{"positions": [[0, 0, 0]], "mass": 1.0, "radius": 0, "pinned": True},
                      {"positions": [[1.5, 0, 0]], "mass": m, "radius": 0}],
        "springs": [{"a": 0, "b": 1, "stiffness": k, "rest_length": 1.0}],
    }


def test_free_fall_matches_the_closed_form_with_velocity_verlet():
    sim = drape.Simulation(falling(), backend="cpu", precision="float64")
    sim.run()
    assert sim.done and sim.step_index == 100
    assert sim.time == pytest.approx(1.0, abs=1e-12)
    p = sim.particles()
    assert p.ids.dtype == np.int64 and list(p.ids) == [0, 1]
    assert p.positions.shape == (2, 3) and p.positions.dtype == np.float64
    x0 = np.array([[0, 10, 0], [2, 0, 1]], float)
    v0 = np.array([[1, 2, 0], [0, 20, -1]], float)
    g = np.array([0, -9.81, 0])
    np.testing.assert_allclose(p.positions, x0 + v0 + 0.5 * g, atol=1e-9)
    np.testing.assert_allclose(p.velocities, v0 + g, atol=1e-9)


def test_explicit_euler_free_fall_error_is_k_over_2_dt2_g():
    k, dt = 50, 0.02
    sim = drape.Simulation(falling("explicit_euler", k, dt), backend="cpu")
    sim.run()
    exact = 10 + 2 * k * dt - 0.5 * 9.81 * (k * dt) ** 2
    assert sim.particles().positions[0, 1] - exact == pytest.approx(k / 2 * dt * dt * 9.81, rel=1e-9)


def test_a_springs_period_is_2_pi_sqrt_m_over_k():
    k, m, dt = 100.0, 2.0, 1e-3
    sim = drape.Simulation(oscillator("rk4", dt, 3000, k, m), backend="cpu")
    crossings, last = [], sim.particles().positions[1, 0] - 1.0
    while not sim.done:
        sim.advance()
        x = sim.particles().positions[1, 0] - 1.0
        if last > 0 >= x:  # downward through the rest length: once a period
            crossings.append(sim.time - dt * x / (x - last))
        last = x
    assert len(crossings) >= 3
    period = np.diff(crossings).mean()
    assert period == pytest.approx(2 * math.pi * math.sqrt(m / k), rel=1e-5)


def test_verlet_keeps_the_oscillators_energy():
    sim = drape.Simulation(oscillator("verlet", 1e-3, 2000), backend="cpu")
    energy0 = 0.5 * 100.0 * 0.5 ** 2
    record = sim.stats()
    assert record["kinetic_energy"] + record["potential_energy"] == pytest.approx(energy0, rel=1e-12)
    worst = 0.0
    while not sim.done:
        sim.step(100)
        r = sim.stats()
        worst = max(worst, abs(r["kinetic_energy"] + r["potential_energy"] - energy0) / energy0)
    assert worst < 1e-4  # (omega dt)^2 / 8 is 1.25e-5
    assert sim.stats()["step"] == 2000


def test_stats_has_the_stats_json_keys():
    record = drape.Simulation(falling(), backend="cpu").stats()
    for key in ["step", "time", "dt", "kinetic_energy", "potential_energy", "momentum", "max_speed",
                "particles", "force_evaluations", "stage_seconds"]:
        assert key in record
    assert record["particles"] == 2 and len(record["momentum"]) == 3


def test_adaptive_runs_add_rejected_steps_as_stats_json_does():
    fixed = drape.Simulation(oscillator("dopri5", 0.01, 50), backend="cpu")
    scene = oscillator("dopri5", 0.01, 50)
    scene["time"] = {"dt": 0.01, "duration": 0.5, "integrator": "dopri5", "adaptive": {"tolerance": 1e-3}}
    adaptive = drape.Simulation(scene, backend="cpu")
    adaptive.run()
    fixed.run()
    record = adaptive.stats()
    assert set(record) == set(fixed.stats()) | {"rejected_steps"}
    assert 0 <= record["rejected_steps"] <= record["step"]


def test_fluid_runs_add_the_density_error_and_pressure_iterations(tmp_path):
    block = {"min": [0, 0, 0], "max": [0.12, 0.12, 0.12]}
    scene = {"time": {"dt": 0.002, "steps": 20}, "gravity": [0, -9.81, 0],
             "fluids": [{"block": block, "spacing": 0.02}],
             "fluid": {"model": "pbf", "max_density_error": 0.001, "max_iterations": 50},
             "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0]}]}
    sim = drape.Simulation(scene, backend="cpu", precision="float64")
    sim.run()
    record = sim.stats()
    assert set(record["density_error"]) == {"average", "max"}
    assert 0 <= record["density_error"]["average"] <= record["density_error"]["max"]
    assert record["density_error"]["max"] < 0.05  # the projection held the block together
    assert 1 <= record["pressure_iterations"] <= 20 * 50  # some steps need none at rest density
    assert "density_error" not in drape.Simulation(falling(), backend="cpu").stats()


def test_float32_is_chosen_and_float32_accurate():
    sim = drape.Simulation(falling(), backend="cpu", precision="float32")
    assert sim.precision == "float32"
    sim.run()
    assert sim.particles().positions[0, 1] == pytest.approx(10 + 2 - 9.81 / 2, abs=1e-4)


def test_external_forces_and_writes_take_numpy_arrays():
    sim = drape.Simulation(falling(steps=10), backend="cpu")
    sim.set_external_forces(np.array([1]), np.array([[0.0, 9.81, 0.0]]))  # its weight: particle 1 coasts
    sim.set_positions([0], [[5.0, 5.0, 5.0]])
    sim.set_velocities(np.array([0], dtype=np.int32), np.zeros((1, 3)))
    sim.run()
    p = sim.particles()
    np.testing.assert_allclose(p.positions[1], [2, 0 + 20 * 0.1, 1 - 0.1], atol=1e-12)
    assert p.positions[0, 0] == 5.0 and p.positions[0, 1] < 5.0
    with pytest.raises(drape.Error, match="one row per id"):
        sim.set_positions([0, 1], [[0, 0, 0]])


def test_dict_text_and_path_give_the_same_run(tmp_path):
    path = tmp_path / "fall.json"
    path.write_text(json.dumps(falling()))
    results = []
    for scene in (falling(), json.dumps(falling()), str(path), path):
        sim = drape.Simulation(scene, backend="cpu")
        sim.run()
        results.append(sim.particles().positions)
    for r in results[1:]:
        np.testing.assert_array_equal(r, results[0])


def test_scene_errors_carry_the_clis_message_and_code():
    scene = falling()
    scene["time"]["dt"] = -0.01
    with pytest.raises(drape.SceneError, match=r"time\.dt: must be > 0, got -0.01") as error:
        drape.Simulation(scene)
    assert error.value.code == 2 and isinstance(error.value, drape.Error)
    with pytest.raises(drape.SceneError, match="did you mean"):
        drape.validate({"time": {"dt": 0.01, "stpes": 1}})
    with pytest.raises(drape.SceneError, match="unknown value \"abacus\""):
        drape.Simulation(falling(), backend="abacus")
    with pytest.raises(drape.SceneError, match="cannot be written as JSON"):
        drape.Simulation({"time": {"dt": float("nan"), "steps": 1}})


def test_an_unstable_run_raises_unstable_error():
    sim = drape.Simulation(oscillator("explicit_euler", 0.01, 1000, k=1e8), backend="cpu")
    with pytest.raises(drape.UnstableError) as error:
        sim.run()
    assert error.value.code == 3 and "step" in str(error.value)


def test_advancing_a_finished_run_is_an_error():
    sim = drape.Simulation(falling(steps=2), backend="cpu")
    assert sim.run() == 2
    with pytest.raises(drape.Error, match="already finished"):
        sim.advance()


def test_relative_files_resolve_against_the_scene_file_or_the_working_directory(tmp_path, monkeypatch):
    scene = SOURCE / "scenes" / "fold.json"  # names its mesh fold.obj, beside it
    monkeypatch.chdir(tmp_path)
    assert len(drape.Simulation(scene, backend="cpu").particles()) > 0
    with pytest.raises(drape.SceneError, match="cannot open mesh file"):
        drape.Simulation(scene.read_text(), backend="cpu")
    monkeypatch.chdir(scene.parent)
    assert len(drape.Simulation(scene.read_text(), backend="cpu").particles()) > 0


def test_version_and_warnings():
    assert drape.__version__.count(".") == 2
    assert drape.scene_warnings(falling()) == []


def test_the_example_in_docs_python_md_runs(capsys):
    text = (SOURCE / "docs" / "python.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    assert '"duration": 2.0' in code
    exec(compile(code.replace('"duration": 2.0', '"duration": 0.05'), "docs/python.md", "exec"), {})
    assert "kinetic_energy" in capsys.readouterr().out
