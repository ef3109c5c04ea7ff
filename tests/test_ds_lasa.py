"""Tests of carefulness.ds.lasa (the LASA loader); the benchmark's tests are tests/test_bench_lasa.py."""

from __future__ import annotations

import numpy as np
import pytest

from carefulness.ds.lasa import SHAPES, load_shape


def test_shapes_are_the_26_single_patterns():
    assert len(SHAPES) == 26 and len(set(SHAPES)) == 26
    assert not any(s.startswith("Multi_Models") for s in SHAPES)
    with pytest.raises(ValueError):
        load_shape("Multi_Models_1")


def test_load_shape(capsys):
    demos = load_shape("Line")
    assert capsys.readouterr().out == ""  # the package's import banner is swallowed
    assert len(demos) == 7
    for d in demos:
        assert d.pos.shape == (1000, 2) and d.vel.shape == (1000, 2) and d.t.shape == (1000,)
        np.testing.assert_allclose(d.pos[-1], 0.0, atol=1e-9)  # target at the origin
        assert d.dt > 0
