# The generated 100-tower line (tools/make_line.py 100 --seed 7) in ten jobs of ten towers.
# Each slice takes off beside its own first tower. Run:
#   gcs-planner batch configs/batch/line-100.yaml --workers 2
output: out/line-100
defaults:
  seed: 0
  autopilot: ardupilot
jobs:
  - site: ../sites/line-100.yaml
    towers: 1-10
    name: towers-001-010
  - site: ../sites/line-100.yaml
    towers: 11-20
    name: towers-011-020
  - site: ../sites/line-100.yaml
    towers: 21-30
    name: towers-021-030
  - site: ../sites/line-100.yaml
    towers: 31-40
    name: towers-031-040
  - site: ../sites/line-100.yaml
    towers: 41-50
    name: towers-041-050
  - site: ../sites/line-100.yaml
    towers: 51-60
    name: towers-051-060
  - site: ../sites/line-100.yaml
    towers: 61-70
    name: towers-061-070
  - site: ../sites/line-100.yaml
    towers: 71-80
    name: towers-071-080
  - site: ../sites/line-100.yaml
    towers: 81-90
    name: towers-081-090
  - site: ../sites/line-100.yaml
    towers: 91-100
    name: towers-091-100
