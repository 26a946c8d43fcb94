jobs:
  - {site: valid-site.yaml, standoff: .nan}
