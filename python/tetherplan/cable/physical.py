"""The physical cable and slider bore that the simulation builds and the
rope model (cable.rope) predicts: one set of numbers, so that the model and
the replay describe one cable."""

LINK_LENGTH = 0.02        # m, the simulated cable's segment and the rope's link
LINEAR_DENSITY = 0.08     # kg/m: a light power cable
BORE_CLEARANCE = 0.011    # m between the cable and the bore's ring (inner diameter 30 mm for a 4 mm cable)
# m: the ring's rods; a rounded lip, since thin rods let a cable bent 100
# degrees at the slider pop through in the simulation.
RING_ROD_RADIUS = 0.008
# Coulomb coefficient between the cable and the table: PyBullet combines two
# bodies' friction as their product, the simulated cable's 0.5 and the
# table's default 0.5.
CABLE_FRICTION = 0.5
TABLE_FRICTION = CABLE_FRICTION * 0.5
