# the flow mapping on line 3 is never closed; the parser notices at line 4, column 5
towers:
  - {id: T1, type: JG3, height: 36, lat: 28.2012
  - {id: T2}
