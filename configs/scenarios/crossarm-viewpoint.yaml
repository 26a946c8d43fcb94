# Ours: a viewpoint between the crossarm and the conductors of the same 30 m JG3 tension
# tower (as in tension-both-sides.yaml): under crossarm A, beside the A tension string,
# above the B phase's ahead string and conductor, inside the space closed by the A jumper
# (y = 6) and the body. Obstacles are grown by tower_clearance = 0.5 m. The start is on
# the ground on the back side, on the C phase's side: no straight line reaches the goal.
scenario: crossarm-viewpoint
bounds: {min: [-20, -16, 0], max: [20, 16, 36]}
start: [-15, -12, 0.2]
goal: [3.0, 3.4, 22.3]
towers:
  - {type: JG3, height: 30, x: 0, y: 0, heading: 90}
tower_clearance: 0.5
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
