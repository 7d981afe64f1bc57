"""The paper's experiments: its benchmark tasks (the goal catalogue and the
six Table I tasks) and its published figures, and their reproduction
(`tetherplan bench paper`, reproduce.py)."""

from pathlib import Path

HERE = Path(__file__).resolve().parent
TASKS = HERE / "tasks"
GOALS = HERE / "goals.yaml"

# (max, mean) A_cc in degrees per benchmark 1..6, SPEC §9.
PAPER_TABLE_I = {
    "omms+cmms": [(27.61, 6.06), (16.56, 2.89), (16.49, 2.20), (16.70, 2.31), (29.83, 6.02), (25.05, 4.48)],
    "omms": [(42.43, 16.88), (44.59, 17.88), (45.0, 22.16), (44.96, 24.38), (44.12, 23.64), (43.89, 27.25)],
    "handover": [(83.75, 27.14), (44.59, 14.21), (82.48, 19.95), (80.65, 23.55), (75.12, 26.95), (44.99, 18.74)],
}


def task_path(number: int) -> Path:
    return TASKS / f"bench{number}.yaml"
