"""Seeds for the sub-queries of a plan, derived from the task seed so that
every RRT query of a plan is reproducible and independent of the others.

A seed is derived from its parent, a stage name and an index, each kept
apart in the hash: no two (stage, index) pairs share a stream, however many
grasps or gaps a stage counts (an offset scheme such as 10 + g and 20 + g
gave grasps g and g + 10 of two stages the same seed)."""

import hashlib


def derive_seed(seed: int, stage: str, index: int = 0) -> int:
    """A 63-bit seed for item `index` of `stage` under `seed`."""
    if not isinstance(stage, str) or not stage:
        raise ValueError(f"stage: expected a non-empty name, got {stage!r}")
    digest = hashlib.sha256(f"{int(seed)}|{stage}|{int(index)}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1
