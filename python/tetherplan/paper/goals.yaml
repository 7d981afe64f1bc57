# The seven goal poses of the paper's benchmarks (SPEC §9), used by the
# tasks in tasks/ by number: `goals: [1, 6, 3]` means g1, g6, g3 below.
#
# A pose is the tool frame in the world (SPEC §1): position = the tool body
# centre; rotation = rows of a 3x3 matrix whose FIRST COLUMN is the tip
# direction (tool +x, tail -> tip) in the world. Each orientation is the rest
# orientation (tip straight down, tool y along world +y; docs/task_format.md)
# turned by the smallest rotation that points the tip in the goal direction,
# so that the hand swings with the tool the short way (g3 alone is also
# turned half a turn about its own axis, see there).
#
# Positions spread over the dual-arm region around the balancer B = (0.45,
# 0, 1.80) and the rest pose (tool centre (0.45, 0, 1.19)): x 0.35-0.52,
# y -0.18-0.08, z 1.05-1.40, every two at least 0.12 apart. The tail point T
# stays 0.34 m or more below B and within 0.19 m of the vertical under it, so
# the balancer cable goes up from T and stays plausible. The tips cover down,
# forward, left, right and three diagonals (forward-down, left-down,
# forward-right). Each pose is reachable by the right arm and collision-free
# with the tool in the hand for 519-1024 of the 2402 grasps of the grasp
# database, and every Table I task keeps 60-350 grasps that work at the
# start and at all its goals (benchmarks/paper/check_goals.py prints the
# counts).
format: tetherplan.goals/1
description: Goal poses of the paper's Table I benchmarks (tetherplan SPEC §9).
goals:
  # 1: tip DOWN, like the rest pose but 0.09 lower and to the right: the
  # tool lowered towards a work piece (tip 0.09 above the table). The cable
  # stays nearly straight above the tail (bending 11 degrees): the reference
  # case.
  - name: g1
    position: [0.40, -0.10, 1.10]
    rotation: [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
  # 2: tip FORWARD (horizontal, away from the robot), in front of the right
  # shoulder at mid height, further out than the balancer: the cable leaves
  # the tail backwards and turns up to B (bending 96 degrees). The tool frame
  # is aligned with the world frame.
  - name: g2
    position: [0.50, -0.10, 1.25]
    rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  # 3: tip LEFT (+y), the right arm reaching across to the left of the
  # balancer: the tail points right (bending 93 degrees). Besides the short
  # swing from the rest pose the tool is turned half a turn about its own
  # axis (tool y down): with the plain short swing no side grasp (approach
  # across the body) was common to the start, g3 and the other goals of
  # benchmarks 1-3; turned, 44-90 are, and 134-352 grasps in all.
  - name: g3
    position: [0.40, 0.08, 1.20]
    rotation: [[0, 0, -1], [1, 0, 0], [0, -1, 0]]
  # 4: tip RIGHT (-y), high on the right arm's own side, opposite to g3
  # (g3 -> g4 in benchmark 3 turns the tool half a turn about the vertical).
  # Bending 82 degrees.
  - name: g4
    position: [0.42, -0.18, 1.30]
    rotation: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
  # 5: DIAGONAL forward-down (45 degrees), the lowest and furthest forward,
  # the tail right under the balancer, the tip 0.075 above the table: a tool
  # pressed forward-down onto a work piece. Bending 46 degrees.
  - name: g5
    position: [0.52, 0.00, 1.05]
    rotation: [[0.70710678, 0, 0.70710678], [0, 1, 0], [-0.70710678, 0, 0.70710678]]
  # 6: DIAGONAL left-down (45 degrees), high, close to the robot and left of
  # the centre line, the tail pointing up-right: the highest tail (1.46),
  # so the shortest cable to B. Bending 52 degrees.
  - name: g6
    position: [0.35, 0.05, 1.38]
    rotation: [[0, 0, 1], [0.70710678, 0.70710678, 0], [-0.70710678, 0.70710678, 0]]
  # 7: DIAGONAL forward-right (horizontal, 45 degrees between forward and
  # right), high and close to the robot near the right shoulder: the tail
  # points back-left, the furthest from the vertical under B (0.18), the
  # largest bending (103 degrees).
  - name: g7
    position: [0.35, -0.12, 1.40]
    rotation: [[0.70710678, 0.5, 0.5], [-0.70710678, 0.5, 0.5], [0, -0.70710678, 0.70710678]]
