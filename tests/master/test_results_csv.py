"""timeseries.csv holds every recorded double exactly: what is read back is the same 64 bits."""

import math
import struct

import numpy as np

from flapcosim.cosim import results


def _doubles(rng, n):
    """Awkward doubles: random bit patterns (every exponent), subnormals, signed zeros, round numbers."""
    bits = rng.integers(0, 2**63, size=n, dtype=np.int64) * rng.choice([1, -1], size=n)
    x = bits.view(np.float64).copy()
    x[~np.isfinite(x)] = 1.5
    x[:8] = [0.0, -0.0, 5e-324, -2.2250738585072014e-308, 1e-4, 0.1 + 0.2, 1.7976931348623157e308, 1e16]
    return x


def _read(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), [[float(v) for v in line.split(",")] for line in lines[1:]]


def _bits(values):
    return [struct.pack("<d", v) for v in values]


def test_live_rows_read_back_bit_for_bit(tmp_path):
    rng = np.random.default_rng(23)
    data = _doubles(rng, 3000 * 7).reshape(3000, 7)
    res = results.RunResult("csv", ["time", *[f"x.v{k}" for k in range(6)]])
    live = results.LiveFiles(tmp_path)
    live.start(res)
    for k, row in enumerate(data):
        live.add(row)
        if k == 1500:
            live.flush()  # in mid-run: two blocks
    live.finish(res)
    header, rows = _read(tmp_path / "timeseries.csv")
    assert header == res.columns and len(rows) == 3000
    assert all(_bits(r) == _bits(d) for r, d in zip(rows, data.tolist()))


def test_a_block_with_nan_or_infinity_keeps_them(tmp_path):
    res = results.RunResult("csv", ["time", "a.x", "a.y"])
    res.rows = [np.array([0.0, 1.0, -0.0]), np.array([1e-4, math.nan, math.inf]), np.array([2e-4, -math.inf, 0.1])]
    results.write(res, tmp_path)
    _, rows = _read(tmp_path / "timeseries.csv")
    assert _bits(rows[0]) == _bits([0.0, 1.0, -0.0]) and rows[2][:2] == [2e-4, -math.inf]
    assert rows[1][0] == 1e-4 and math.isnan(rows[1][1]) and rows[1][2] == math.inf
