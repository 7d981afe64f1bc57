# The default tool of SPEC §3: an electric screwdriver-like handheld tool.
# Tool frame: origin at the body centre, +x from tail to tip.
name: screwdriver
mass: 0.6
# Where it rests on the table from (tool frame): the middle of its body.
center_of_mass: [0.0, 0.0, 0.0]
# The cable leaves the tail point straight backwards.
tail: [-0.11, 0.0, 0.0]
tail_normal: [-1.0, 0.0, 0.0]
# Its strain relief: the cable runs on straight for 5 cm, where no grasp may hold.
cable_exit: 0.05
shapes:
  - {kind: cylinder, radius: 0.022, length: 0.22, axis: x, center: [0.0, 0.0, 0.0]}
