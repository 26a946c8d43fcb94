towers:
  - {id: T1, type: JG3, height: "tall", lat: 28.2, lon: 112.9, ground_alt: 86.0}
