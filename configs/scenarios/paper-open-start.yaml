# The article's experiment 2, two towers in (0,0,0)-(36,36,24), goal (20,18,14) on the
# mid-upper part of the inspected tower. Open start: no narrow space on the way.
# The towers are their bounding blocks (the article draws them as solid bodies in Rviz):
# tower 1's lower body fills the L-shaped block up to 12 m, leaving the 1.2 m gaps along
# x = 0 and y = 0; tower 2, the inspected one, stands 1.5 m beyond the goal.
scenario: paper-open-start
bounds: {min: [0, 0, 0], max: [36, 36, 24]}
start: [22, 2, 0.2]
goal: [20, 18, 14]
boxes:
  - [[1.2, 1.2, 0], [20, 11.5, 12]]     # tower 1 along x
  - [[1.2, 1.2, 0], [11.5, 20, 12]]     # tower 1 along y
  - [[21.5, 14, 0], [26, 22, 24]]       # tower 2, inspected at (20, 18, 14)
planner: {name: bilayered, step: 0.3, dh: 0.3, goal_tolerance: 0.3}  # the default (docs/planning.md)
