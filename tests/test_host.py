"""The one model life cycle (models/host.py) that the FMU slave and the in-process backend wrap."""

from __future__ import annotations

import math
import pickle

import pytest

from models import ParameterError, Servovalve, Volume
from models.host import ModelHost


def test_inputs_set_before_initialisation_reach_the_started_model():
    host = ModelHost(Servovalve)
    host.set_input("i", 4e-3)
    host.values["supply_pressure"] = 10e6
    assert host.kernel() is None  # not started: a C caller gets nothing yet
    host.restart(host.parameters())
    host.started = True
    assert host.model.i == 4e-3 and host.model.params.supply_pressure == 10e6
    assert math.isclose(host.calculated("supply_pressure"), 10e6)


def test_a_refused_parameter_leaves_the_model_as_it_was():
    host = ModelHost(Volume)
    before = host.model
    host.values["volume"] = -1.0
    with pytest.raises(ParameterError, match="volume"):
        host.restart(host.parameters())
    assert host.model is before


def test_warnings_are_handed_out_once_and_a_state_comes_back_whole():
    host = ModelHost(Servovalve)
    host.set_input("Zc_A", 2.9e10)
    host.set_input("Zc_B", 2.9e10)
    host.set_input("c_A", -5e6)  # a wave far below vacuum pulls port A under it
    host.restart(host.parameters())
    host.started = True
    host.set_input("i", 10e-3)
    firsts = [host.step(n * 5.7e-5, 5.7e-5) for n in range(50)]
    noted = [w for ws in firsts for w in ws]
    assert len(noted) == 1 and "A.p" in noted[0] and "below vacuum" in noted[0]
    saved = pickle.dumps(host.state())
    host.step(50 * 5.7e-5, 5.7e-5)
    other = ModelHost(Servovalve)
    other.restore(pickle.loads(saved))
    assert other.started and other.model.i == 10e-3 and other.new_warnings() == []
    assert other.step(50 * 5.7e-5, 5.7e-5) == [] and other.model.p_A == host.model.p_A
