"""Perception error models (PEM): the detector's behaviour, measured once on
rendered frames, flown in its place without rendering or inference.

- ``features``: what a frame's conditions are, from the harness's truth (the
  same function at fit and at flight);
- ``collect``: rendered episodes of the real detector, each detector run's
  frame conditions and output;
- ``fit``: the model from those frames (scikit-learn), a JSON file beside the
  checkpoint with its provenance;
- ``model``: the file read back and checked, and detections drawn from it;
- ``detector``: the ``pem`` detector plug-in that flies it;
- ``validate``: paired PEM and rendered episodes, McNemar's exact test.

Docs: docs/pem.md.
"""
