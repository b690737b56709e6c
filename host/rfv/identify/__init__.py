"""System identification from captures (paper Sec. 6.2) and coefficient bounds for control
(Sec. 6.1); see docs/identify.md."""
