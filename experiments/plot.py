"""Plots of the experiment results (matplotlib, Agg backend: no display needed).

    time_vs_size(records, Path("results/table1_time_vs_size.png"))
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

MARKERS = ("o", "s", "^", "D", "v", "P")
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _positive(value: Any) -> float | None:
    """``value`` as a float if it is a positive number, else None (log axes)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if number > 0 else None


def time_vs_size(records: Iterable[Mapping[str, Any]], path: Path, title: str = "",
                 x_key: str = "product_states", y_key: str = "solver_s") -> int:
    """Log-log scatter of ``y_key`` against ``x_key``: one colour per engine, one marker per
    input.  Records without a positive x and y (timeouts, trivial answers) are left out; the
    number of points drawn is returned."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    records = list(records)
    series: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for record in records:
        x, y = _positive(record.get(x_key)), _positive(record.get(y_key))
        if x is not None and y is not None:
            series.setdefault((str(record["engine"]), str(record["input"])), []).append((x, y))
    engines = sorted({str(record["engine"]) for record in records})     # stable colours
    inputs = sorted({str(record["input"]) for record in records})
    figure, axes = plt.subplots(figsize=(7, 5), dpi=110)
    for (engine, source), points in sorted(series.items()):
        xs, ys = zip(*points)
        axes.scatter(xs, ys, label=f"{source}, {engine}", alpha=0.75, s=28,
                     color=COLORS[engines.index(engine) % len(COLORS)],
                     marker=MARKERS[inputs.index(source) % len(MARKERS)])
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel(x_key.replace("_", " "))
    axes.set_ylabel(y_key.removesuffix("_s").replace("_", " ") + " time (s)")
    axes.set_title(title)
    axes.grid(True, which="major", alpha=0.3)
    if series:
        axes.legend()
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return sum(len(points) for points in series.values())


def largest_solved(best: Mapping[tuple[str, str], float], path: Path, title: str = "") -> None:
    """Grouped bars, log scale: for each family (first key) the largest number of states an
    engine (second key) solved within the limits."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = list(dict.fromkeys(family for family, _ in best))
    engines = sorted({engine for _, engine in best})
    width = 0.8 / max(len(engines), 1)
    figure, axes = plt.subplots(figsize=(7, 4), dpi=110)
    for j, engine in enumerate(engines):
        xs = [i + (j - (len(engines) - 1) / 2) * width for i, f in enumerate(families)
              if (f, engine) in best]
        ys = [best[(f, engine)] for f in families if (f, engine) in best]
        bars = axes.bar(xs, ys, width, label=engine, color=COLORS[j % len(COLORS)])
        axes.bar_label(bars, labels=[f"{y:,.0f}" for y in ys], fontsize=7, rotation=90,
                       padding=2)
    axes.set_yscale("log")
    axes.set_xticks(range(len(families)), families)
    axes.set_ylabel("states of the largest instance solved")
    axes.set_title(title)
    axes.grid(True, axis="y", which="major", alpha=0.3)
    axes.legend()
    axes.margins(y=0.25)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
