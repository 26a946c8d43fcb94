"""The MAVLink mission protocol, ground side: upload, download, read-back, verify, results.

Public API (import from the module): :class:`.client.MissionClient` (upload, download,
clear, set current; :mod:`.upload` and :mod:`.read_window` are its state machines);
:func:`.verify.upload_verified` (upload, read back, compare by meaning with
:mod:`.compare`, restart a silent transfer once, and after a failure read back what the
vehicle holds: :mod:`.after_failure`); :func:`.download.download_to_file`;
:mod:`.results`: ``MissionResult``, ``TransferReport``, ``TransferTimeout`` and
``TransferRefused`` (carrying the vehicle's ``result``).
"""
