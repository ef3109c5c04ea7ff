"""Dynamical systems learned from demonstrations: GMM, GMR, SEDS, rollouts, model files.

Public API::

    SEDS(n_components=3, objective="likelihood"|"mse", max_iter=1000, tol=1e-7,
         reg=1e-4, eps=1e-3, init="gmm"|"likelihood", n_init=1,
         random_state=None)
        .fit(X, Xdot) -> self; .predict(X); .velocity(X) -> (n, d); .score(X, Xdot)
        .conditional_logpdf(X, Xdot) -> (n,); .joint_logpdf(X, Xdot) -> (n,)
        .gmr_terms(X) -> (h (n, K), f_k (n, K, d)); .constraint_report()
    select_n_components_bic(X, Xdot, k_range, *, criterion_model="seds"|"gmm", **kw) -> (k, table)
    rollout(model, x0, dt, n_steps=None, *, tol=None, max_steps=100000, method="rk4") -> (T, m, d)
    save_model(model, path, *, provenance) / load_model(path) -> SEDS
    gmr, gmr_terms, gmr_conditional_logpdf   (generic full-covariance mixtures)
    lasa.load_shape(name) -> [Demo]; lasa.SHAPES     (the LASA handwriting data)
"""

from .gmr import gmr, gmr_conditional_logpdf, gmr_terms
from .modelfile import dumps_model, load_model, loads_model, save_model
from .rollout import rollout
from .seds import SEDS, select_n_components_bic

__all__ = [
    "SEDS",
    "dumps_model",
    "gmr",
    "gmr_conditional_logpdf",
    "gmr_terms",
    "load_model",
    "loads_model",
    "rollout",
    "save_model",
    "select_n_components_bic",
]
