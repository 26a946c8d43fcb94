jobs:
  - {site: valid-site.yaml, speedup: .inf}
