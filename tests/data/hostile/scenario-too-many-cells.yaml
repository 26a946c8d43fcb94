scenario: cells
bounds: {min: [0, 0, 0], max: [4000, 4000, 4000]}
start: [22, 2, 0.2]
goal: [20, 18, 14]
planner: {step: 0.01}
