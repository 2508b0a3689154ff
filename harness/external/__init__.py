"""A landing stack that runs as its own process: the harness is the vehicle's
MAVLink endpoint (endpoint.py) speaking as PX4 or ArduPilot (autopilot.py,
with each autopilot's precision landing in precland.py), the camera is a
stream (video.py: raw frames over TCP with their capture time, the
intrinsics as a file), the process is started and reaped per episode
(process.py), and session.py ties them into the episode loop in lockstep
(the stack's answer to a frame takes effect at the plug-in path's latency).
A campaign names the process with ``stack = {process = [...]}``
(spec.py)."""
