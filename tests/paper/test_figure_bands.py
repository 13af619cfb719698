"""Ensemble bands behind the nominal curves of the report's figures."""

import numpy as np
from matplotlib.image import imread

from flapcosim.paper.figures import make_figures
from flapcosim.paper.cases import Series

CASES = ("s53_backlash_0p05mm", "s53_backlash_0p1mm", "s53_backlash_0p5mm", "s5_ideal_1e8")


def _series(name, wobble):
    t = np.linspace(0.0, 1.5, 1501)
    omega = 0.2 * np.cos(4 * np.pi * t) + wobble * np.sin(300 * t)
    ta = t[1:-1]
    alpha = np.gradient(omega, t)[1:-1]
    return Series(name, t, 0.01 * np.sin(4 * np.pi * t), 0.08 * np.sin(4 * np.pi * t), omega, np.gradient(omega, t),
                  ta, alpha, 2.0, None, 0.0)


def test_band_is_drawn_where_given_only(tmp_path):
    S = {c: _series(c, 0.001 * k) for k, c in enumerate(CASES)}
    plain = make_figures(S, tmp_path / "plain")
    s = S[CASES[0]]
    band = {(CASES[0], "alpha"): (s.t_alpha, s.alpha - 50.0, s.alpha + 50.0)}
    banded = make_figures(S, tmp_path / "band", bands=band)
    names = [p.name for p in banded]
    assert names == [p.name for p in plain] and "fig18_backlash_alpha.png" in names
    a = imread(tmp_path / "plain" / "fig18_backlash_alpha.png")
    b = imread(tmp_path / "band" / "fig18_backlash_alpha.png")
    assert a.shape == b.shape and not np.array_equal(a, b)
    # the figures without a band are unchanged
    assert np.array_equal(imread(tmp_path / "plain" / "fig17_backlash_omega.png"),
                          imread(tmp_path / "band" / "fig17_backlash_omega.png"))
