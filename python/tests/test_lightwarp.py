"""The Python package against the command line (bit for bit), in every input form, with
its errors, across threads, and with trimesh."""

import pathlib
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from conftest import DATA, read_png, sphere_normals

import lightwarp

BUNNY = DATA / "bunny.obj"
SMALL = (160, 120)


def size_arg(size):
    return f"{size[0]}x{size[1]}"


# ---- the command line's pictures, bit for bit ------------------------------------------------


@pytest.mark.parametrize("style", [None, "cartoon", "glossy", "chrome", "ink", "curvature", "hatch", "technical"])
def test_render_equals_the_cli_png(renderer, cli, tmp_path, style):
    py = renderer.render(BUNNY, style=style, size=SMALL)
    styled = ["--style", style] if style else []
    assert py.shape == (SMALL[1], SMALL[0], 4) and py.dtype == np.uint8
    assert np.array_equal(py, cli.png(tmp_path, "render", BUNNY, *styled, "--size", size_arg(SMALL)))


def test_the_issue_example(renderer, cli, tmp_path):
    py = renderer.render(str(BUNNY), style="cartoon", size=(320, 240))
    assert py.shape == (240, 320, 4) and py.dtype == np.uint8
    assert np.array_equal(py, cli.png(tmp_path, "render", BUNNY, "--style", "cartoon", "--size", "320x240"))


def test_settings_by_section_equal_set(renderer, cli, tmp_path):
    settings = {"warping": {"alpha": 0.3}, "stylize.gamma": 0.5, "shading": {"material": "plastic", "lights": 20}}
    py = renderer.render(BUNNY, size=SMALL, settings=settings)
    sets = ["--set", "warping.alpha=0.3", "--set", "stylize.gamma=0.5"]
    sets += ["--set", "shading.material=plastic", "--set", "shading.lights=20"]
    assert np.array_equal(py, cli.png(tmp_path, "render", BUNNY, *sets, "--size", size_arg(SMALL)))
    default = renderer.render(BUNNY, size=SMALL)
    assert not np.array_equal(py, default), "the settings changed the picture"


def test_curvature_and_lines_equal_the_cli(renderer, cli, tmp_path):
    c = renderer.curvature(BUNNY, size=SMALL, settings={"curvature": {"quantity": "shape-index"}})
    cli_c = cli.png(tmp_path, "curvature", BUNNY, "--set", "curvature.quantity=shape-index", "--size", size_arg(SMALL))
    assert np.array_equal(c["picture"], cli_c)
    f = renderer.frame(BUNNY, verb="lines", size=SMALL, settings={"lines": {"enabled": "silhouettes,creases,ridges"}})
    args = ["lines", BUNNY, "--lines=silhouettes,creases,ridges", "--size", size_arg(SMALL)]
    assert np.array_equal(f.picture, cli.png(tmp_path, *args))
    svg = tmp_path / "lines.svg"
    cli.run(*args, "-o", svg)
    assert f.svg == svg.read_text(), "the same SVG document"


def test_a_render_frame_svg_equals_the_cli_svg(renderer, cli, tmp_path):
    f = renderer.frame(BUNNY, size=SMALL, style="cartoon")
    svg = tmp_path / "cartoon.svg"
    cli.run("render", BUNNY, "--style", "cartoon", "--size", size_arg(SMALL), "-o", svg)
    assert f.svg == svg.read_text()


def test_gl_gives_the_cli_gl_picture(cli, tmp_path):
    try:
        gl = lightwarp.Renderer("gl")
    except lightwarp.Error as e:
        pytest.skip(f"needs a GL adapter: {e}")
    py = gl.render(BUNNY, style="glossy", size=SMALL)
    args = ["--backend", "gl", "render", BUNNY, "--style", "glossy", "--size", size_arg(SMALL)]
    assert "GL" in gl.adapter or "Gl" in gl.adapter
    assert np.array_equal(py, cli.png(tmp_path, *args))


# ---- every input form ---------------------------------------------------------------------------


def obj_arrays(path):
    """Vertices and triangles of an OBJ file (v and f lines only; polygons as fans)."""
    v, f = [], []
    for line in pathlib.Path(path).read_text().splitlines():
        parts = line.split()
        if parts and parts[0] == "v":
            v.append([float(x) for x in parts[1:4]])
        elif parts and parts[0] == "f":
            corners = [int(p.split("/")[0]) - 1 for p in parts[1:]]
            f.extend([corners[0], corners[i], corners[i + 1]] for i in range(1, len(corners) - 1))
    return np.array(v), np.array(f)


def test_a_mesh_from_arrays_renders_as_its_file(renderer):
    v, f = obj_arrays(DATA / "hard" / "cube_welded.obj")
    from_file = renderer.render(DATA / "hard" / "cube_welded.obj", size=SMALL)
    for vertices, faces in [(v, f), (v.astype(np.float32), f.astype(np.uint32)), (v.tolist(), f.tolist())]:
        mesh = lightwarp.Mesh(vertices, faces)
        assert (mesh.vertex_count, mesh.face_count) == (8, 12)
        assert np.array_equal(renderer.render(mesh, size=SMALL), from_file)


def test_the_built_in_bunny_is_the_cli_default(renderer, cli, tmp_path):
    assert np.array_equal(renderer.render(size=SMALL), cli.png(tmp_path, "render", "--size", size_arg(SMALL)))


def test_a_normal_image_array_equals_its_file(renderer, cli, tmp_path):
    from PIL import Image

    n, mask = sphere_normals(128, 50)
    encoded = np.round((n * 0.5 + 0.5) * 255).astype(np.uint8)
    rgba = np.dstack([encoded, np.where(mask, 255, 0).astype(np.uint8)])
    path = tmp_path / "sphere.png"
    Image.fromarray(rgba, "RGBA").save(path)
    cli_picture = cli.png(tmp_path, "render", "--normals", path, "--style", "cartoon")
    for image in [lightwarp.NormalImage(rgba), lightwarp.NormalImage(encoded, mask=mask), path, str(path)]:
        assert np.array_equal(renderer.render(image, style="cartoon"), cli_picture), image
    wide = (rgba.astype(np.uint16) * 257).astype(np.uint16)
    assert np.array_equal(renderer.render(lightwarp.NormalImage(wide), style="cartoon"), cli_picture), "uint16"


def test_a_float_normal_image_is_a_convex_sphere(renderer):
    n, mask = sphere_normals(128, 50)
    image = lightwarp.NormalImage(n.astype(np.float32), mask=mask, encoding="signed")
    assert image.size == (128, 128) and image.encoding == "signed" and image.green == "up"
    c = renderer.curvature(image)
    assert c["picture"].shape == (128, 128, 4)
    assert c["coverage"][64, 64] == 1.0 and c["coverage"][2, 2] == 0.0
    assert c["H"][64, 64] < 0.0, "a sphere seen from outside is convex (H < 0)"


def test_a_normal_image_file_with_its_companions(renderer, cli, tmp_path):
    exr = DATA / "normalmaps" / "check_normal_sphere.exr"
    image = lightwarp.NormalImage.open(exr)
    assert image.size == (512, 512) and image.encoding == "srgb"
    assert np.array_equal(renderer.render(image, size=SMALL), cli.png(tmp_path, "render", "--normals", exr))


def test_the_sphere_outline_is_one_closed_line_of_length_2_pi_r(renderer):
    radius = 60
    n, mask = sphere_normals(160, radius)
    lines = renderer.lines(lightwarp.NormalImage(n, mask=mask, encoding="signed"))
    outlines = [l for l in lines if l.kind == "silhouettes"]
    assert len(outlines) == 1 and outlines[0].closed
    p = outlines[0].points
    assert p.dtype == np.float32 and p.ndim == 2 and p.shape[1] == 2 and len(outlines[0]) == len(p)
    length = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).sum()
    assert abs(length / (2 * np.pi * radius) - 1) < 0.02, length


def test_a_frame_holds_every_result(renderer):
    f = renderer.frame(BUNNY, size=SMALL, settings={"lines": {"enabled": True}})
    assert f.verb == "render" and f.picture.shape == (120, 160, 4)
    assert f.radiance.dtype == np.float32 and f.radiance.shape == (120, 160, 4)
    covered = f.picture[..., 3] > 0
    assert np.all(f.radiance[covered][:, :3] >= 0) and f.radiance[covered][:, :3].max() > 0.05
    assert f.lines and all(isinstance(l, lightwarp.Line) for l in f.lines)
    assert f.occlusion is None
    o = renderer.frame(BUNNY, size=SMALL, settings={"occlusion": {"mode": "warped", "samples": 8}})
    assert o.occlusion.dtype == np.float32 and o.occlusion.shape == (120, 160)
    coverage = o.radiance[..., 3]
    assert np.all(o.occlusion <= coverage + 1e-6) and np.all(o.occlusion >= 0)
    inside = coverage == 1
    assert 0.5 < o.occlusion[inside].mean() < 1, "open convex parts and occluded folds"
    assert f.svg.startswith("<?xml") and "<svg" in f.svg and "<path" in f.svg and "data:image/png;base64," in f.svg
    c = renderer.frame(BUNNY, verb="curvature", size=SMALL)
    assert set(c.channels) == {"depth", "nx", "ny", "nz", "coverage", "ws", "wc", "ku", "kv", "ux", "uy", "H"}
    assert all(a.dtype == np.float32 and a.shape == (120, 160) for a in c.channels.values())
    covered = c.channels["coverage"] > 0
    assert np.all(c.channels["ku"][covered] >= c.channels["kv"][covered]), "ku >= kv"
    assert renderer.frame(BUNNY, style="ink", size=SMALL).verb == "lines", "a style for lines runs lines"


def test_results_own_their_buffers_without_copies(renderer):
    a = renderer.render(BUNNY, size=SMALL)
    # A reshaped view of the one-dimensional array made from the Rust buffer: one owner.
    assert not a.flags.owndata and type(a.base.base).__name__ == "PySliceContainer"
    assert a.flags.writeable and a.flags.c_contiguous


# ---- errors: lightwarp.Error with the command line's messages ---------------------------------


def errors(renderer):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    f = np.array([[0, 1, 2]])
    return [
        (lambda: lightwarp.Mesh(v[:, :2], f), "vertices: expected an array of shape (N, 3), got (3, 2)"),
        (lambda: lightwarp.Mesh(v, f.astype(float)), "faces: expected integer indices"),
        (lambda: lightwarp.Mesh(np.where(v == 1, np.nan, v), f), "vertices: value NaN (element 3) is not finite"),
        (lambda: lightwarp.Mesh(v, [[0, 1, 5]]), "vertex 6 of 3"),
        (lambda: lightwarp.Mesh(v, [[0, -1, 2]]), "faces: index -1 (face 0) is out of range"),
        (lambda: lightwarp.Mesh(v, f, normals=v[:2]), "2 normals for 3 positions"),
        (lambda: lightwarp.Mesh([["a", "b", "c"]], f), "vertices: expected numbers"),
        (lambda: lightwarp.NormalImage(np.zeros((4, 4))), "expected an array of shape (H, W, 3) or (H, W, 4), got (4, 4)"),
        (lambda: lightwarp.NormalImage(np.zeros((4, 4, 3), dtype=np.int32)), "expected uint8, uint16 or float"),
        (lambda: lightwarp.NormalImage(np.full((4, 4, 3), np.nan)), "NaN or infinite"),
        (lambda: lightwarp.NormalImage(np.zeros((4, 4, 3)), mask=np.ones((3, 4))), "mask: expected an array of shape (4, 4)"),
        (lambda: lightwarp.NormalImage(np.zeros((4, 4, 3)), encoding="sideways"), "normal_image.encoding = sideways: expected auto, linear, srgb or signed"),
        (lambda: lightwarp.NormalImage.open("/nonexistent/n.png"), "/nonexistent/n.png"),
        (lambda: renderer.render(BUNNY, settings={"warping": {"alpha": 500}}), "warping.alpha = 500 is out of range (0 to 100)"),
        (lambda: renderer.render(BUNNY, settings={"warping": {"alpah": 1}}), "unknown key 'warping.alpah'"),
        (lambda: renderer.render(BUNNY, settings={"warp": {"alpha": 1}}), "unknown table [warp]"),
        (lambda: renderer.render(BUNNY, settings={"warping": {"alpha": "x"}}), "warping.alpha = x: expected a number"),
        (lambda: renderer.render(BUNNY, settings={"warping": {"alpha": object()}}), "warping.alpha: expected a number"),
        (lambda: renderer.render(BUNNY, size=(0, 10)), "0x10"),
        (lambda: renderer.render(BUNNY, size="big"), "size: expected (width, height)"),
        (lambda: renderer.render(BUNNY, style="no-such-style"), "no-such-style"),
        (lambda: renderer.render("/nonexistent/model.obj"), "/nonexistent/model.obj"),
        (lambda: renderer.render(DATA / "LICENSES.md"), "unsupported mesh format '.md'"),
        (lambda: renderer.render(42), "input: expected a path, a lightwarp.Mesh or a lightwarp.NormalImage, got int"),
        (lambda: renderer.frame(BUNNY, verb="paint"), "verb 'paint'"),
        (lambda: lightwarp.Renderer("glide"), "unknown backend 'glide'"),
        (lambda: lightwarp.Mesh(v, [[0, 1, 2**32 - 1]]), "faces: index 4294967295 (face 0) is out of range"),
        (lambda: lightwarp.NormalImage(np.zeros((4, 20000, 3), np.uint8)), "20000x4 pixels; each side must be 1 to 16384"),
        (lambda: renderer.render(BUNNY, settings={"warping.alpha": nested(10)}), "warping.alpha: lists nest too deep"),
        (lambda: renderer.render(BUNNY, style="\udcff"), "style: the name is not valid Unicode"),
        (lambda: renderer.render(BUNNY, size=(True, True)), "size: expected (width, height)"),
    ]


def nested(depth):
    x = []
    for _ in range(depth):
        x = [x]
    return x


def test_bad_input_raises_lightwarp_error_with_its_message(renderer):
    assert issubclass(lightwarp.Error, ValueError)
    for call, message in errors(renderer):
        with pytest.raises(lightwarp.Error) as e:
            call()
        assert message in str(e.value), (message, str(e.value))


@pytest.mark.parametrize(
    "settings,set_arg",
    [({"warping": {"alpha": 500}}, "warping.alpha=500"), ({"stylize": {"levels": 1.5}}, "stylize.levels=1.5")],
)
def test_settings_errors_are_the_cli_messages(renderer, cli, settings, set_arg):
    with pytest.raises(lightwarp.Error) as e:
        renderer.render(BUNNY, settings=settings)
    done = cli.run("render", BUNNY, "--set", set_arg, "-o", "/tmp/never-written.png", check=False)
    assert done.returncode == 2
    assert str(e.value) in done.stderr, (str(e.value), done.stderr)


def test_values_as_python_and_numpy_give_them(renderer):
    # numpy scalars, a list for a size, a style as a path, bounds that f32 rounds (0.1).
    settings = {"camera": {"ortho": np.True_, "azimuth": np.float32(40)}, "analysis.scale": 0.1, "shading.lights": np.int64(8)}
    a = renderer.render(BUNNY, style=pathlib.Path(DATA.parent.parent / "styles" / "cartoon.toml"), size=[96, 72], settings=settings)
    b = renderer.render(BUNNY, style="cartoon", size=(96, 72), settings={"camera.ortho": True, "camera.azimuth": 40, "analysis.scale": 0.1, "shading.lights": 8})
    assert a.shape == (72, 96, 4) and np.array_equal(a, b)


def test_a_style_for_another_verb_warns_once(renderer):
    with pytest.warns(UserWarning, match="do not apply to `curvature`"):
        renderer.curvature(BUNNY, style="cartoon", size=SMALL)


# ---- threads -------------------------------------------------------------------------------------


def test_a_renderer_is_shared_between_threads(renderer):
    alphas = [0.0, 0.5, 1.0, 2.0, 0.5, 0.0]
    one = lambda a: renderer.render(BUNNY, size=(96, 72), settings={"warping": {"alpha": a}})
    alone = [one(a) for a in alphas]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(one, alphas))
    assert all(np.array_equal(a, b) for a, b in zip(alone, together))
    assert not np.array_equal(alone[0], alone[3]), "alpha changes the picture"


def test_the_gil_is_released_while_rendering(renderer):
    renderer.render(BUNNY, size=(320, 240))  # warm: shaders compiled, mesh prepared
    done = threading.Event()
    worker = threading.Thread(target=lambda: (renderer.render(BUNNY, size=(320, 240), style="cartoon"), done.set()))
    start = time.perf_counter()
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
    worker.join()
    elapsed = time.perf_counter() - start
    # Held, the main thread would run only at the interpreter's switch interval (5 ms).
    assert elapsed > 0.02 and ticks > 10_000 * elapsed, (ticks, elapsed)


# ---- trimesh -------------------------------------------------------------------------------------


def test_trimesh_meshes_render(renderer):
    trimesh = pytest.importorskip("trimesh", reason="trimesh interop: trimesh is not installed")
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    c = renderer.curvature(lightwarp.Mesh(sphere.vertices, sphere.faces, normals=sphere.vertex_normals), size=(96, 96))
    covered = c["coverage"] > 0
    inside = covered & (c["nz"] > 0.7)
    assert inside.sum() > 1000 and np.median(c["H"][inside]) < 0, "a sphere is convex"
    bunny = trimesh.load(BUNNY, force="mesh")
    picture = renderer.render(lightwarp.Mesh(bunny.vertices, bunny.faces), style="cartoon", size=SMALL)
    assert (picture[..., 3] > 0).mean() > 0.15, "the bunny is there"
