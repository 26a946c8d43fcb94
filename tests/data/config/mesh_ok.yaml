# A custom tower from a mesh (a 4 x 4 x 30 m box), with its attachment points.
towers:
  - id: T1
    type: custom-box
    mesh: meshes/box_tower.stl
    height: 30
    lat: 28.2012
    lon: 112.9386
    ground_alt: 86
    heading: 60
    attachments:
      - {name: A, position: [0, 6, 24]}
      - {name: B, position: [0, -6, 24]}
      - {name: GW1, position: [0, 0, 30], kind: ground_wire}
  - {id: T2, type: ZM, height: 39, lat: 28.2029144, lon: 112.9419520, ground_alt: 92.5, heading: 60}
lines:
  - {id: L1, towers: [T1, T2], voltage: 220, sag: 9}
