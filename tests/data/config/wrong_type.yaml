towers:
  - {id: T1, type: JG3, height: tall, lat: 28.2012, lon: 112.9386, ground_alt: 86, heading: 60}
