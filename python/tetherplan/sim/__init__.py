"""Replay of result files in PyBullet with a simulated cable (SPEC §10).
In progress: the cable model (cable.py) is here; the replay of a result,
its report and the rendering are not built yet."""
