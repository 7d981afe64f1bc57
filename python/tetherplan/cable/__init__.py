"""The cable as the planners see it: the angle-accumulation metric A_cc
(paper Eqs. 2-4, SPEC §4) over the core."""
