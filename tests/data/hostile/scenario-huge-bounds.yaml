scenario: huge
bounds: {min: [0, 0, 0], max: [3600000, 3600000, 24000]}
start: [22, 2, 0.2]
goal: [20, 18, 14]
