"""Seeds for the sub-queries of a plan, derived from the task seed so that
every RRT query of a plan is reproducible and independent of the others."""

import hashlib


def derive_seed(seed: int, index: int) -> int:
    digest = hashlib.sha256(f"{int(seed)}:{int(index)}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1
