"""The paper's figures, one module per family: FAMILY names each figure's module, figure(name) its
function. A family's module is imported only when one of its figures is drawn: the humanoid's
imports DART and numba, which the maze's figures, the pages and the tables (all of which import
figures.common) do not need."""

from __future__ import annotations

import importlib

FAMILY = {
    "fig3_maze": "maze",
    "fig4_reward": "maze",
    "fig5_steps": "maze",
    "fig6_bases_ae": "maze",
    "fig7_bases_a": "maze",
    "fig8_standup": "humanoid",
    "fig9_model": "humanoid",
    "fig10_stages": "humanoid",
    "fig11_bases": "humanoid",
}


def figure(name: str):
    """The function that draws figure `name` (a key of FAMILY)."""
    if name not in FAMILY:
        raise KeyError(f"figure {name!r}; allowed: {', '.join(FAMILY)}")
    return getattr(importlib.import_module(f"{__name__}.{FAMILY[name]}"), name)
