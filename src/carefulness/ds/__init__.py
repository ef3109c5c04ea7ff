"""Dynamical systems learned from demonstrations: GMM, GMR, SEDS, rollouts.

The numeric core: no file I/O (model files are :mod:`carefulness.io.modelfile`).

Public API::

    SEDS(n_components=3, objective="likelihood"|"mse", max_iter=1000, tol=1e-7,
         reg=1e-4, eps=1e-3, init="gmm"|"likelihood", n_init=1,
         random_state=None)
        .fit(X, Xdot) -> self; .predict(X); .velocity(X) -> (n, d); .score(X, Xdot)
        .conditional_logpdf(X, Xdot) -> (n,); .joint_logpdf(X, Xdot) -> (n,)
        .gmr_terms(X) -> (h (n, K), f_k (n, K, d)); .gmr_params() -> GMRParams (1-D)
        .velocity_function(); .constraint_report(); SEDS.from_fitted_attributes(params, attrs)
    select_n_components_bic(X, Xdot, k_range, *, criterion_model="seds"|"gmm", **kw) -> (k, table)
    rollout(model, x0, dt, n_steps=None, *, tol=None, max_steps=100000, method="rk4") -> (T, m, d)
    gmr, gmr_terms, gmr_conditional_logpdf   (generic full-covariance mixtures)
    GMR1D(GMRParams)                         (the fast 1-D evaluator: f_scalar, f_vec,
                                              logpdf_scalar, logpdf_vec)
    lasa.load_shape(name) -> [Demo]; lasa.SHAPES     (the LASA handwriting data)
"""

from .gmr import GMR1D, GMRParams, gmr, gmr_conditional_logpdf, gmr_terms
from .rollout import rollout
from .seds import SEDS, select_n_components_bic

__all__ = [
    "GMR1D",
    "GMRParams",
    "SEDS",
    "gmr",
    "gmr_conditional_logpdf",
    "gmr_terms",
    "rollout",
    "select_n_components_bic",
]
