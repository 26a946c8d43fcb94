# The article's experiment 1: free-space growth, no goal, stop at 2000 nodes.
scenario: paper-free-growth
bounds: {min: [0, 0, 0], max: [30, 30, 6]}
start: [15, 15, 0.2]
goal: null
max_nodes: 2000
planner: {name: layered, step: 0.3, dh: 0.3}  # no goal: the article's own tree
