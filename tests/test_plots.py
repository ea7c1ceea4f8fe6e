"""The two figures a person looks at first: ``orchestrate run``'s plot.png (the whole run and, where
the signals change in much less, that detail) and ``orchestrate compare``'s compare.png (every case
visible, a chattering one as its band and mean beneath the others). The figures are drawn
directly from a short in-process run or from made-up records, so that the tests stay fast."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import PolyCollection

from conftest import SCENARIOS
from orchestrator.analyses import comparison
from orchestrator.core import figures, results, runner
from orchestrator.core.master import Result
from orchestrator.core.recording import PLOT_ROWS, envelope

PRESSURES = ["valve.A.p", "cylinder.A.p", "cylinder.B.p", "valve.B.p"]


@pytest.fixture(scope="module")
def pulse(fmu_dir):
    """The pulse test (pulse_test.yaml) for 0.5 s in-process, and its figure (closed after the tests)."""
    system = runner.load(SCENARIOS / "pulse_test.yaml", fmu_dir=fmu_dir).with_parameters({"stop_time": "0.5 s"})
    _, result = runner.simulate(system, "in-process")
    fig = results.figure(result, "pulse test")
    fig.canvas.draw()
    yield result, fig
    results.pyplot().close(fig)


def _column(ax) -> int:
    return ax.get_subplotspec().colspan.start


def _traces(ax) -> list:
    return [line for line in ax.get_lines() if not line.get_label().startswith("_")]


def _changing(t: np.ndarray, data: np.ndarray) -> tuple[float, float]:
    """From the first time a signal leaves its start to the last time one is off its end value
    by more than 2 % of its range (the pulse test's signals all come to rest)."""
    first, last = math.inf, -math.inf
    for y in data.T:
        tol = 0.02 * np.ptp(y)
        if tol == 0:
            continue
        first = min(first, t[np.nonzero(np.abs(y - y[0]) > tol)[0][0]])
        last = max(last, t[np.nonzero(np.abs(y - y[-1]) > tol)[0][-1]])
    return first, last


def _inside(inner, outer, slack: float = 1.0) -> bool:
    return (inner.x0 >= outer.x0 - slack and inner.y0 >= outer.y0 - slack
            and inner.x1 <= outer.x1 + slack and inner.y1 <= outer.y1 + slack)


def _check_legends_and_texts(fig) -> int:
    """Every legend inside its axes and the figure, above every trace of its axes; everything
    drawn (titles, labels, ticks) inside the figure. Returns the number of legends."""
    renderer = fig.canvas.get_renderer()
    legends = 0
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        legends += 1
        box = legend.get_window_extent(renderer)
        assert _inside(box, ax.get_window_extent(renderer)), (ax.get_ylabel(), box, ax.bbox)
        assert _inside(box, fig.bbox)
        for line in ax.get_lines():
            xy = ax.transData.transform(line.get_xydata())
            within = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1)
            assert not np.any(xy[within, 1] > box.y0 + 1.0), f"{line.get_label()} runs under the legend"
    assert _inside(fig.get_tightbbox(renderer), fig.bbox_inches, 0.01)  # everything drawn, ticks too [in]
    named = [t for ax in fig.axes for t in (ax.title, ax.xaxis.label, ax.yaxis.label)] + fig.texts
    for text in named:
        if text.get_text().strip():
            assert _inside(text.get_window_extent(renderer), fig.bbox), text.get_text()
    return legends


def test_the_pulse_tests_detail_shows_where_the_signals_change(pulse):
    """The detail column's time span covers every change of every signal (the pulse and the
    ringing, about 90 ms) and is a small part of the 0.5 s run; the run column shades it."""
    result, fig = pulse
    t = result.time
    first, last = _changing(t, result.data[:, 1:])
    detail = [ax for ax in fig.axes if _column(ax) == 1]
    assert len(detail) == 4  # current, velocity, position, pressure
    lo, hi = (v / 1e3 for v in detail[-1].get_xlim())  # in ms
    assert lo <= first and hi >= last, (lo, hi, first, last)
    assert 0.05 < last - first and hi - lo < 0.3 * (t[-1] - t[0])
    assert detail[-1].get_xlabel() == "time [ms]"
    assert "where the signals change" in detail[0].get_title()
    run = [ax for ax in fig.axes if _column(ax) == 0]
    assert all(ax.patches for ax in run)  # the detail's window shaded


def test_no_two_traces_of_a_panel_are_drawn_alike(pulse):
    """The four pressures differ in colour and also in dash and width (in print too), and each
    is drawn above the one before."""
    _, fig = pulse
    for ax in fig.axes:
        lines = _traces(ax)
        assert len({line.get_color() for line in lines}) == len(lines)
        assert len({(line.get_linestyle(), line.get_linewidth()) for line in lines}) == len(lines)
        assert [line.get_zorder() for line in lines] == sorted({line.get_zorder() for line in lines})
    pressure = [ax for ax in fig.axes if "pressure" in ax.get_ylabel()]
    assert len(pressure) == 2
    for ax in pressure:
        assert [line.get_label() for line in _traces(ax)] == PRESSURES


def test_the_valve_port_a_dip_is_drawn_in_the_detail(pulse):
    """valve.A.p's dip below atmospheric (-0.15 MPa gauge at the 10-inch lines) lies inside the
    detail's limits, where no other pressure is drawn over it in the same style."""
    result, fig = pulse
    y = result["valve.A.p"]
    k = int(np.argmin(y))
    assert y[k] < -0.1e6
    ax = next(ax for ax in fig.axes if _column(ax) == 1 and "pressure" in ax.get_ylabel())
    assert ax.get_xlim()[0] <= result.time[k] * 1e3 <= ax.get_xlim()[1]
    assert ax.get_ylim()[0] < y[k] * 1e-6


def test_units_on_every_axis_legends_and_texts_inside(pulse):
    _, fig = pulse
    for ax in fig.axes:
        assert ax.get_ylabel().endswith("]") and "[" in ax.get_ylabel()
    assert {ax.get_ylabel() for ax in fig.axes} == {"current [mA]", "velocity [mm/s]", "position [mm]",
                                                   "pressure, gauge [MPa]"}
    assert sorted(ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()) == ["time [ms]", "time [ms]"]
    assert _check_legends_and_texts(fig) == 4  # one per row, in the detail


def _ringing(t: np.ndarray, start: float) -> np.ndarray:
    """A 100 Hz ring from ``start`` decaying in about 50 ms, zero before."""
    s = np.clip(t - start, 0.0, None)
    return np.where(t >= start, np.exp(-s / 0.015) * np.sin(2 * np.pi * 100 * s), 0.0)


def test_a_long_runs_envelope_gets_its_detail_too():
    """A streamed run's plot copy is each bucket's minimum and maximum (here of 25 rows, as
    CsvRecorder reduces 500,000 rows): its detail still covers the ring, with at least
    DETAIL_ROWS rows, and the figure says what it draws."""
    h = 57e-6
    rows = 5 * PLOT_ROWS // 2  # 100,000 rows, 5.7 s
    t = np.arange(rows) * h
    block = np.column_stack([t, 1e-3 * (t > 2.0), 2e5 * _ringing(t, 2.0), 0.01 * _ringing(t, 2.0)])
    data = envelope(block, 25)
    result = Result(["time", "valve.i", "valve.A.p", "cylinder.v"], ["s", "A", "Pa", "m/s"], data, 1.0, rows, rows)
    fig = results.figure(result, "long")
    try:
        fig.canvas.draw()
        detail = [ax for ax in fig.axes if _column(ax) == 1]
        assert detail, "no detail column"
        assert detail[-1].get_xlabel() == "time [ms]"
        lo, hi = (v / 1e3 for v in detail[0].get_xlim())
        assert lo <= 2.0 and hi >= 2.05 and hi - lo < 0.5  # s: the ring's 60 ms of a 5.7 s run
        shown = np.count_nonzero((data[:, 0] >= lo) & (data[:, 0] <= hi))
        assert shown >= figures.DETAIL_ROWS
        assert "100,000 rows: each bucket's minimum and maximum" in fig.axes[0].get_title()
        _check_legends_and_texts(fig)
    finally:
        results.pyplot().close(fig)


def test_the_window_is_found_from_the_data():
    """A ramp that keeps going is settled once it follows its final trend; a trace changing all
    run long, or mostly chattering signals, get no detail."""
    t = np.linspace(0.0, 1.0, 5001)
    lag = 0.02
    ramp = t - lag * (1 - np.exp(-t / lag))  # a first-order lag behind a ramp: 2 % of its range at 28 ms
    window = figures.active_window(t, np.column_stack([ramp, _ringing(t, 0.3)]))
    assert window is not None and window[0] <= 0.03 and 0.35 < window[1] < 0.6
    assert figures.active_window(t, np.column_stack([np.sin(2 * np.pi * 3 * t)])) is None
    chatter = np.sign(np.sin(2 * np.pi * 300 * t))
    assert figures.chattering(chatter) and not figures.chattering(_ringing(t, 0.3))
    assert figures.active_window(t, np.column_stack([chatter, chatter, _ringing(t, 0.3)])) is None
    assert figures.active_window(t, np.column_stack([np.ones_like(t)])) is None


def _case(t, reference, y, u):
    return (t, np.full_like(t, reference) if np.isscalar(reference) else reference, y, u, None, None)


def _compare_figure(curves):
    comp = comparison.Comparison(Path("compare.yaml"), (), "cylinder.v", "valve.i",
                                 description="made-up velocity control")
    fig = comparison._figure(comp, curves, "m/s")
    fig.canvas.draw()
    return fig


def test_a_chattering_case_is_a_band_beneath_the_other_cases():
    """A VSS case that reaches its sliding mode at 30 ms and then switches +-15 mA at 400 Hz: in
    both panels it is a band with its mean there (the trace itself before), below every other
    case's line, which is drawn whole; the legends stay inside, above the data."""
    t = np.linspace(0.0, 0.3, 6001)
    target = 0.021
    smooth = target * (1 - np.exp(-t / 0.01))
    switching = np.where(t > 0.03, np.sign(np.sin(2 * np.pi * 400 * t)), 1.0)
    curves = {"open loop": _case(t, target, smooth * (1 + 0.3 * _ringing(t, 0.0)), np.full_like(t, 5e-3)),
              "PID": _case(t, target, smooth, 5e-3 * (1 - np.exp(-t / 0.005))),
              "VSS": _case(t, target, smooth + 0.004 * switching, 5e-3 + 15e-3 * switching)}
    fig = _compare_figure(curves)
    try:
        for ax in fig.axes:
            bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
            assert len(bands) == 1 and bands[0].get_label() == "VSS: chattering, min to max"
            others = [line for line in ax.get_lines() if line.get_label() in ("open loop", "PID")]
            assert len(others) == 2 and all(len(line.get_xdata()) == len(t) for line in others)
            mean = next(line for line in ax.get_lines() if line.get_label() == "VSS (mean where it chatters)")
            assert max(bands[0].get_zorder(), mean.get_zorder()) < min(line.get_zorder() for line in others)
            assert not [line for line in ax.get_lines() if line.get_label() == "VSS"]  # no raw chatter line
            assert len({line.get_color() for line in others + [mean]}) == 3
            x = bands[0].get_paths()[0].vertices[:, 0]
            assert x.min() > 15.0 and x.max() == pytest.approx(300.0)  # ms: the band where it chatters
        mean = next(line for line in fig.axes[1].get_lines() if line.get_label() == "VSS (mean where it chatters)")
        i = np.asarray(mean.get_ydata())
        assert i[len(t) // 2] == pytest.approx(5.0, abs=1.0)  # mA: the mean of +-15 about 5
        assert i[100] == pytest.approx(20.0)  # at 5 ms, before the sliding mode, the current itself
        assert _check_legends_and_texts(fig) == 2
    finally:
        results.pyplot().close(fig)


def test_cases_with_the_same_trace_are_drawn_once_with_their_names():
    """The lumped-lines comparison gives every case the same 5 mA (at different steps): one line,
    named for them all, not six lines of which only the last shows."""
    grids = [np.linspace(0.0, 0.3, 3001 + 700 * k) for k in range(4)]
    curves = {f"case {k}": _case(t, 0.021, 0.021 * (1 - np.exp(-t / (0.01 * (k + 1)))), np.full_like(t, 5e-3))
              for k, t in enumerate(grids)}
    fig = _compare_figure(curves)
    try:
        assert [line.get_label() for line in _traces(fig.axes[1])] == ["every case (the same)"]
        assert [line.get_label() for line in _traces(fig.axes[0])] == ["reference"] + list(curves)
        assert not fig.axes[0].collections
        _check_legends_and_texts(fig)
    finally:
        results.pyplot().close(fig)
