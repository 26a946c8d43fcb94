towers:
  - {id: T1, type: JG3, height: 36.0, lat: 28.2012, lon: 112.9386, ground_alt: 86.0, heading: 60.0}
inspection: {standoff: -5}
