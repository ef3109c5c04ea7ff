"""SEDS model files: deterministic JSON, exact float round trip, atomic write.

Layout (keys sorted, 2-space indent, trailing newline)::

    {
      "format": "carefulness.seds", "version": 1,
      "estimator_params": {n_components, objective, max_iter, tol, reg, eps, random_state},
      "n_features": d, "y_1d": bool,
      "mixture": {"priors": [K], "means": [K][2d], "covariances": [K][2d][2d], "A": [K][d][d],
                  "conditional_covariances": [K][d][d]},
      "fit_stats": {"loglik", "mse", "bic", "n_iter", "converged", "n_samples"},
      "provenance": {... given by the caller ...}
    }

Floats are written with ``repr`` (Python's shortest round-tripping form), so
``load_model`` rebuilds bit-identical arrays. Wall-clock fit time is *not*
stored: same data and config give a byte-identical file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_text
from .seds import SEDS

FORMAT = "carefulness.seds"
VERSION = 1


def _plain(obj: Any) -> Any:
    """numpy scalars/arrays -> plain Python, recursively (for json)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj


def model_to_dict(model: SEDS, *, provenance: dict[str, Any]) -> dict[str, Any]:
    """The JSON-ready content of a model file."""
    model._check_X(np.zeros((1, model.n_features_in_)))
    params = model.get_params()
    if not (params["random_state"] is None or isinstance(params["random_state"], (int, np.integer))):
        params["random_state"] = None  # a RandomState instance is not serialisable
    return _plain(
        {
            "format": FORMAT,
            "version": VERSION,
            "estimator_params": params,
            "n_features": int(model.n_features_in_),
            "y_1d": bool(getattr(model, "_y_1d", False)),
            "mixture": {
                "priors": model.priors_,
                "means": model.means_,
                "covariances": model.covariances_,
                "A": model.A_,
                "conditional_covariances": model.conditional_covariances_,
            },
            "fit_stats": {
                "loglik": model.loglik_,
                "mse": model.mse_,
                "bic": model.bic_,
                "n_iter": model.n_iter_,
                "converged": model.converged_,
                "n_samples": getattr(model, "n_samples_", None),
            },
            "provenance": provenance,
        }
    )


def dumps_model(model: SEDS, *, provenance: dict[str, Any]) -> str:
    """Serialise deterministically (sorted keys, repr floats, no NaN)."""
    return json.dumps(model_to_dict(model, provenance=provenance), sort_keys=True, indent=2, allow_nan=False) + "\n"


def save_model(model: SEDS, path: str | Path, *, provenance: dict[str, Any]) -> None:
    """Write a fitted SEDS to ``path`` atomically.

    ``provenance`` (JSON-serialisable) should name the training trials and the
    SHA-256 of the training data; it is stored verbatim under "provenance".
    """
    write_text(path, dumps_model(model, provenance=provenance))


def loads_model(text: str) -> SEDS:
    """Inverse of ``dumps_model``."""
    doc = json.loads(text)
    if doc.get("format") != FORMAT:
        raise ValueError(f"not a {FORMAT} file (format={doc.get('format')!r})")
    if doc.get("version") != VERSION:
        raise ValueError(f"unsupported {FORMAT} version {doc.get('version')!r}")
    m = SEDS(**doc["estimator_params"])
    mix = doc["mixture"]
    m.priors_ = np.asarray(mix["priors"], dtype=np.float64)
    m.means_ = np.asarray(mix["means"], dtype=np.float64)
    m.covariances_ = np.asarray(mix["covariances"], dtype=np.float64)
    m.A_ = np.asarray(mix["A"], dtype=np.float64)
    m.conditional_covariances_ = np.asarray(mix["conditional_covariances"], dtype=np.float64)
    m.n_features_in_ = int(doc["n_features"])
    m._y_1d = bool(doc["y_1d"])
    st = doc["fit_stats"]
    m.loglik_, m.mse_, m.bic_ = float(st["loglik"]), float(st["mse"]), float(st["bic"])
    m.n_iter_, m.converged_ = int(st["n_iter"]), bool(st["converged"])
    if st.get("n_samples") is not None:
        m.n_samples_ = int(st["n_samples"])
    m.provenance_ = doc.get("provenance", {})
    m._derive()
    return m


def load_model(path: str | Path) -> SEDS:
    """Read a model file written by ``save_model``; the result predicts identically."""
    return loads_model(Path(path).read_text(encoding="utf-8"))
