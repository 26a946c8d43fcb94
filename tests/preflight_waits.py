"""Pre-arm waits for tests (:class:`~gcs_planner.link.flight.PreflightWaits`).

The pre-arm checks wait for answers a vehicle may never give: tests/fake_vehicle.py
never answers a parameter read of the checks (it knows only the fence parameters),
never sends CAMERA_CAPTURE_STATUS, and sends no SYS_STATUS unless given a
``battery_pct``. Against it every such wait runs out at the product's defaults (3 s,
1 s, 1 s, 1 s, 3 s: about 9 s before each arm) with the same result as after a short
one: nothing. The built-in vehicle answers all but the battery failsafe's BATT_*_MAH /
*_ACT / *_VOLT names, so its flights wait those out (1 s) before each arm.
"""

from __future__ import annotations

from gcs_planner.link.flight import PreflightWaits

#: against the fake vehicle: silent parameters and camera; SYS_STATUS, when the fake
#: has a battery, arrives with its 20 Hz heartbeat (the wait ends on it, so it keeps
#: the default, generous for a loaded machine)
FAKE = PreflightWaits(param_s=0.1, image_count_s=0.1, arm_retry_s=0.1)
#: against a fake without a battery (``battery_pct=None``): no SYS_STATUS will come
FAKE_NO_BATTERY = PreflightWaits(battery_s=0.1, param_s=0.1, image_count_s=0.1, arm_retry_s=0.1)
#: flights of the built-in vehicle that are not about the pre-arm checks: what the
#: vehicle knows comes back within milliseconds; only the battery failsafe's names it
#: does not have use up the wait (twice: two rounds of ``param_s / 2``)
SIM = PreflightWaits(param_s=0.4)
