"""The downward camera: sites and their meshes, light, the OSMesa/EGL renderer, the sensor model and the per-frame ground truth."""
