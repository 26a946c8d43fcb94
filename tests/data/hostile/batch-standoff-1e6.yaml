jobs:
  - {site: valid-site.yaml, standoff: 1e6}
