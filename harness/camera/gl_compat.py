"""The known pyrender 0.1.45 problems, worked around in one place.

pyrender is vendored (harness/_vendor/pyrender, its FORK.md says what differs
from the release): the release pins PyOpenGL==3.1.0, so a plain ``pip install``
could not give it the PyOpenGL it needs (item 2).

Call ``apply(backend)`` before importing pyrender (the renderer does). It:

1. Sets ``PYOPENGL_PLATFORM`` (osmesa | egl) unless the environment already
   chose one; PyOpenGL reads it once, at its first import, so a different
   value afterwards is an error, not a silent switch.
2. Checks PyOpenGL >= 3.1.7. pyrender's release pins 3.1.0, which has no
   ``OSMesaCreateContextAttribs`` and cannot create an OSMesa context; the
   vendored copy has no pin, and pyproject.toml asks for PyOpenGL 3.1.10.
3. Restores ``np.infty`` (removed in NumPy 2), which pyrender's mesh bounds
   and shadow code still use.
4. Replaces pyrender's ShaderProgramCache by ``ProgramCache``: the stock
   cache keys programs on ``OpenGL.contextdata.getContext()``, which under
   OSMesa with PyOpenGL 3.1.10 is a new ctypes object on every call, so every
   frame recompiled every shader and leaked the old programs (GBs within
   minutes). We key on the shader files and defines only: a process has one
   context (one renderer per process, docs/architecture.md), so nothing can collide.
   The cache also swaps in our Lambert shader (shaders/lambert.*) for
   pyrender's PBR ``mesh.vert/mesh.frag`` when asked to.

5. Fits directional-light shadow maps to what the camera sees
   (``install_tight_shadows``): pyrender fits them to the whole scene
   (here a 300 m ground), so one texel is tens of centimetres and the depth
   bias metres, and a box's shadow disappears.

6. Draws meshes in a fixed order (``install_draw_order``). pyrender sorts
   opaque meshes by the distance of their node's origin to the camera; our
   meshes all sit at the identity pose (vertices in world coordinates), so
   every key ties and the order falls back to ``Scene.mesh_nodes``, a set
   ordered by object ids, which differ from process to process. Where two
   surfaces tie in depth (an edge pixel), draw order picks the colour, so
   the same frame rendered in two processes differed in a few pixels.

7. Keeps triton out of the process (``block_triton``). triton ships its own
   LLVM, which clashes with the one Mesa's llvmpipe has loaded: importing
   torch/torchvision after an OSMesa context exists segfaults inside
   triton's import (seen with torch 2.14.1 + Mesa 22.3). The harness never
   uses triton (no torch.compile, CPU inference); torch treats it as absent.

8. Uploads textures with tightly packed rows (``install_packed_textures``).
   pyrender hands ``glTexImage2D`` a packed (h, w, 3) uint8 array but leaves
   ``GL_UNPACK_ALIGNMENT`` at GL's default of 4, so GL takes every row as
   ``w * 3`` bytes rounded up to a multiple of 4. For a texture whose
   ``w * 3`` is not (a 71-texel-wide plank occluder, say) each row starts a
   few bytes later than it should, the texture is sheared, and the last
   rows are read from past the end of the array: heap bytes that differ from
   process to process. The same episode then rendered different frames in
   two runs (generalisation campaign: 37 of 70 rows differed on replay).

tests/camera/test_camera_gl.py fails if any workaround stops working.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from harness.errors import HarnessError

BACKENDS = ("osmesa", "egl")
SHADER_DIR = Path(__file__).resolve().parent / "shaders"
MIN_PYOPENGL = (3, 1, 7)

_applied: str | None = None


def _version_tuple(v: str) -> tuple[int, ...]:
    out = []
    for part in v.split("."):
        digits = "".join(ch for ch in part if ch.isdigit())
        out.append(int(digits) if digits else 0)
    return tuple(out)


def select_platform(backend: str) -> None:
    """Set PYOPENGL_PLATFORM for ``backend`` before OpenGL is imported."""
    if backend not in BACKENDS:
        raise HarnessError(f"unknown GL backend {backend!r}; choose from {', '.join(BACKENDS)}")
    current = os.environ.get("PYOPENGL_PLATFORM")
    import sys

    if "OpenGL" in sys.modules or "OpenGL.GL" in sys.modules:
        if current is not None and current != backend:
            raise HarnessError(
                f"OpenGL is already loaded for PYOPENGL_PLATFORM={current!r}; cannot switch to {backend!r} "
                "in the same process (one renderer per process)"
            )
        if current is None:
            raise HarnessError(
                f"OpenGL was imported before the GL backend was chosen; set PYOPENGL_PLATFORM={backend} "
                "before any OpenGL import"
            )
        return
    os.environ["PYOPENGL_PLATFORM"] = backend


def check_pyopengl() -> str:
    import OpenGL

    v = OpenGL.__version__
    if _version_tuple(v) < MIN_PYOPENGL:
        raise HarnessError(
            f"PyOpenGL {v} cannot create an OSMesa context; install PyOpenGL>=3.1.7 "
            "(pip install 'PyOpenGL==3.1.10')"
        )
    return v


def patch_numpy() -> None:
    if not hasattr(np, "infty"):
        np.infty = np.inf  # pyrender (mesh bounds, shadows) still uses the NumPy 1 alias


def make_program_cache_class():
    """pyrender's ShaderProgramCache, keyed without the GL context object."""
    from harness._vendor.pyrender.shader_program import ShaderProgram, ShaderProgramCache

    class ProgramCache(ShaderProgramCache):
        """Programs keyed on (shader file names, defines); optional Lambert swap.

        lambert: draw materials with shaders/lambert.{vert,frag} instead of
        pyrender's PBR mesh.{vert,frag} (same inputs and uniforms).
        compiled: how many programs were compiled (the leak test watches it).
        """

        def __init__(self, lambert: bool = True):
            super().__init__()
            self.lambert = lambert
            self.compiled = 0
            self.uniform_cache = True  # cache_uniform_locations on every program (False: pyrender's own)

        def get_program(self, vertex_shader, fragment_shader, geometry_shader=None, defines=None):
            defines = dict(defines or {})
            names = [n for n in (vertex_shader, fragment_shader, geometry_shader) if n is not None]
            key = tuple(names) + tuple(sorted(defines.items())) + (self.lambert,)
            prog = self._program_cache.get(key)
            if prog is None:
                if self.lambert and vertex_shader == "mesh.vert" and fragment_shader == "mesh.frag":
                    vs, fs = SHADER_DIR / "lambert.vert", SHADER_DIR / "lambert.frag"
                else:
                    vs = os.path.join(self.shader_dir, vertex_shader)
                    fs = os.path.join(self.shader_dir, fragment_shader)
                gs = os.path.join(self.shader_dir, geometry_shader) if geometry_shader else None
                prog = ShaderProgram(vertex_shader=str(vs), fragment_shader=str(fs), geometry_shader=gs,
                                     defines=defines)
                if self.uniform_cache:
                    cache_uniform_locations(prog)
                self._program_cache[key] = prog
                self.compiled += 1
            return prog

    return ProgramCache


def cache_uniform_locations(program) -> None:
    """Give a pyrender ShaderProgram a ``set_uniform`` that asks GL for each
    uniform's location once per linked program instead of on every call.

    Why: pyrender sets some 130 uniforms a frame, each with a
    glGetUniformLocation, and for the names our Lambert shader lacks
    (``cam_pos``, the PBR terms) it raises and swallows a ValueError every
    time; that was a few ms of Python a frame. The values are converted and
    set exactly as pyrender's own ``set_uniform`` does (the same GL calls
    with the same arguments), so the frame is the same."""
    import numpy as np_
    from OpenGL.GL import GL_TRUE, glGetUniformLocation, glUniform1f, glUniform1i, glUniform1ui

    locations: dict = {}
    func_map = program._FUNC_MAP

    def set_uniform(name, value, unsigned=False):
        pid = program._program_id
        key = (pid, name)
        loc = locations.get(key)
        if loc is None:
            loc = locations[key] = int(glGetUniformLocation(pid, name))
        if loc == -1:
            return  # not in this shader: pyrender raises and ignores it
        try:
            if isinstance(value, np_.ndarray):
                if value.ndim == 1:
                    if np_.issubdtype(value.dtype, np_.unsignedinteger) or unsigned:
                        dtype, value = "u", value.astype(np_.uint32)
                    elif np_.issubdtype(value.dtype, np_.integer):
                        dtype, value = "i", value.astype(np_.int32)
                    else:
                        dtype, value = "f", value.astype(np_.float32)
                    func_map[(value.shape[0], dtype)](loc, 1, value)
                else:
                    func_map[(value.shape[0], value.shape[1])](loc, 1, GL_TRUE, value)
            elif isinstance(value, float):
                glUniform1f(loc, value)
            elif isinstance(value, int):
                (glUniform1ui if unsigned else glUniform1i)(loc, value)
        except Exception:  # as pyrender: a value GL refuses is skipped
            pass

    program.set_uniform = set_uniform


class ShadowFocus:
    """Where the shadow map looks: centre (NED, m) and half-extent (m)."""

    def __init__(self):
        self.centre_ned_m = np.zeros(3)
        self.half_extent_m = 20.0


def install_tight_shadows(pyrender_renderer, focus: ShadowFocus) -> None:
    """Make directional shadow maps an orthographic box of ``focus``'s size
    around its centre (instead of pyrender's whole-scene box)."""
    from harness._vendor.pyrender import OrthographicCamera
    from harness._vendor.pyrender.light import DirectionalLight

    stock = pyrender_renderer._get_light_cam_matrices

    def light_cam_matrices(scene, light_node, flags):
        if not isinstance(light_node.light, DirectionalLight):
            return stock(scene, light_node, flags)
        pose = scene.get_pose(light_node).copy()
        direction = -pose[:3, 2]
        half = float(focus.half_extent_m)
        depth = 4.0 * half
        pose[:3, 3] = focus.centre_ned_m - direction * (depth / 2.0)
        cam = OrthographicCamera(xmag=half, ymag=half, znear=0.01 * half, zfar=depth)
        return np.linalg.inv(pose), cam.get_projection_matrix()

    pyrender_renderer._get_light_cam_matrices = light_cam_matrices


def install_draw_order(pyrender_renderer) -> None:
    """Sort meshes as pyrender does (opaque first, far to near) with ties
    broken by ``node.harness_order`` (the order the scene added them in)."""

    def sorted_mesh_nodes(scene):
        cam_loc = scene.get_pose(scene.main_camera_node)[:3, 3]

        def key(n):
            return (bool(n.mesh.is_transparent), -float(np.linalg.norm(scene.get_pose(n)[:3, 3] - cam_loc)),
                    getattr(n, "harness_order", 0))

        return sorted(scene.mesh_nodes, key=key)

    pyrender_renderer._sorted_mesh_nodes = sorted_mesh_nodes


def install_packed_textures() -> None:
    """Make pyrender's texture upload read rows packed (``GL_UNPACK_ALIGNMENT``
    1, what its arrays are) instead of 4-byte aligned (item 8). Idempotent."""
    from OpenGL import GL

    from harness._vendor.pyrender.texture import Texture

    stock = Texture._add_to_context
    if getattr(stock, "harness_packed", False):
        return

    def add_to_context(self):
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        stock(self)

    add_to_context.harness_packed = True
    Texture._add_to_context = add_to_context


def block_triton() -> None:
    """Make ``import triton`` fail cleanly unless it is already imported."""
    import sys

    sys.modules.setdefault("triton", None)


def apply(backend: str = "osmesa") -> str:
    """Apply every workaround (idempotent); returns the backend in effect."""
    global _applied
    if _applied is not None:
        if backend != _applied:
            raise HarnessError(
                f"this process already renders with {_applied!r}; cannot switch to {backend!r} "
                "(one renderer per process)"
            )
        return _applied
    block_triton()
    select_platform(backend)
    check_pyopengl()
    patch_numpy()
    _applied = backend
    return backend
