"""O+C: the CMMS on top of an OMMS (SPEC §6): candidates, connection,
release, and the planner that sequences them."""
