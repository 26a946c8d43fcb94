jobs:
  - {site: valid-site.yaml, seed: -1}
