"""The application layer: the use cases that ``cli/`` and ``batch/`` call.

Public API (import from the module): :func:`.plan.plan_site` and
:func:`.plan.write_plan_outputs` (plan a site, write its folder old-whole or new-whole);
:func:`.scenario.problem_from_scenario` (one planning problem from a scenario file);
:func:`.fly.fly` with :class:`.fly.FlyRequest` (plan if needed, upload, verify, fly,
record); :func:`.track.write_track` (track.json and track.png of a flight);
:func:`.sim_process.run_sim` (the built-in vehicle as a child process);
:func:`.sorties.plan_sorties` and :func:`.sortie_output.write_sorties` (battery-sized
sorties); :func:`.line_slice.slice_towers` (a slice of a line as its own site).
"""
