"""Timing a plan: a result's joint path as a trajectory a robot controller
can execute (`tetherplan export`)."""
