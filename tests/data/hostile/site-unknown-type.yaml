towers:
  - {id: T1, type: NOPE, height: 36.0, lat: 28.2, lon: 112.9, ground_alt: 86.0, heading: 0}
