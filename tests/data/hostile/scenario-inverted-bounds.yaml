scenario: inverted
bounds: {min: [10, 0, 0], max: [0, 36, 24]}
start: [2, 2, 0.2]
goal: [5, 18, 14]
