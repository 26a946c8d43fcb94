# JG3 is built for 18-48 m total height.
towers:
  - {id: T1, type: JG3, height: 60, lat: 28.2012, lon: 112.9386, ground_alt: 86, heading: 60}
