"""Fig. 3: the pipeline, drawn from the workflow's own rule graph (no graphviz needed)."""

from __future__ import annotations

from pathlib import Path

from carefulness.figures.style import pyplot, save

__all__ = ["rulegraph_figure"]


def rulegraph_figure(dot: str, stem: str | Path) -> None:
    """Fig. 3: the workflow's rule graph (``snakemake --rulegraph``), laid out in layers.

    Parses the DOT text snakemake prints (nodes with ``label = "rule"``, edges
    ``a -> b``) and draws it with matplotlib, so no graphviz install is needed.
    """
    import re

    skip = {"all", "rulegraph"}  # the target list and this figure's own input
    labels = {n: lb for n, lb in re.findall(r'^\s*(\d+)\[label = "([^"]+)"', dot, flags=re.M) if lb not in skip}
    edges = sorted({(a, b) for a, b in re.findall(r"^\s*(\d+) -> (\d+)", dot, flags=re.M)
                    if a in labels and b in labels})
    depth = {n: 0 for n in labels}
    for _ in range(len(labels)):
        for a, b in edges:
            depth[b] = max(depth[b], depth[a] + 1)
    layers: dict[int, list[str]] = {}
    for n in sorted(labels, key=lambda n: (depth[n], labels[n])):
        layers.setdefault(depth[n], []).append(n)
    pos = {}
    for d, nodes in layers.items():
        for i, n in enumerate(nodes):
            pos[n] = ((i - (len(nodes) - 1) / 2) * 1.9, -d)
    plt = pyplot()
    width = max(len(v) for v in layers.values()) * 1.9 + 1
    fig, ax = plt.subplots(figsize=(max(6.0, width * 1.1), 0.9 * (len(layers) + 1)))
    for a, b in edges:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate("", xy=(x1, y1 + 0.18), xytext=(x0, y0 - 0.18),
                    arrowprops=dict(arrowstyle="->", color="0.45", lw=0.8))
    for n, (x, y) in pos.items():
        ax.text(x, y, labels[n], ha="center", va="center", fontsize=8,
                bbox=dict(boxstyle="round,pad=0.35", fc="#eef3fb", ec="#4a6fa5"))
    ax.set_xlim(-width / 2, width / 2)
    ax.set_ylim(-len(layers), 0.6)
    ax.axis("off")
    fig.suptitle("Fig. 3: the pipeline (snakemake --rulegraph)", fontsize=9)
    save(fig, stem)


