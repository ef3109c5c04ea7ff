"""Matplotlib set-up shared by every figure: headless, deterministic files.

Figures are written as PNG and SVG with no timestamps or random ids, so the
same inputs give byte-identical files. Figures made from the synthetic demo
cohort carry a visible mark saying so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from carefulness.io import atomic

COLORS = {"not_careful": "#1f77b4", "careful": "#ff7f0e"}
NAMES = {"not_careful": "not careful (empty)", "careful": "careful (full)"}
SYNTHETIC_MARK = "SYNTHETIC demo cohort: not real captures"


def pyplot():
    """Import matplotlib with the Agg backend and deterministic settings."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "svg.hashsalt": "carefulness",
            "svg.fonttype": "path",
            "figure.dpi": 100,
            "savefig.dpi": 150,
            "font.size": 9,
            "axes.spines.top": False,
            "axes.spines.right": False,
        }
    )
    return plt


def mark_synthetic(fig: Any, synthetic: bool) -> None:
    """Stamp the figure when it was made from synthetic data."""
    if synthetic:
        # Below everything (bbox_inches="tight" keeps it in the file).
        fig.text(0.5, -0.06, SYNTHETIC_MARK, ha="center", va="top", fontsize=8, color="#b00020")


def save(fig: Any, path_stem: str | Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.svg`` atomically, without timestamps."""
    import matplotlib.pyplot as plt

    out = []
    stem = Path(path_stem)
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        meta = {"Date": None} if fmt == "svg" else {"Software": None}
        with atomic.atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt, metadata=meta, bbox_inches="tight")
        out.append(path)
    plt.close(fig)
    return out
