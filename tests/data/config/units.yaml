# Numbers may carry a unit: converted to m, deg, m/s, s.
towers:
  - {id: T1, type: JG3, height: 0.036 km, lat: 28.2012 deg, lon: 112.9386, ground_alt: 8600 cm, heading: -30}
uav:
  cruise_speed: 18 km/h
safety:
  conductor_clearance: {220: 6.5, 1100: 10}
planner:
  name: layered-goalbias
  alpha: 50
  goal_bias: 0.05
  connect_goal: true
