"""Parallel-jaw grasp databases of the tool and the slider, cached on disk."""
