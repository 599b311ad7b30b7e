"""Shared figure plumbing: a headless backend, one style, byte-stable PNG output."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ...core.files import atomic_write_bytes  # noqa: E402
from ..kit import METHOD_LABEL  # noqa: E402

METHOD_STYLE = {
    "ae": {"label": METHOD_LABEL["ae"], "color": "#c0392b", "linestyle": "-"},
    "a": {"label": METHOD_LABEL["a"], "color": "#2c3e50", "linestyle": ":"},
    "grid": {"label": METHOD_LABEL["grid"], "color": "#7f8c8d", "linestyle": "--"},
}
ACTOR_COLOR = "#e67e22"
CRITIC_COLOR = "#2471a3"

plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": 100,
                     "svg.hashsalt": "gsbfn"})


def save(fig, out: str | Path):
    """PNG bytes depend only on the drawing (matplotlib writes no time into PNGs)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    atomic_write_bytes(out, buf.getvalue())


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over `window` trials along the last axis (shorter at the start)."""
    x = np.asarray(x, dtype=np.float64)
    c = np.cumsum(x, axis=-1)
    out = np.empty_like(c)
    w = min(window, x.shape[-1])
    out[..., :w] = c[..., :w] / np.arange(1, w + 1)
    out[..., w:] = (c[..., w:] - c[..., :-w]) / w
    return out


def smoothing_window(n_trials: int) -> int:
    return max(1, n_trials // 50)
