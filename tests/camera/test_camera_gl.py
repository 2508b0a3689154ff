"""The pyrender workarounds (gl_compat), memory, processes, the CLI and the bench."""

import concurrent.futures
import json
import multiprocessing

import numpy as np
import psutil
import pytest
from camera_helpers import render_digests, state_at

from harness.camera import gl_compat
from harness.camera.scene import build_scene
from harness.camera.sensor import CameraSpec, Sensor
from harness.camera.site import load_site
from harness.cli import main
from harness.errors import HarnessError


def test_numpy_infty_restored_and_shadows_render(renderer):
    assert np.infty == np.inf  # pyrender's mesh bounds and shadow pass use np.infty
    sc = build_scene(load_site("box_dirt"), rng=np.random.default_rng(0))  # a site with shadows on
    assert sc.light.shadows
    st = state_at(north_m=-0.5, alt_m=3.0)
    lit = renderer.render(sc, st).image.astype(float)
    renderer.shadows = False
    try:
        flat = renderer.render(sc, st).image.astype(float)
    finally:
        renderer.shadows = None
    darker = (flat.sum(axis=2) - lit.sum(axis=2)) > 30
    assert darker.sum() > 200  # the box casts a shadow on the ground
    assert (np.abs(flat - lit).sum(axis=2) > 0).mean() < 0.2  # and the rest of the frame is unchanged


def test_old_pyopengl_is_refused_with_a_hint(monkeypatch):
    import OpenGL

    monkeypatch.setattr(OpenGL, "__version__", "3.1.0")
    with pytest.raises(HarnessError, match="PyOpenGL 3.1.0 .*3.1.7"):
        gl_compat.check_pyopengl()


def test_shader_cache_compiles_once_and_uses_lambert(renderer):
    assert renderer._osr._renderer._program_cache is renderer.program_cache
    sc = build_scene(load_site("L2"), rng=np.random.default_rng(0))
    renderer.render(sc, state_at(alt_m=5.0))
    before = renderer.program_cache.compiled
    for i in range(30):
        renderer.render(sc, state_at(north_m=0.05 * i, alt_m=5.0 + 0.1 * i, yaw=0.1 * i))
    assert renderer.program_cache.compiled == before
    shaders = [p.vertex_shader for p in renderer.program_cache._program_cache.values()]
    assert any(s.endswith("lambert.vert") for s in shaders)


def test_textures_upload_as_they_are_whatever_their_width(renderer):
    """A texture whose rows are not a multiple of 4 bytes (7 texels: 21 bytes)
    reaches GL unsheared; GL's default row alignment read it skewed and past
    the array's end (gl_compat item 8)."""
    from OpenGL import GL

    sc = build_scene(load_site("L2"), rng=np.random.default_rng(0))
    odd = np.random.default_rng(1).integers(0, 256, (13, 7, 3), dtype=np.uint8)
    sc.meshes[0].texture = odd
    renderer.render(sc, state_at(alt_m=5.0))
    node = next(n for n in renderer._pscene.mesh_nodes if n.harness_order == 0)
    tex = node.mesh.primitives[0].material.baseColorTexture
    GL.glBindTexture(GL.GL_TEXTURE_2D, tex._texid)
    try:
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        got = np.frombuffer(bytes(GL.glGetTexImage(GL.GL_TEXTURE_2D, 0, GL.GL_RGB, GL.GL_UNSIGNED_BYTE)), np.uint8)
    finally:
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
    # pyrender uploads the rows bottom to top
    assert np.array_equal(got.reshape(odd.shape), odd[::-1])


def test_one_backend_per_process(renderer):
    with pytest.raises(HarnessError, match="osmesa"):
        gl_compat.apply("egl")
    with pytest.raises(HarnessError, match="'vulkan'"):
        gl_compat.select_platform("vulkan")


@pytest.mark.slow
def test_memory_bounded_over_1000_frames(renderer):
    """1000 frames through one camera sensor, as an episode takes them (a render() without a sensor settles a
    new one's exposure on up to six more renders of the same view: the same GL path, several times the cost)."""
    sc = build_scene(load_site("L4"), rng=np.random.default_rng(0))
    proc = psutil.Process()
    rng = np.random.default_rng(3)
    sensor = Sensor(CameraSpec(), np.random.default_rng(4))
    rss = []
    for i in range(1000):
        st = state_at(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(2, 15), 0.05, -0.05, rng.uniform(-3, 3))
        renderer.render(sc, st, sensor)
        if i in (99, 999):
            rss.append(proc.memory_info().rss)
    growth_mb = (rss[1] - rss[0]) / 2**20
    assert growth_mb < 25, f"RSS grew {growth_mb:.1f} MB over 900 frames"


def test_two_spawn_workers_match_a_serial_run():
    # L4's box and distractors have many edges where two surfaces tie in
    # depth: with pyrender's own draw order (a set's order, which changes
    # from process to process) a few edge pixels there differed
    rng = np.random.default_rng(7)
    n = 16
    poses = [tuple(v) for v in np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(3, 12, n),
                                                rng.uniform(-0.1, 0.1, n), rng.uniform(-0.1, 0.1, n),
                                                rng.uniform(-3, 3, n)]).tolist()]
    jobs = [("L1", 1, poses[:3]), ("occluded", 2, poses[3:6]), ("L4", 3, poses[6:])]
    serial = [render_digests(*j) for j in jobs]
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as ex:
        parallel = list(ex.map(render_digests, *zip(*jobs)))
    assert parallel == serial


def test_scenes_cli(tmp_path, capsys):
    assert main(["scenes", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["site", "pad", "size", "(m)"] and "L4" in [r.split()[0] for r in lines[1:]]
    col = lines[0].index("illumination")  # a header over aligned columns
    assert all(r[col - 2:col] == "  " and r[col] != " " for r in lines[1:]), lines
    out = tmp_path / "frames"
    assert main(["scenes", "render", "distractor", "--out", str(out), "--alt", "10", "--illumination", "3"]) == 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["distractor_above.png", "distractor_low.png", "distractor_offset.png", "distractor_tilted.png"]
    truth = json.loads((out / "distractor_truth.json").read_text())
    assert truth["above"]["in_frame_fraction"] == 1.0
    assert main(["scenes", "render", "nowhere", "--out", str(out)]) == 2
    assert "unknown site 'nowhere'" in capsys.readouterr().err
    assert main(["scenes", "render", "L3", "--out", str(out), "--illumination", "0"]) == 2
    assert "illumination" in capsys.readouterr().err


def test_bench_render_json_has_ms_per_frame():
    from harness.camera.bench import run_bench

    out = run_bench(frames=5, warmup=1, backends=("osmesa",), baseline=False)
    assert out["ms_per_frame"] > 0 and json.loads(json.dumps(out))["configs"][0]["programs_compiled"] >= 1


def test_bench_render_fast_path_shows_exactly_what_the_previous_path_shows():
    """The cached uniform locations and OpenCV read-back change no pixel (hashes of image and mask)."""
    from harness.camera.bench import run_bench

    out = run_bench(frames=4, warmup=1, backends=("osmesa",), baseline=True)
    prev = next(c for c in out["configs"] if c.get("previous"))
    assert out["identical_to_previous_path"] is True
    assert prev["vs_default"]["identical_frames"] == 4 and prev["vs_default"]["max_abs_diff"] == 0
    pbr = next(c for c in out["configs"] if c["shader"] == "pbr")
    assert pbr["vs_default"]["identical_frames"] == 0  # the comparison can fail: PBR shades differently


def _uniform(pid: int, name: str, like):
    """A uniform's value as GL holds it, shaped like ``like`` (GL gives matrices column by column)."""
    from OpenGL import GL

    loc = GL.glGetUniformLocation(pid, name)
    if isinstance(like, int):
        out = np.zeros(1, np.int32)
        GL.glGetUniformiv(pid, loc, out)
        return out
    out = np.zeros(np.size(like), np.float32)
    GL.glGetUniformfv(pid, loc, out)
    return out.reshape(np.shape(like), order="F")


def test_uniform_cache_sets_what_pyrender_sets_and_skips_names_the_shader_lacks(renderer):
    """Every program from the cache takes a set_uniform with cached locations.
    Through it a vec3, an int and a mat4 reach GL as set (read back from GL)
    and exactly as pyrender's own set_uniform puts them; a name the Lambert
    shader lacks is skipped without a GL error and without touching the
    others, its missing location (-1) kept so GL is asked once."""
    from OpenGL import GL

    renderer.render(build_scene(load_site("L3"), rng=np.random.default_rng(0)), state_at(alt_m=4.0))
    progs = list(renderer.program_cache._program_cache.values())
    assert progs and all(p.set_uniform.__name__ == "set_uniform" and "locations" in
                         p.set_uniform.__code__.co_freevars for p in progs)
    p = next(p for p in progs if p.vertex_shader.endswith("lambert.vert"))
    pid, stock = p._program_id, type(p).set_uniform  # pyrender's own, which the cache replaces per program
    values = [("ambient_light", np.array([0.25, 0.5, 0.75]), np.zeros(3)), ("n_directional_lights", 3, 0),
              ("P", np.arange(16.0).reshape(4, 4) / 7.0, np.eye(4))]
    p._bind()
    try:
        for name, value, other in values:
            p.set_uniform(name, value)
            cached = _uniform(pid, name, value)
            assert np.array_equal(cached, np.asarray(value, cached.dtype).reshape(cached.shape)), (name, cached)
            stock(p, name, other)
            assert not np.array_equal(_uniform(pid, name, value), cached)
            stock(p, name, value)
            assert np.array_equal(_uniform(pid, name, value), cached), name
        held = [_uniform(pid, name, value) for name, value, _ in values]
        GL.glGetError()  # clear any earlier error flag
        p.set_uniform("cam_pos", np.ones(3))
        assert GL.glGetError() == GL.GL_NO_ERROR
        assert all(np.array_equal(_uniform(pid, name, value), h) for (name, value, _), h in zip(values, held))
    finally:
        p._unbind()
    cells = dict(zip(p.set_uniform.__code__.co_freevars, (c.cell_contents for c in p.set_uniform.__closure__)))
    locations = cells["locations"]
    assert locations[(pid, "cam_pos")] == -1
    assert locations[(pid, "ambient_light")] == GL.glGetUniformLocation(pid, "ambient_light") != -1


def test_torch_imports_after_an_osmesa_render():
    """Without gl_compat.block_triton, importing torchvision after a render segfaults."""
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from harness.camera.renderer import get_renderer\n"
        "from harness.camera.scene import build_scene\n"
        "from harness.camera.site import load_site\n"
        "from harness.types import VehicleState\n"
        "r = get_renderer(backend='osmesa')\n"
        "z = np.zeros(3)\n"
        "r.render(build_scene(load_site('L3')), VehicleState(0.0, np.array([0, 0, -5.0]), z, z, z))\n"
        "import torchvision\n"
        "from harness.perception.frcnn import FrcnnDetector\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**__import__("os").environ, "PYOPENGL_PLATFORM": "osmesa"})
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")
