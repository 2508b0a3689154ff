"""An example landing stack for the harness: a colour-threshold detector and a
proportional controller, named in specs as ``mystack.detector:ThresholdDetector``
and ``mystack.controller:ProportionalController``."""
