"""The vectorised capsule sweep behind :meth:`Scene.segments_free` (numpy closed forms)."""
