towers:
  - {id: T1, type: JG3, height: 36.0, lat: 128.2, lon: 112.9, ground_alt: 86.0}
