"""The numbers the paper reports, each with where it says so (Iida et al., Secs. 4.1-4.2)."""

PAPER = {
    # Sec. 4.1: "AE-GSBFN achieved G 18 times for 20 repetitions, but A-GSBFN achieved only 9 times".
    "maze_success": {"ae": 18, "a": 9, "runs": 20},
    # Captions of Figs. 6 and 7: units (actor, critic) of one successful run of each method.
    "maze_fig_counts": {"ae": (243, 247), "a": (270, 278)},
    # Sec. 4.2: "The number of basis functions in the 2922th trial were 72 in both actor and critic".
    "humanoid_counts": (72, 72),  # actor, critic at trial PAPER_TRIAL["humanoid"]
}

PAPER_TRIAL = {"humanoid": 2922}
"""The trial at which the paper reports a basis count (Sec. 4.2)."""
