"""The model protocol of the classifiers, and how they evaluate a model.

Models follow :class:`DSModel` (``predict`` = the GMR mean velocity
``f_i(x)``, ``conditional_logpdf`` = ``log p(xdot | x)``). A model that also
has ``gmr_params()`` (see :class:`carefulness.ds.gmr.GMRParams`) is evaluated
through the fast 1-D GMR :class:`carefulness.ds.gmr.GMR1D`; that path is
checked against ``predict`` / ``conditional_logpdf`` when the classifier is
built and dropped (with a warning) if they disagree. No file I/O.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from carefulness.ds.gmr import GMR1D

__all__ = ["DSModel", "ModelEvaluator"]

FloatArray = NDArray[np.float64]


@runtime_checkable
class DSModel(Protocol):
    """A 1-D dynamical-system model ``xdot = f(x)`` with a conditional density.

    Optional fast path: a method ``gmr_params() -> GMRParams | tuple`` giving
    the 1-D GMR's arrays (see :class:`carefulness.ds.gmr.GMRParams`).
    """

    def predict(self, X: FloatArray) -> FloatArray:
        """``f(x)`` [m/s] (GMR mean velocity) at ``X`` [m], shape (n, 1) -> (n, 1)."""
        ...

    def conditional_logpdf(self, X: FloatArray, Xdot: FloatArray) -> FloatArray:
        """``log p(xdot | x)`` [log(s/m)] at ``X``, ``Xdot`` (n, 1) -> (n,)."""
        ...


class ModelEvaluator:
    """One model's ``f(x)`` [m/s] and ``log p(xdot | x)``, scalar and vectorised.

    With ``gmr_params()`` the four callables are those of a
    :class:`carefulness.ds.gmr.GMR1D` (checked at ``check_points``, default
    its :meth:`~carefulness.ds.gmr.GMR1D.probe_points`, against the model's
    own methods: rtol 1e-9); otherwise, or where the check fails, they call
    the model's ``predict`` / ``conditional_logpdf``.

    Attributes:
        model: the model.
        gmr: the fast evaluator, or None.
        fast_f: whether ``f_scalar``/``f_vec`` use ``gmr``.
        fast_logpdf: whether ``logpdf_scalar``/``logpdf_vec`` use ``gmr``.
        f_scalar: ``x [m] -> f(x) [m/s]`` (Python floats).
        f_vec: ``x -> f(x)``, any array shape.
        logpdf_scalar: ``(x, xdot) -> log p(xdot | x)`` (Python floats).
        logpdf_vec: the same over arrays of one common shape.
    """

    f_scalar: Callable[[float], float]
    f_vec: Callable[[ArrayLike], FloatArray]
    logpdf_scalar: Callable[[float, float], float]
    logpdf_vec: Callable[[ArrayLike, ArrayLike], FloatArray]

    def __init__(self, model: DSModel, check_points: ArrayLike | None = None) -> None:
        self.model = model
        self.gmr: GMR1D | None = None
        self.fast_f = False
        self.fast_logpdf = False
        self._x11 = np.zeros((1, 1))
        self._xd11 = np.zeros((1, 1))
        getter = getattr(model, "gmr_params", None)
        if getter is not None:
            self.gmr = GMR1D(getter())
            self.fast_f = True
            self.fast_logpdf = self.gmr.has_logpdf
            self._check(check_points)
        gmr = self.gmr
        self.f_scalar = gmr.f_scalar if self.fast_f else self._model_f_scalar
        self.f_vec = gmr.f_vec if self.fast_f else self._model_f_vec
        self.logpdf_scalar = gmr.logpdf_scalar if self.fast_logpdf else self._model_logpdf_scalar
        self.logpdf_vec = gmr.logpdf_vec if self.fast_logpdf else self._model_logpdf_vec

    def _check(self, pts: ArrayLike | None) -> None:
        """Drop the fast paths that disagree with the model's own methods (with a warning)."""
        gmr = self.gmr
        pts = gmr.probe_points() if pts is None else pts
        pts = np.asarray(pts, float).ravel()
        ref = np.asarray(self.model.predict(pts[:, None]), float).ravel()
        mine = gmr.f_vec(pts)
        if not np.allclose(mine, ref, rtol=1e-9, atol=1e-12):
            warnings.warn(
                "gmr_params() disagrees with predict(); using predict() for f(x)",
                RuntimeWarning,
                stacklevel=3,
            )
            self.fast_f = False
            self.fast_logpdf = False
            return
        if self.fast_logpdf:
            xd = mine + np.linspace(-0.2, 0.2, pts.size)
            ref_l = np.asarray(self.model.conditional_logpdf(pts[:, None], xd[:, None]), float).ravel()
            if not np.allclose(gmr.logpdf_vec(pts, xd), ref_l, rtol=1e-9, atol=1e-9):
                warnings.warn(
                    "gmr_params() disagrees with conditional_logpdf(); using the model's method",
                    RuntimeWarning,
                    stacklevel=3,
                )
                self.fast_logpdf = False

    # -- through the model's own methods -------------------------------------
    def _model_f_scalar(self, x: float) -> float:
        self._x11[0, 0] = x
        return float(self.model.predict(self._x11)[0, 0])

    def _model_f_vec(self, x: ArrayLike) -> FloatArray:
        x = np.asarray(x, float)
        return np.asarray(self.model.predict(x.reshape(-1, 1)), float).reshape(x.shape)

    def _model_logpdf_scalar(self, x: float, xdot: float) -> float:
        self._x11[0, 0] = x
        self._xd11[0, 0] = xdot
        return float(np.asarray(self.model.conditional_logpdf(self._x11, self._xd11)).ravel()[0])

    def _model_logpdf_vec(self, x: ArrayLike, xdot: ArrayLike) -> FloatArray:
        x = np.asarray(x, float)
        xdot = np.asarray(xdot, float)
        return np.asarray(
            self.model.conditional_logpdf(x.reshape(-1, 1), xdot.reshape(-1, 1)), float
        ).reshape(x.shape)
