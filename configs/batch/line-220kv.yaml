# Example batch: the example 220 kV line, whole, for both autopilots.
output: out/batch-line-220kv
defaults:
  seed: 0
jobs:
  - site: ../sites/line-220kv.yaml
    name: line-220kv-ardupilot
  - site: ../sites/line-220kv.yaml
    name: line-220kv-px4
    autopilot: px4
