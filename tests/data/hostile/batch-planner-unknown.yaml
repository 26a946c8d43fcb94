jobs:
  - {site: valid-site.yaml, planner: warpdrive}
