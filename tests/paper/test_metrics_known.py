"""The metrics on hand-made signals with known answers."""

import math

import numpy as np
import pytest

from flapcosim.sweeps import metrics


def _grid(h=1e-4, stop=1.0):
    return np.arange(int(round(stop / h)) + 1) * h


def test_interval_rate_is_exact_on_a_quadratic():
    t = _grid()
    _, rate = metrics.interval_rate(t, 3.0 * t**2 - t, 1e-3)
    tc = t[5:-5]
    assert np.allclose(rate, 6.0 * tc - 1.0, rtol=0, atol=1e-9)  # a central difference is exact here


def test_interval_rate_of_a_sine_is_its_interval_mean():
    # mean of cos over [t - T/2, t + T/2] = cos(t) * sinc: a 2 Hz sine loses 0.0007 % at T = 1 ms
    w, T = 2 * math.pi * 2.0, 1e-3
    t = _grid()
    tc, rate = metrics.interval_rate(t, np.sin(w * t), T)
    expected = w * np.cos(w * tc) * math.sin(w * T / 2) / (w * T / 2)
    assert np.allclose(rate, expected, atol=1e-9)


def test_interval_rate_averages_a_spike():
    # a 0.2 ms rectangular pulse of height 1000 carries 0.2 units: the 1 ms mean shows 200
    t = _grid()
    a = np.where((t > 0.5) & (t <= 0.5002 + 1e-12), 1000.0, 0.0)
    v = np.concatenate([[0.0], np.cumsum(a[1:]) * 1e-4])  # the integral, as the speed would be
    _, rate = metrics.interval_rate(t, v, 1e-3)
    assert rate.max() == pytest.approx(200.0, rel=1e-9)


def test_interval_rate_rejects_bad_intervals():
    t = _grid()
    with pytest.raises(ValueError, match="even multiple"):
        metrics.interval_rate(t, t, 1.5e-4)
    with pytest.raises(ValueError, match="uniform"):
        metrics.interval_rate(np.r_[t, 1.5], np.r_[t, 1.5], 1e-3)


def test_peak_amplitude_maximum_rel_error_on_a_sine():
    t = _grid(stop=2.0)
    y = 0.5 + 2.0 * np.sin(2 * math.pi * 2.0 * t)
    assert metrics.amplitude(t, y, last=1.0) == pytest.approx(2.0, rel=1e-6)
    assert metrics.maximum(t, y, last=1.0) == pytest.approx(2.5, rel=1e-6)
    assert metrics.peak(t, y, last=1.0) == pytest.approx(2.5, rel=1e-6)
    assert metrics.rel_error(2.5, 2.0) == pytest.approx(0.25)


def test_rms_index_and_fluctuation():
    t = _grid(stop=1.0)
    ideal = np.sin(2 * math.pi * 2.0 * t)  # RMS 1/sqrt(2) over whole cycles
    y = ideal + 0.1 * np.sin(2 * math.pi * 50.0 * t)
    assert metrics.rms_index(t, y, ideal) == pytest.approx(0.1, rel=1e-3)
    assert metrics.fluctuation(t, y, ideal) == pytest.approx(0.1 / math.sqrt(2), rel=1e-3)


def test_pulse_count():
    t = _grid(stop=1.0)
    y = np.zeros_like(t)
    for t0 in (0.1, 0.3, 0.31, 0.7):  # four pulses, two of them close together but separate
        y[(t >= t0) & (t < t0 + 0.005)] = 5.0
    assert metrics.pulse_count(t, y, np.zeros_like(t), 1.0) == 4
    assert metrics.pulse_count(t, y, np.zeros_like(t), 1.0, start=0.5) == 1
    assert metrics.pulse_count(t, y, np.zeros_like(t), 6.0) == 0


def test_paper_relative_errors_are_magnitudes():
    """The paper reports relative errors as magnitudes (Table 4: 3.785 against 3.986 is 5.043 %)."""
    from flapcosim.paper import cases as pc

    t = _grid(stop=1.5)

    def series(name, scale):
        w = scale * np.sin(2 * math.pi * 2.0 * t)
        return pc.Series.from_run({"name": name, "time": t, "frequency": 2.0, "wall_time": 0.0,
                                   "linkage.rod_position": w, "linkage.shaft_angle": w,
                                   "linkage.shaft_speed": w, "linkage.shaft_acceleration": w})

    ideal, low, high = series("ideal", 1.0), series("low", 0.99), series("high", 1.01)
    assert pc.omega_rel(low, ideal) == pytest.approx(1.0, rel=1e-9)
    assert pc.omega_rel(high, ideal) == pytest.approx(1.0, rel=1e-9)
    assert pc.alpha_rel(low, ideal) == pytest.approx(1.0, rel=1e-6)
