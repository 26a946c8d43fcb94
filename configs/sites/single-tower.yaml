# One JG3 220 kV dry-type tension tower: the smallest site, for the demo and tests.
# Format reference: docs/site-format.md. home is omitted: it defaults to the base of
# the first tower (lat, lon, ground_alt).
name: single-jg3
towers:
  - id: T1
    type: JG3
    height: 36.0        # m, ground to top
    lat: 28.2012000     # deg
    lon: 112.9386000    # deg
    ground_alt: 86.0    # m AMSL
    heading: 60.0       # deg clockwise from north: the line direction
