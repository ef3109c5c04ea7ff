"""Tests of carefulness.bench.classifier: the classifier speed benchmark (tiny sizes)."""

from __future__ import annotations

import ast
import inspect

from carefulness.bench import classifier as bench


def test_bench_smoke():
    out = bench.run(n_trials=4, T=20, n_stream_trials=1)
    for k in ("paper_eq3", "sequential_llr"):
        assert out[k]["step_median_us"] > 0 and out[k]["batch_trial_steps_per_s"] > 0
        assert out[k]["n_steps_timed"] == 20
    assert out["reference"]["model_predict_1pt_us"] > 0
    assert out["setup"]["fast_f"] == [True, True] and out["setup"]["fast_logpdf"] == [True, True]


def test_bench_uses_no_private_name_of_another_module():
    tree = ast.parse(inspect.getsource(bench))
    own = {n.name for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert not any(a.name.startswith("_") for a in node.names), ast.dump(node)
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            # only its own objects' attributes (self._x of the bench's own classes)
            assert isinstance(node.value, ast.Name) and node.value.id == "self", ast.unparse(node)
    assert "ReachGMR" in own
