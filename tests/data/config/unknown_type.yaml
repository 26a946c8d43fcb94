towers:
  - {id: T1, type: JG3, height: 36, lat: 28.2012, lon: 112.9386, ground_alt: 86, heading: 60}
  - {id: T2, type: XYZ9, height: 39, lat: 28.2029144, lon: 112.9419520, ground_alt: 92.5, heading: 60}
