# The 100-tower line read straight from its CSV ledger and split into sorties that each
# fit one battery with its 25 % reserve (uav.battery defaults: a 5 kg hexa, 222 Wh).
# Each sortie is a complete mission folder under the job's folder, with sorties.csv.
#   gcs-planner batch configs/batch/line-100-sorties.yaml --workers 1
# (one job: the splitter plans its sorties one after the other), or in one command:
#   gcs-planner plan configs/ledgers/line-100.csv --sorties --dji m350 -o out/line-100-sorties
output: ../../out/line-100-sorties
defaults:
  seed: 0
  autopilot: ardupilot
jobs:
  - {site: ../ledgers/line-100.csv, sorties: auto, name: line-100}
