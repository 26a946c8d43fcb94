jobs:
  - {site: valid-site.yaml, name: "a/b"}
