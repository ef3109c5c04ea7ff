"""SEDS model files: deterministic JSON, exact float round trip, atomic write.

Layout (keys sorted, 2-space indent, trailing newline)::

    {
      "format": "carefulness.seds", "version": 1,
      "estimator_params": {n_components, objective, max_iter, tol, reg, eps, init, n_init, random_state},
      "n_features": d, "y_1d": bool,
      "mixture": {"priors": [K], "means": [K][2d], "covariances": [K][2d][2d], "A": [K][d][d],
                  "conditional_covariances": [K][d][d]},
      "fit_stats": {"loglik", "mse", "bic", "n_iter", "converged", "n_samples"},
      "provenance": {... given by the caller ...}
    }

Floats are written with ``repr`` (Python's shortest round-tripping form), so
:func:`load_model` rebuilds bit-identical arrays. Wall-clock fit time is *not*
stored: same data and config give a byte-identical file.

A file that is missing, unreadable, not JSON, not this format or version, or
whose content does not make a model raises
:class:`carefulness.errors.ModelFileError` (``<path>[:<line>]: <reason>``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.utils.validation import check_is_fitted

from carefulness.io.atomic import write_text
from carefulness.ds.seds import SEDS
from carefulness.errors import ModelFileError

__all__ = [
    "FORMAT",
    "VERSION",
    "dumps_model",
    "load_model",
    "loads_model",
    "model_to_dict",
    "read_provenance",
    "save_model",
    "save_untrained",
]

FORMAT = "carefulness.seds"
VERSION = 1
#: The file a fold writes in place of a model it could not fit (it says why; reading it as a model fails).
UNTRAINED_FORMAT = "carefulness.untrained"

#: File key of each fitted SEDS attribute (``fit_stats`` entries by their own key).
_MIXTURE_KEYS = {
    "priors": "priors_",
    "means": "means_",
    "covariances": "covariances_",
    "A": "A_",
    "conditional_covariances": "conditional_covariances_",
}
_STATS_KEYS = {
    "loglik": "loglik_",
    "mse": "mse_",
    "bic": "bic_",
    "n_iter": "n_iter_",
    "converged": "converged_",
    "n_samples": "n_samples_",
}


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
    """The JSON-ready content of a model file (raises ``NotFittedError`` for an unfitted model)."""
    check_is_fitted(model)
    params = model.get_params()
    if not (params["random_state"] is None or isinstance(params["random_state"], (int, np.integer))):
        params["random_state"] = None  # a RandomState instance is not serialisable
    return _plain(
        {
            "format": FORMAT,
            "version": VERSION,
            "estimator_params": params,
            "n_features": int(model.n_features_in_),
            "y_1d": bool(getattr(model, "y_1d_", False)),
            "mixture": {key: getattr(model, attr) for key, attr in _MIXTURE_KEYS.items()},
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


def save_untrained(path: str | Path, reason: str, *, provenance: dict[str, Any]) -> None:
    """Write, in place of a model, a file that says why none was fitted (reading it as a model raises
    :class:`~carefulness.errors.ModelFileError` with ``reason``)."""
    doc = {"format": UNTRAINED_FORMAT, "version": VERSION, "reason": reason, "provenance": _plain(provenance)}
    write_text(path, json.dumps(doc, sort_keys=True, indent=2, allow_nan=False) + "\n")


def _parse(text: str, path: str | Path | None) -> dict[str, Any]:
    """The JSON document of a model file, its format and version checked."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"not valid JSON ({exc.msg}, column {exc.colno})", path=path, line=exc.lineno) from None
    if not isinstance(doc, dict):
        raise ModelFileError(f"not a {FORMAT} file (the JSON is a {type(doc).__name__}, not an object)", path=path)
    if doc.get("format") == UNTRAINED_FORMAT:
        raise ModelFileError(f"no model: its fold was not trained ({doc.get('reason', 'no reason given')})", path=path)
    if doc.get("format") != FORMAT:
        raise ModelFileError(f"not a {FORMAT} file (format={doc.get('format')!r})", path=path)
    if doc.get("version") != VERSION:
        raise ModelFileError(f"unsupported {FORMAT} version {doc.get('version')!r} (this reads {VERSION})", path=path)
    return doc


def _section(doc: dict[str, Any], key: str, path: str | Path | None) -> Any:
    if key not in doc:
        raise ModelFileError(f"no {key!r} entry", path=path)
    return doc[key]


def loads_model(text: str, *, path: str | Path | None = None) -> SEDS:
    """Inverse of :func:`dumps_model`; ``path`` (if given) names the file in errors.

    Raises:
        ModelFileError: the text is not a model file this package wrote.
    """
    doc = _parse(text, path)
    params = _section(doc, "estimator_params", path)
    mix = _section(doc, "mixture", path)
    stats = _section(doc, "fit_stats", path)
    if not (isinstance(params, dict) and isinstance(mix, dict) and isinstance(stats, dict)):
        raise ModelFileError("'estimator_params', 'mixture' and 'fit_stats' must be JSON objects", path=path)
    # n_samples is optional (None when unknown); everything else is required.
    missing = [k for k in _MIXTURE_KEYS if k not in mix] + [k for k in _STATS_KEYS if k not in stats and k != "n_samples"]
    if missing:
        raise ModelFileError(f"missing entries {missing}", path=path)
    attrs: dict[str, Any] = {attr: mix[key] for key, attr in _MIXTURE_KEYS.items()}
    attrs.update({attr: stats.get(key) for key, attr in _STATS_KEYS.items()})
    attrs["n_features_in_"] = _section(doc, "n_features", path)
    attrs["y_1d_"] = bool(_section(doc, "y_1d", path))
    try:
        model = SEDS.from_fitted_attributes(params, attrs)
    except TypeError as exc:
        raise ModelFileError(f"bad estimator_params ({exc})", path=path) from None
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ModelFileError(f"the mixture does not make a model ({exc})", path=path) from None
    model.provenance_ = doc.get("provenance", {})
    return model


def _read_text(path: str | Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ModelFileError("no such model file (run the fit stage first?)", path=path) from None
    except UnicodeDecodeError:
        raise ModelFileError("not a text file (not UTF-8)", path=path) from None
    except OSError as exc:
        raise ModelFileError(f"cannot read the model file ({exc.strerror or exc})", path=path) from None


def load_model(path: str | Path) -> SEDS:
    """Read a model file written by :func:`save_model`; the result predicts identically.

    Raises:
        ModelFileError: the file is missing, unreadable or not a model file.
    """
    return loads_model(_read_text(path), path=path)


def read_provenance(path: str | Path) -> dict[str, Any]:
    """``{"estimator_params": ..., "provenance": ...}`` of a model file, as stored (for reports).

    Only the format, the version and these two entries are checked; the
    mixture is not rebuilt.

    Raises:
        ModelFileError: the file is missing, unreadable, not a model file, or
            lacks ``estimator_params``.
    """
    doc = _parse(_read_text(path), path)
    params = _section(doc, "estimator_params", path)
    if not isinstance(params, dict):
        raise ModelFileError("'estimator_params' must be a JSON object", path=path)
    return {"estimator_params": params, "provenance": doc.get("provenance", {})}
