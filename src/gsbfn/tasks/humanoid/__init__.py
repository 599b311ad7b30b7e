"""The HOAP-1-like humanoid stand-up task (Sec. 4.2 of the paper), simulated with DART (env.py;
model.py and render.py import no DART)."""

STATE_NAMES = ("θ_W", "θ̇_W", "θ_K", "θ̇_K", "θ_A", "θ̇_A", "θ_P", "θ̇_P")
"""The entries of the state s of Eq. (15), in its order."""
