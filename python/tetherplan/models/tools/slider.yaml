# The cable slider of SPEC §3: a box the cable runs through along its local
# z axis. Released, it clamps the cable; gripped, the cable slides freely.
name: slider
mass: 0.05
shapes:
  - {kind: box, size: [0.04, 0.04, 0.05], center: [0.0, 0.0, 0.0]}
# The hole's axis: grasps close the jaws across it, on the side faces.
bore_axis: [0.0, 0.0, 1.0]
