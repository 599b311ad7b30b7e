"""The paper's figures, one module per family; FIGURES maps a figure's name to its function."""

from .humanoid import fig8_standup, fig9_model, fig10_stages, fig11_bases
from .maze import fig3_maze, fig4_reward, fig5_steps, fig6_bases_ae, fig7_bases_a

FIGURES = {
    "fig3_maze": fig3_maze,
    "fig4_reward": fig4_reward,
    "fig5_steps": fig5_steps,
    "fig6_bases_ae": fig6_bases_ae,
    "fig7_bases_a": fig7_bases_a,
    "fig8_standup": fig8_standup,
    "fig9_model": fig9_model,
    "fig10_stages": fig10_stages,
    "fig11_bases": fig11_bases,
}
