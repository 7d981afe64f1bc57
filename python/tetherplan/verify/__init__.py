"""`tetherplan check`: a result re-validated from the file and the URDF
alone (NumPy FK, NumPy A_cc, PyBullet collisions). Imports no planner."""
