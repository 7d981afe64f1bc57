"""The planners (O, O+C, H) over a task's work cell, and the types they
produce; `registry` picks one by name."""
