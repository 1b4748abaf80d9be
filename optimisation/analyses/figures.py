"""Figure helpers for the paper analyses (matplotlib Figure objects, Agg backend)."""

from __future__ import annotations

from pathlib import Path


def save_figure(fig, path: Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG at ``path`` (folders created) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
