"""Tests of carefulness.io.modelfile: SEDS model files (exact round trip, determinism, errors)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from _ds_data import reaching_1d, spiral
from carefulness.ds import SEDS
from carefulness.errors import CarefulnessError, ModelFileError
from carefulness.io.modelfile import (
    FORMAT,
    VERSION,
    dumps_model,
    load_model,
    loads_model,
    model_to_dict,
    read_provenance,
    save_model,
)


@pytest.fixture(scope="module")
def fitted() -> SEDS:
    X, V = spiral(2, seed=2)
    return SEDS(3, objective="mse", max_iter=100, random_state=1).fit(X, V)


def test_round_trip_is_exact(tmp_path, fitted):
    m = fitted
    prov = {"trials": ["p1/red/full/1", "p1/red/full/2"], "data_sha256": "ab" * 32}
    path = tmp_path / "models" / "careful.json"
    save_model(m, path, provenance=prov)
    text = path.read_text()
    assert text == dumps_model(m, provenance=prov) and text.endswith("}\n")
    doc = json.loads(text)
    assert list(doc) == sorted(doc) and doc["provenance"] == prov
    assert doc["format"] == FORMAT and doc["version"] == VERSION
    assert "fit_time" not in text and doc["estimator_params"]["objective"] == "mse"
    assert doc == model_to_dict(m, provenance=prov)
    m2 = load_model(path)
    assert m2.provenance_ == prov and m2.get_params() == m.get_params()
    Xq = np.random.default_rng(0).normal(size=(200, 2)) * 20
    np.testing.assert_array_equal(m2.predict(Xq), m.predict(Xq))
    np.testing.assert_array_equal(m2.conditional_logpdf(Xq, Xq), m.conditional_logpdf(Xq, Xq))
    np.testing.assert_array_equal(m2.joint_logpdf(Xq, Xq), m.joint_logpdf(Xq, Xq))
    for attr in ("priors_", "means_", "covariances_", "A_", "conditional_covariances_"):
        np.testing.assert_array_equal(getattr(m2, attr), getattr(m, attr))
    for attr in ("loglik_", "mse_", "bic_", "n_iter_", "converged_", "n_samples_", "n_features_in_"):
        assert getattr(m2, attr) == getattr(m, attr)
    assert dumps_model(m2, provenance=prov) == text  # byte-identical re-save
    assert not list(path.parent.glob(".*tmp*"))  # no temporary left behind


def test_1d_y(tmp_path):
    X, V = reaching_1d()
    m = SEDS(2, max_iter=40, random_state=0).fit(X, V[:, 0])
    save_model(m, tmp_path / "m.json", provenance={})
    assert json.loads((tmp_path / "m.json").read_text())["y_1d"] is True
    m2 = load_model(tmp_path / "m.json")
    assert m2.predict(X).shape == (len(X),)
    np.testing.assert_array_equal(m2.predict(X), m.predict(X))
    np.testing.assert_array_equal(m2.gmr_params().priors, m.gmr_params().priors)


def test_same_fit_same_bytes():
    X, V = spiral(2, seed=3, n=40)
    kw = dict(n_components=2, max_iter=40, random_state=5)
    assert dumps_model(SEDS(**kw).fit(X, V), provenance={"a": 1}) == dumps_model(SEDS(**kw).fit(X, V), provenance={"a": 1})


def test_unfitted_and_random_state_objects(fitted):
    with pytest.raises(NotFittedError):
        dumps_model(SEDS(2), provenance={})
    m = SEDS(**{**fitted.get_params(), "random_state": np.random.RandomState(0)})
    for attr in ("priors_", "means_", "covariances_", "A_", "conditional_covariances_", "n_features_in_",
                 "loglik_", "mse_", "bic_", "n_iter_", "converged_"):  # fmt: skip
        setattr(m, attr, getattr(fitted, attr))
    assert model_to_dict(m, provenance={})["estimator_params"]["random_state"] is None


def test_read_provenance(tmp_path, fitted):
    prov = {"n_trials": 12, "n_samples": 3456, "trials": ["p1/red/full/1"]}
    save_model(fitted, tmp_path / "careful.json", provenance=prov)
    info = read_provenance(tmp_path / "careful.json")
    assert info == {"estimator_params": fitted.get_params(), "provenance": prov}
    assert info["estimator_params"]["n_components"] == 3 and info["estimator_params"]["objective"] == "mse"


def _doc(fitted) -> dict:
    return json.loads(dumps_model(fitted, provenance={"x": 1}))


def _broken(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.json"
    p.write_text(text, encoding="utf-8")
    return p


def _edit(doc: dict, path: tuple, value) -> dict:
    d = json.loads(json.dumps(doc))
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


@pytest.mark.parametrize(
    "edit,reason",
    [
        ((("format",), "other"), "not a carefulness.seds file"),
        ((("version",), 2), "unsupported carefulness.seds version 2"),
        ((("mixture",), KeyError), "no 'mixture' entry"),
        ((("estimator_params",), KeyError), "no 'estimator_params' entry"),
        ((("mixture", "A"), KeyError), "missing entries ['A']"),
        ((("fit_stats", "bic"), KeyError), "missing entries ['bic']"),
        ((("mixture",), [1, 2]), "must be JSON objects"),
        ((("estimator_params", "colour"), "red"), "bad estimator_params"),
        ((("mixture", "priors"), [0.5, 0.5]), "means_ has shape (3, 4), expected (2, 4)"),
        ((("mixture", "priors"), [[0.5], [0.5]]), "priors_ has shape (2, 1), expected (K,)"),
        ((("mixture", "means"), [[0.0, 0.0]] * 3), "means_ has shape (3, 2), expected (3, 4)"),
        ((("mixture", "A"), [[[1.0, "x"], [0.0, 1.0]]] * 3), "does not make a model"),
        ((("n_features",), 0), "n_features_in_ = 0"),
        ((("n_features",), None), "not arrays of numbers"),
        ((("mixture", "priors"), [0.5, [0.2, 0.3], 0.0]), "not arrays of numbers"),
        ((("mixture", "A", 0, 0, 0), 1e400), "A_ holds non-finite values"),
        ((("mixture", "covariances", 0, 0, 0), -5.0), "does not make a model"),
        ((("mixture", "conditional_covariances", 1, 0, 0), None), "does not make a model"),
    ],
)
def test_bad_files_name_the_path_and_the_reason(tmp_path, fitted, edit, reason):
    path = _broken(tmp_path, json.dumps(_edit(_doc(fitted), *edit)))
    with pytest.raises(ModelFileError) as err:
        load_model(path)
    assert str(err.value).startswith(f"{path}: ")
    assert reason in err.value.reason and err.value.path == str(path)
    with pytest.raises(ModelFileError) as err:
        loads_model(path.read_text())  # no path given: the bare reason
    assert err.value.path is None and str(err.value) == err.value.reason and reason in err.value.reason


def test_missing_unreadable_and_not_json(tmp_path, fitted):
    missing = tmp_path / "nope" / "careful.json"
    with pytest.raises(ModelFileError, match="no such model file") as err:
        load_model(missing)
    assert err.value.path == str(missing)
    with pytest.raises(ModelFileError, match="no such model file"):
        read_provenance(missing)
    with pytest.raises(ModelFileError, match="cannot read"):
        load_model(tmp_path)  # a folder
    p = _broken(tmp_path, '{\n  "format": "carefulness.seds",\n  "version": 1,,\n}\n')
    with pytest.raises(ModelFileError, match="not valid JSON") as err:
        load_model(p)
    assert err.value.line == 3 and str(err.value).startswith(f"{p}:3: ")
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ModelFileError, match="not UTF-8"):
        load_model(p)
    p = _broken(tmp_path, "[1, 2]")
    with pytest.raises(ModelFileError, match="not an object"):
        read_provenance(p)
    p = _broken(tmp_path, json.dumps(_edit(_doc(fitted), ("version",), 0)))
    with pytest.raises(ModelFileError, match="version 0"):
        read_provenance(p)
    # One error class for every bad file: a CarefulnessError, and a ValueError as before.
    assert issubclass(ModelFileError, CarefulnessError) and issubclass(ModelFileError, ValueError)


def test_optional_n_samples(tmp_path, fitted):
    doc = _edit(_doc(fitted), ("fit_stats", "n_samples"), KeyError)
    m = load_model(_broken(tmp_path, json.dumps(doc)))
    assert not hasattr(m, "n_samples_")
    np.testing.assert_array_equal(m.means_, fitted.means_)
