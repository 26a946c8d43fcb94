jobs:
  - {site: valid-site.yaml, name: "."}
