"""Metrics: path quality (:mod:`.path`) and flight tracking against the plan (:mod:`.tracking`)."""
