"""The work cell's geometry: the collision scene (table, obstacles,
attached objects, the cable), the tool and the slider as objects."""
