# Ours: a 30 m JG3 dry-type tension tower with its conductors leaving on both sides.
# The tower's x axis (the line) points east (heading 90). Conductors are straight keep-out
# boxes near the tower (within 20 m of it the sag of a ~300 m span is under 1 m, which
# the boxes' 1.15 m height covers): phases A (y = +6) and C (y = -6) at the 23.15 m
# clamps, B (y = 0) at 21.65 m, the jumpers of A and C under their crossarms, the two
# ground wires over the peak. Every obstacle is grown by tower_clearance = 1 m.
# The viewpoint sits in the 3 m gap between phases A and B on the ahead side; the start
# is on the ground on the back side, across the line.
scenario: tension-both-sides
bounds: {min: [-20, -16, 0], max: [20, 16, 36]}
start: [-16, -12, 0.2]
goal: [7.0, 3.0, 22.6]
towers:
  - {type: JG3, height: 30, x: 0, y: 0, heading: 90}
tower_clearance: 1.0
boxes:
  - [[4.1, 5.85, 22.15], [20, 6.15, 23.3]]        # A ahead
  - [[-20, 5.85, 22.15], [-4.1, 6.15, 23.3]]      # A back
  - [[4.1, -6.15, 22.15], [20, -5.85, 23.3]]      # C ahead
  - [[-20, -6.15, 22.15], [-4.1, -5.85, 23.3]]    # C back
  - [[4.74, -0.15, 20.65], [20, 0.15, 21.8]]      # B ahead
  - [[-20, -0.15, 20.65], [-4.74, 0.15, 21.8]]    # B back
  - [[-4.1, 5.85, 21.2], [4.1, 6.15, 23.15]]      # A jumper
  - [[-4.1, -6.15, 21.2], [4.1, -5.85, 23.15]]    # C jumper
  - [[-20, 3.9, 29.0], [20, 4.1, 30.15]]          # GW1
  - [[-20, -4.1, 29.0], [20, -3.9, 30.15]]        # GW2
planner: {name: bilayered, step: 0.3, dh: 0.3, goal_tolerance: 0.3}  # the default (docs/planning.md)
