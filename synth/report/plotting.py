"""Matplotlib set-up shared by the report's figure modules (headless backend, reproducible PNGs)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["DPI", "pyplot", "save"]

#: Resolution of every report figure.
DPI = 100


def pyplot():
    """``matplotlib.pyplot`` on the headless Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, plt, outdir: Path, name: str) -> str:
    """Write ``fig`` to ``outdir / name`` without a software stamp (byte-identical reruns); return ``name``."""
    fig.tight_layout()
    fig.savefig(outdir / name, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return name
