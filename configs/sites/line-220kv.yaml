# A 220 kV single-circuit line of seven towers in the hills east of Changsha, Hunan.
# Format reference: docs/site-format.md. Units: m, deg (heading clockwise from north).
# Spans 330-440 m; the line turns 25 deg right at the tension tower N4, whose heading
# is the bisector of its two spans; ground altitude rises from 86 m to 128 m AMSL.
name: line-220kv-changsha-east

# Take-off point, on the ground next to N1 (omit to use the first tower's base).
home: {lat: 28.2011100, lon: 112.9385100, alt: 86.0}

towers:
  - {id: N1, type: JG3, height: 36.0, lat: 28.2012000, lon: 112.9386000, ground_alt: 86.0, heading: 60.0}
  - {id: N2, type: ZM, height: 39.0, lat: 28.2029144, lon: 112.9419520, ground_alt: 92.5, heading: 60.0}
  - {id: N3, type: ZB, height: 42.0, lat: 28.2048092, lon: 112.9456570, ground_alt: 104.0, heading: 60.0}
  - {id: N4, type: JG3, height: 33.0, lat: 28.2063881, lon: 112.9487445, ground_alt: 117.0, heading: 72.5}
  - {id: N5, type: ZM, height: 45.0, lat: 28.2067023, lon: 112.9528035, ground_alt: 128.0, heading: 85.0}
  - {id: N6, type: GG, height: 40.0, lat: 28.2069614, lon: 112.9561521, ground_alt: 121.5, heading: 85.0}
  - {id: N7, type: JG3, height: 36.0, lat: 28.2073068, lon: 112.9606170, ground_alt: 109.0, heading: 85.0}

lines:
  - id: L1
    towers: [N1, N2, N3, N4, N5, N6, N7]
    voltage: 220          # kV (alias of voltage_kv)
    sag: 10.0             # m, mid-span sag of the phase conductors
    conductor_weight: 13.2   # N/m, LGJ-400/35
    conductor_diameter: 0.0268

uav:
  size: [0.9, 0.9, 0.45]   # m: a DJI M300-class quadcopter with propellers
  cruise_speed: 5.0        # m/s
  max_speed: 12.0          # m/s
  max_heading_angle: 90.0  # deg (phi of the article)

safety:
  tower_clearance: 3.0         # m to tower steel
  conductor_clearance: {220: 5.0}   # kV -> m, overrides that class of the default table
  positioning_uncertainty: 0.1 # m, RTK
  max_altitude_agl: 120.0
  geofence_margin: 30.0

planner:
  name: bilayered   # the default (docs/planning.md); "layered" is the article's literal method
  step: 0.3         # the finest step: each leg scales it to its search box
  seed: 0

inspection:
  standoff: 6.0
  hold_time: 2.0
