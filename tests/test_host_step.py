"""A host that steps at a fixed step of its own (fmuCheck at its default step, Simulink, Dymola).

A Line or a Volume first stepped at a constant step other than its own, shorter or longer, fits
itself to it before it has advanced, exactly as if ``time_step`` (and the line's sections) had
been set to it, and says so once; a later step of another size, or a step longer than the line's
wave travel time, is refused with the message it gives today. Through the built FMUs, fmuCheck at
its own default step (stopTime/500, no ``-h``) runs every FMU clean. A master's last step, shorter
than the fixed step, to the stop time it gave (or any shorter step where it gave none, as
OMSimulator, which runs every SSP to 1 s) is taken: a line's outputs interpolated there, and no
step after it.
"""

from __future__ import annotations

import math
import re
import subprocess

import numpy as np
import pytest

from models import Line, LineParameters, StepError, Volume, VolumeParameters
from models.line.parameters import MAX_SECTIONS
from fmus import SLAVES
from test_foreign_hosts import EMPTY, FMUCHECK, default_experiment, needs

H = 2e-5
"""[s] the host's step: shorter than the default line's 57.0 us (fmuCheck's default is 19.95 us)."""
INPUTS = ("p_a", "q_a", "p_b", "q_b")
OUTPUTS = ("c_a", "c_b", "Zc_a", "Zc_b")


def drive(model, steps: int, h: float) -> np.ndarray:
    """Step ``model`` from ``t = 0`` by ``h`` [s] with inputs that change every step; its outputs after each."""
    model.start(0.0)
    rows = []
    for n in range(steps):
        for i, attr in enumerate(INPUTS):
            scale = 1e5 if attr.startswith("p") else 1e-6
            setattr(model, attr, scale * math.sin(0.3 * n + i))
        model.step(n * h, h)
        rows.append([getattr(model, attr) for attr in OUTPUTS + (("p_mid",) if isinstance(model, Line) else ())])
    return np.array(rows)


LONGER = 1e-4
"""[s] a host's step longer than the default line's 57.0 us, shorter than its 228 us travel time."""


@pytest.mark.parametrize("changes, h", [({}, H), ({"friction": "unsteady"}, H), ({"friction": "none", "cavitation":
                                        "dvcm"}, H), ({"initial_flow": 1e-6}, H), ({"length": 0.03, "sections": 1}, H),
                                        ({}, LONGER), ({"friction": "unsteady", "sections": 8}, LONGER)])
def test_a_line_fits_itself_to_a_hosts_step_as_if_time_step_were_it(changes, h):
    params = LineParameters(**changes)
    line = Line(params)
    fitted = drive(line, 60, h)
    sections = max(1, round(params.wave_travel_time / h))
    reference = drive(Line(params.replace(time_step=h, sections=sections)), 60, h)
    np.testing.assert_array_equal(fitted, reference)  # bit for bit
    assert line.sections == sections and line.h == h
    assert len(line.warnings) == 1 and f"fitted to the host's step {h:.9g} s" in line.warnings[0]
    assert f"{sections} sections" in line.warnings[0] and "% off c0" in line.warnings[0]
    deviation = params.wave_travel_time / (sections * h) - 1
    assert abs(deviation) <= 1 / (2 * sections)  # the bound the docs state
    assert f"{100 * deviation:+.3g} %" in line.warnings[0]


@pytest.mark.parametrize("changes, h", [({}, H), ({"air_fraction": 0.01}, H), ({}, LONGER)])
def test_a_volume_fits_itself_to_a_hosts_step_with_its_zc(changes, h):
    params = VolumeParameters(**changes)
    volume = Volume(params)
    fitted = drive(volume, 40, h)
    np.testing.assert_array_equal(fitted, drive(Volume(params.replace(time_step=h)), 40, h))  # bit for bit
    assert volume.h == h and len(volume.warnings) == 1
    zc = Volume(params.replace(time_step=h)).Zc_a  # Zc = beta h/V, beta at initial_pressure
    assert f"fitted to the host's step {h:.9g} s" in volume.warnings[0] and f"{zc:.6g} Pa.s/m3" in volume.warnings[0]


@pytest.mark.parametrize("model", [Line(LineParameters()), Volume(VolumeParameters())])
def test_after_the_fit_another_step_is_refused_as_today(model):
    model.stop_time = 1.0  # a host that gave its stop time: a shorter step before it is refused at once
    model.step(0.0, H)
    with pytest.raises(StepError, match=rf"step 1\.9e-05 s differs from the step this component needs, "
                                        rf"{H:.9g} s \(the host's first step, to which it fitted"):
        model.step(H, 1.9e-5)
    model.step(H, H)
    assert len(model.warnings) == 1


@pytest.mark.parametrize("h", [H, LONGER])
def test_a_model_that_has_advanced_refuses_another_step(h):
    line = Line(LineParameters())
    line.stop_time = 1.0
    line.step(0.0, line.h)
    with pytest.raises(StepError, match=r"needs, 5\.70087713e-05 s .*length/\(sections\*c0\)"):
        line.step(line.h, h)
    assert line.warnings == [] and line.sections == 4


@pytest.mark.parametrize("params, h", [
    (LineParameters(length=0.2, sections=1, time_step=1.4 * 0.2 / LineParameters().wave_speed),
     1.2 * 0.2 / LineParameters().wave_speed),  # shorter than its own, longer than its travel time
    (LineParameters(), LineParameters().wave_travel_time / (2 * MAX_SECTIONS)),  # too many sections
    (LineParameters(thesis_grid_step=1e-4), 5e-5),  # the thesis's grid runs at its own step
    (LineParameters(), 3e-4),  # longer than its own and than its travel time, 228 us
])
def test_a_line_that_cannot_fit_refuses_with_todays_message(params, h):
    line = Line(params)
    with pytest.raises(StepError, match=rf"step {h:.9g} s differs from the step this component needs, "
                                        rf"{line.h:.9g} s \({re.escape(line._why)}\)"):
        line.step(0.0, h)
    assert line.warnings == [] and line.h == params.communication_step


def test_a_rounding_leftover_first_is_no_fit():
    line = Line(LineParameters())
    line.step(0.0, 1e-12)
    assert line.h == LineParameters().natural_step and line.warnings == []


LAST = 9.14341708e-6
"""[s] OMSimulator's last step of the step response run to its 1 s: shorter than the line's 57.0 us."""


def advanced(model, steps: int):
    """``model`` driven ``steps`` whole steps of its own (:func:`drive`), the experiment's stop
    time where a last step of :data:`LAST` ends."""
    model.stop_time = steps * model.h + LAST
    drive(model, steps, model.h)
    return model


@pytest.mark.parametrize("changes", [{}, {"friction": "unsteady"}, {"friction": "none", "cavitation": "dvcm"},
                                     {"length": 0.03, "sections": 1}])
def test_a_shorter_last_step_to_the_stop_time_interpolates_the_lines_outputs(changes):
    line, whole = advanced(Line(LineParameters(**changes)), 30), advanced(Line(LineParameters(**changes)), 30)
    t, f = 30 * line.h, LAST / line.h
    outputs = ("_c_a", "_c_b", "p_mid", "cavity_volume")
    before = np.array([getattr(whole, attr) for attr in outputs])
    whole.step(t, whole.h)
    expected = before + f * (np.array([getattr(whole, attr) for attr in outputs]) - before)
    line.step(t, LAST)
    np.testing.assert_allclose([getattr(line, attr) for attr in outputs], expected, rtol=1e-15, atol=1e-18)
    assert len(line.warnings) == 1 and f"a step of {LAST:.9g} s to {t + LAST:.9g} s" in line.warnings[0]
    with pytest.raises(StepError, match=rf"step {line.h:.9g} s from t = {t + LAST:.9g} s after a step shorter than "
                                        r"this component's, taken as the master's last"):
        line.step(t + LAST, line.h)
    line.step(t + LAST, 1e-12)  # a rounding leftover after it is still a no-op


def test_a_shorter_last_step_to_the_stop_time_is_the_volumes_own():
    params = VolumeParameters(air_fraction=0.01)
    volume, whole = advanced(Volume(params), 30), advanced(Volume(params), 30)
    volume.step(30 * volume.h, LAST)
    whole.step(30 * whole.h, whole.h)
    assert [getattr(volume, a) for a in OUTPUTS] == [getattr(whole, a) for a in OUTPUTS] and volume.warnings == []
    with pytest.raises(StepError, match=r"taken as the master's last"):
        volume.step(30 * volume.h + LAST, volume.h)


@pytest.mark.parametrize("model", [Line, Volume])
def test_without_a_stop_time_a_shorter_step_is_taken_as_the_last_and_the_next_refused(model):
    # OMSimulator gives no stop time (fmi2SetupExperiment's stopTimeDefined false) and runs to 1 s
    m = model(model.Parameters())
    m.step(0.0, m.h)
    m.step(m.h, LAST)
    with pytest.raises(StepError, match=rf"step {m.h:.9g} s from t = {m.h + LAST:.9g} s after a step shorter"):
        m.step(m.h + LAST, m.h)


@pytest.mark.parametrize("model", [Line, Volume])
def test_a_step_a_rounding_shorter_than_its_own_is_its_own_not_the_last(model):
    # OMSimulator's steps are the SSP's step within a few ulp: t + h, rounded
    m = model(model.Parameters())
    m.step(0.0, m.h)
    m.step(m.h, m.h * (1 - 4e-16))
    m.step(2 * m.h, m.h)
    assert m.warnings == []


@pytest.mark.parametrize("model", [Line, Volume])
def test_a_shorter_first_step_is_fitted_to_not_taken_as_the_last(model):
    m = model(model.Parameters())
    m.step(0.0, LAST)
    m.step(LAST, LAST)
    assert m.h == LAST and len(m.warnings) == 1 and "fitted to the host's step" in m.warnings[0]


@pytest.mark.parametrize("model", [Line, Volume])
def test_a_shorter_step_that_does_not_end_at_the_stop_time_is_refused_as_today(model):
    m = model(model.Parameters())
    m.stop_time = 1.0
    m.step(0.0, m.h)
    with pytest.raises(StepError, match=rf"step {LAST:.9g} s differs from the step this component needs"):
        m.step(m.h, LAST)


@needs(FMUCHECK)
@pytest.mark.parametrize("name", sorted(SLAVES))
def test_the_compliance_checker_at_its_own_default_step_runs_every_fmu_clean(name, fmu_dir, tmp_path):
    fmu = fmu_dir / f"{name}.fmu"
    _, stop = default_experiment(fmu)
    done = subprocess.run([str(FMUCHECK), "-k", "cs", "-l", "4", "-o", str(tmp_path / "out.csv"), str(fmu)],
                          env=EMPTY, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0, text[-3000:]
    assert "[ERROR]" not in text and "[FATAL]" not in text, text[-3000:]
    assert "Simulation finished successfully" in text, text[-3000:]
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    # fmuCheck's default step is stopTime/500; it adds it up (t += h) and may take one step more or less
    assert abs(len(rows) - 1 - 500) <= 1 and np.all(np.isfinite(rows))
    if name in ("Line", "Volume"):
        assert f"fitted to the host's step {stop / 500:.9g} s" in text, text[-3000:]


@needs(FMUCHECK)
@pytest.mark.parametrize("name", ["Line", "Volume"])
def test_the_compliance_checker_at_a_longer_step_of_its_own_runs_line_and_volume_clean(name, fmu_dir, tmp_path):
    # -h 0.1 ms, as a Simulink model's fixed step might be: the 10-inch line fits 2 sections (+14 % off c0)
    done = subprocess.run([str(FMUCHECK), "-k", "cs", "-l", "4", "-h", repr(LONGER), "-o", str(tmp_path / "out.csv"),
                           str(fmu_dir / f"{name}.fmu")], env=EMPTY, cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0 and "[ERROR]" not in text and "[FATAL]" not in text, text[-3000:]
    assert f"fitted to the host's step {LONGER:.9g} s" in text, text[-3000:]
    assert name == "Volume" or "2 sections, wave speed 1270 m/s, +14 % off c0" in text
    assert np.all(np.isfinite(np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)))
