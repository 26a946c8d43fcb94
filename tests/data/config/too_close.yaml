# T2 stands 2 m east of T1: their bases overlap.
towers:
  - {id: T1, type: JG3, height: 36, lat: 28.2012, lon: 112.9386, ground_alt: 86, heading: 60}
  - {id: T2, type: ZM, height: 39, lat: 28.2012, lon: 112.93862, ground_alt: 86, heading: 60}
