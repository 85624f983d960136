"""The review page in a real browser: Debian's chromium driven by Playwright (no browser download).

WebGL2 (the pass mixer) in headless Chromium without a GPU runs on SwiftShader through ANGLE. Chromium
156 gives it with the plain flags below; older and newer ones may want it asked for, which
``--use-angle=swiftshader --enable-unsafe-swiftshader`` does (``--disable-gpu`` alone does not stop it).
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from hairpass import exr, review
from conftest import run_cli
from test_review import write_frames

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def playwright():
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        yield p


@pytest.fixture(scope="module")
def browser(playwright):
    b = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
    yield b
    b.close()


def open_page(browser, html, drawn="0:0:0", viewport=(900, 700)):
    page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    # blob: is the saved look's download, made in the page
    page.on("request", lambda r: errors.append(f"fetched {r.url}") if not r.url.startswith(("file:", "data:", "blob:")) else None)
    page.goto(html.as_uri())
    page.wait_for_function(f"document.body.dataset.drawn === '{drawn}'")
    return page, errors


def canvas_pixels(page, selector="#view"):
    data = page.evaluate(f"""() => {{
        const c = document.querySelector({json.dumps(selector)});
        return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);
    }}""")
    w, h = page.evaluate(f"() => [document.querySelector({json.dumps(selector)}).width, "
                         f"document.querySelector({json.dumps(selector)}).height]")
    return np.array(data, np.uint8).reshape(h, w, 4)


def test_page_shows_every_pass_plays_and_exposes(browser, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    write_frames(a, frames=(1, 2, 3, 4), size=(64, 40))
    write_frames(b, frames=(1, 2, 3, 4), size=(64, 40), scale=0.25)
    code, _, err = run_cli("review", a, "--compare", b, "--fps", "30")
    assert code == 0, err
    page, errors = open_page(browser, a / "review.html")

    # every pass of the frame is shown, each thumbnail painted with its own picture
    names = page.eval_on_selector_all(".pass", "els => els.map(e => e.dataset.name)")
    assert names == ["beauty", "alpha", "depth", "diffuse_key", "shadow_key"]
    thumbs = [canvas_pixels(page, f".pass:nth-child({i + 1}) canvas") for i in range(len(names))]
    assert all(t[..., :3].max() > 0 for t in thumbs)
    assert len({t.tobytes() for t in thumbs}) == len(names)

    # the page's display transform is the Python one: compare the A half with the EXR through review.display
    shot = review.load_shot(a)
    ref = np.round(review.display(shot.pixels[0][0]) * 255)
    view = canvas_pixels(page).astype(float)
    left = slice(0, 31)  # the wipe sits at x = 32
    assert np.abs(view[:, left, :3] - ref[:, left]).max() <= 2

    # A/B wipe: the right half is B (a quarter as bright), and moving the wipe moves the boundary
    assert view[20, 40, 0] < ref[20, 40, 0] - 10
    page.fill("#wipe", "1")
    page.dispatch_event("#wipe", "input")
    page.wait_for_timeout(50)
    assert np.abs(canvas_pixels(page)[20, 40, :3].astype(float) - ref[20, 40]).max() <= 2

    # exposure changes the pixels: -3 stops darkens the ramp and brings the over-bright bar (4.0) to 0.5
    before = canvas_pixels(page)
    page.fill("#exposure", "-3")
    page.dispatch_event("#exposure", "input")
    page.wait_for_function("document.body.dataset.drawn === '0:0:-3'")
    after = canvas_pixels(page)
    assert (after[:, 10:31, :3].astype(int) <= before[:, 10:31, :3]).all()
    assert after[:, 10:31, :3].mean() < before[:, 10:31, :3].mean() - 5
    assert before[5, 4, 0] == 255 and 0 < after[5, 4, 0] < 255
    np.testing.assert_allclose(after[5, 4, 0], 255 * review.display(np.float32(0.5)), atol=1)

    # the value under the pointer is the float in the EXR (within RGBE's 1 %)
    box = page.eval_on_selector("#view", "c => { const r = c.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }")
    page.mouse.move(box[0] + (4 + 0.5) * box[2] / 64, box[1] + (5 + 0.5) * box[3] / 40)
    page.wait_for_function("document.getElementById('readout').dataset.value !== undefined")
    value = json.loads(page.eval_on_selector("#readout", "e => e.dataset.value"))
    np.testing.assert_allclose(value, [4.0, 4.0, 4.0], rtol=0.01)

    # playback: frames advance by themselves, and the bright bar moves with them (frame f: column 4f)
    page.click("#play")
    page.wait_for_function("Number(document.getElementById('frame').value) >= 2", timeout=5000)
    page.click("#play")
    f = int(page.eval_on_selector("#frame", "e => e.value"))
    page.wait_for_function(f"document.body.dataset.drawn.startsWith('{f}:')")
    img = canvas_pixels(page)
    col = 4 * (f + 1)
    assert img[5, col, 0] > img[5, col + 2, 0] + 20

    page.screenshot(path=str(tmp_path / "review.png"))
    assert errors == []
    shutil.copy(tmp_path / "review.png", Path("/tmp") / "hairpass_review_test.png")


def test_single_render_has_no_wipe(browser, tmp_path):
    write_frames(tmp_path, frames=(1, 2))
    assert run_cli("review", tmp_path)[0] == 0
    page, errors = open_page(browser, tmp_path / "review.html")
    assert not page.is_visible("#wipe") and page.is_visible("#exposure")
    assert errors == []


def test_shot_menu_switches_between_the_shots_of_a_folder(browser, tmp_path):
    from test_review import two_shots

    two_shots(tmp_path)
    assert run_cli("review", tmp_path)[0] == 0
    page, errors = open_page(browser, tmp_path / "review.html")
    assert page.is_visible("#shot")
    assert page.eval_on_selector_all("#shot option", "els => els.map(e => e.textContent)") == [
        "demo (2 frames)", "demo_comp (2 frames)"]
    assert page.eval_on_selector("#view", "c => [c.width, c.height]") == [48, 32]
    assert "shot demo: 2 frames, 5 passes, 48×32" in page.inner_text("#shot-info")

    page.select_option("#shot", "1")
    page.wait_for_function("document.body.dataset.shot === 'demo_comp' && document.body.dataset.drawn === '0:0:0'")
    assert page.eval_on_selector("#view", "c => [c.width, c.height]") == [40, 20]
    assert page.eval_on_selector_all(".pass", "els => els.map(e => e.dataset.name)") == ["beauty", "alpha"]
    # frame 1 of the composite is 0.25 everywhere: its display value, not demo's picture
    view = canvas_pixels(page)
    assert np.abs(view[..., :3].astype(float) - 255 * review.display(np.float32(0.25))).max() <= 1
    page.fill("#frame", "1")
    page.dispatch_event("#frame", "input")
    page.wait_for_function("document.body.dataset.drawn === '1:0:0'")
    assert np.abs(canvas_pixels(page)[..., :3].astype(float) - 255 * review.display(np.float32(0.5))).max() <= 1
    assert errors == []


# --- the pass mixer, on real renders ----------------------------------------------------------------

SIZE = (96, 72)


def render_shot(gl, folder, frames=(1, 2), size=SIZE):
    """A real shot: hair on a turning sphere, two lights with deep shadows, the skin."""
    from hairpass import obj, scene as sc
    from hairpass.interpolate import interpolate, synthetic
    from hairpass.model import Mesh
    from hairpass.render import render_frame

    folder.mkdir(parents=True, exist_ok=True)
    s = sc.from_dict({"camera": {"position": [0.0, 0.2, 3.2], "look_at": [0, 0, 0], "fov": 32.0,
                                 "resolution": list(size)},
                      "light": [{"name": "key", "direction": [-0.4, -1.0, -0.3]},
                                {"name": "rim", "direction": [0.6, -0.2, 0.8], "intensity": 0.7,
                                 "colour": [0.7, 0.8, 1.0]}],
                      "skin": {"obj": "x.obj"}, "hair": {"curves": ["x.hair"]}})
    for f in frames:
        P, tri = synthetic.icosphere(2, 0.6)
        a = 0.35 * (f - 1)
        turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]], np.float32)
        P = (P @ turn.T).astype(np.float32)
        skin = Mesh(P=P, N=obj.vertex_normals(P, tri), triangles=tri,
                    uv=np.zeros((len(tri), 3, 2), np.float32)).validate()
        hairs = interpolate(synthetic.from_mesh(P, tri, density=220.0, length=0.25, bend=0.3,
                                                root_width=0.01, tip_width=0.004))
        img = render_frame(s, None, gl, hairs=hairs, skin=skin)
        exr.write(folder / f"fur.{f:04d}.exr", img.layers, img.meta)


@pytest.fixture(scope="module")
def fur(gl_session, tmp_path_factory):
    """The rendered shot and its review page (module-wide: rendering is the slow part)."""
    folder = tmp_path_factory.mktemp("fur")
    render_shot(gl_session, folder)
    code, _, err = run_cli("review", folder, "--no-sheet")
    assert code == 0, err
    return folder


def open_mixer(browser, folder, viewport=(1300, 900)):
    page, errors = open_page(browser, folder / "review.html", drawn="0:mix:0", viewport=viewport)
    assert page.evaluate("Mixer.ok()"), page.inner_text("#mix-status")
    return page, errors


def set_control(page, selector, value):
    page.fill(selector, str(value))
    page.dispatch_event(selector, "input")


def shown(page):
    page.evaluate("hairpassReview.idle()")
    return canvas_pixels(page)[..., :3].astype(int)


def png_pixels(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(int)


LOOK_CONTROLS = [("#mix-key-diffuse", 1.6), ("#mix-key-diffuseColour", "#ffd2a0"), ("#mix-key-specular", 0.4),
                 ("#mix-rim-specular", 2.5), ("#mix-rim-specularColour", "#9cc0ff"), ("#mix-rim-diffuse", 0.7),
                 ("#mix-key-shadow", 0.45), ("#mix-rim-skinShadow", 0.3), ("#mix-skinGain", 1.8),
                 ("#exposure", 0.7)]


def test_mixer_matches_comp_with_the_saved_graph_frame_by_frame(browser, fur, tmp_path):
    """The page's mix, read back from its canvas, is `hairpass comp` of the graph it saves, frame by
    frame, within 1/255 in 8-bit sRGB everywhere; and in the ACES view; and as --set arguments."""
    import shlex

    page, errors = open_mixer(browser, fur)
    default = shown(page)
    assert page.eval_on_selector("#view", "c => [c.width, c.height]") == list(SIZE)  # 1:1 planes
    for sel, v in LOOK_CONTROLS:
        set_control(page, sel, v)
    mixed = [shown(page)]
    assert np.abs(mixed[0] - default).mean() > 5  # the look changed the picture
    with page.expect_download() as dl:
        page.click("#mix-save")
    assert dl.value.suggested_filename == "fur_look.json"
    dl.value.save_as(tmp_path / "fur_look.json")
    page.keyboard.press("Escape")  # the last slider had the focus: the arrow is the page's again
    page.keyboard.press("ArrowRight")
    page.wait_for_function("document.body.dataset.drawn === '1:mix:0.7'")
    mixed.append(shown(page))
    page.select_option("#mix-display", "ACES")
    aces = shown(page)
    commands = page.evaluate("hairpassReview.commands()")
    assert errors == []

    # the farm's command, as the page writes it, run here (outputs into tmp_path)
    argv = shlex.split(commands["graph"])[2:]
    assert argv[0] == "fur_look.json" and argv[argv.index("--frames") + 1] == "1-2"
    argv = [str(tmp_path / a) if a.startswith("fur_look") else a for a in argv]
    argv[argv.index("--display") + 1] = "sRGB"
    code, _, err = run_cli("comp", *argv, "--no-progress")
    assert code == 0, err
    worst = 0
    for f, page_px in zip((1, 2), mixed):
        comp = png_pixels(tmp_path / f"fur_look.{f:04d}.png")
        d = np.abs(page_px - comp)
        worst = max(worst, d.max())
        assert d.max() <= 1, (f, d.max(), np.unravel_index(d.argmax(), d.shape))
        # and the EXR the farm writes is that picture in linear light
        lin = exr.read(tmp_path / f"fur_look.{f:04d}.exr").layers[""][..., :3]
        assert np.abs(np.round(review.display(lin) * 255) - comp).max() == 0
    # frames differ (the sphere turns), so frame 2 is not frame 1 again
    assert np.abs(mixed[1] - mixed[0]).mean() > 2

    code, _, err = run_cli("comp", tmp_path / "fur_look.json", "--frames", "2", "--png",
                           tmp_path / "aces.####.png", "--display", "ACES", "--no-progress")
    assert code == 0, err
    d = np.abs(aces - png_pixels(tmp_path / "aces.0002.png"))
    assert d.max() <= 1, d.max()
    worst = max(worst, d.max())

    # the same look without the graph file: the preset and --set (frame 2, ACES as chosen last)
    argv = shlex.split(commands["preset"])[2:]
    assert "--set" in argv and argv[argv.index("--display") + 1] == "ACES"
    argv = [str(tmp_path / ("set_" + a)) if a.startswith("fur_look") else a for a in argv]
    argv[argv.index("--frames") + 1] = "2"
    code, _, err = run_cli("comp", *argv, "--no-progress")
    assert code == 0, err
    assert np.abs(aces - png_pixels(tmp_path / "set_fur_look.0002.png")).max() <= 1
    (tmp_path / "max_difference.txt").write_text(f"{worst}\n")


def test_probe_shows_every_pass_of_the_exr_at_the_pixel(browser, fur):
    from conftest import exr_channels

    page, errors = open_mixer(browser, fur)
    ch = exr_channels(fur / "fur.0001.exr")
    A, skinA = ch["A"], ch["skin.A"]
    # a pixel where hair and skin both show and both lights reach
    pick = (A > 0.3) & (A < 0.9) & (skinA > 0.5) & (ch["diffuse_rim.R"] > 0.02) & (ch["specular_key.R"] > 0)
    y, x = map(int, np.argwhere(pick)[len(np.argwhere(pick)) // 2])
    box = page.eval_on_selector("#view", "c => { const r = c.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }")
    page.mouse.move(box[0] + (x + 0.5) * box[2] / SIZE[0], box[1] + (y + 0.5) * box[3] / SIZE[1])
    page.wait_for_function("document.getElementById('probe').dataset.values !== undefined")
    p = json.loads(page.eval_on_selector("#probe", "e => e.dataset.values"))
    assert (p["x"], p["y"], p["side"]) == (x, y, "a")
    layers = {L["name"]: L for L in p["layers"]}
    # every layer of the EXR is in the probe
    assert {n.rpartition(".")[0] or "beauty" for n in ch} == set(layers)
    for L in layers.values():
        want = np.array([ch[c][y, x] for c in L["channels"]], np.float64)
        np.testing.assert_allclose(L["value"], want, rtol=1e-3, atol=1e-7, err_msg=L["name"])  # float16
        if L["alpha"]:
            a = ch[L["alpha"]][y, x]
            np.testing.assert_allclose(L["unpremultiplied"], want / a if a > 0 else want, rtol=2e-3, atol=1e-7,
                                       err_msg=L["name"])
        else:
            assert L["unpremultiplied"] is None
    assert layers["skin_key"]["alpha"] == "skin.A" and layers["depth"]["alpha"] is None
    # the mix there: what the comp writes (the default look), within float16
    from comp import presets

    want = presets.shake(fur / "fur.####.exr").evaluate(frame=1).rgba[y, x]
    np.testing.assert_allclose(p["mix"], want, rtol=3e-3, atol=1e-5)
    assert "diffuse_key" in page.inner_text("#probe") and errors == []


def test_zoom_one_to_one_and_pan(browser, fur):
    page, errors = open_mixer(browser, fur)
    rect = lambda: page.eval_on_selector("#view", "c => { const r = c.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }")
    fit = rect()
    assert fit[2] > 3 * SIZE[0] and page.evaluate("document.body.dataset.zoom") == "fit"
    page.keyboard.press("1")
    assert rect()[2:] == [SIZE[0], SIZE[1]]  # one picture pixel on one screen pixel (device pixel ratio 1)
    assert page.inner_text("#zoom-label") == "1:1"
    page.click("#zoom-fit")
    page.keyboard.press("+")  # from fit (a whole factor) to the next power of two, then twice more
    page.keyboard.press("+")
    z = float(page.evaluate("document.body.dataset.zoom"))
    assert z >= 16 and rect()[2] == SIZE[0] * z
    viewer = page.eval_on_selector("#viewer", "v => { const r = v.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }")
    assert viewer[2] < rect()[2]  # the viewer shows a part of the picture
    px = lambda: json.loads(page.eval_on_selector("#probe", "e => e.dataset.values"))
    cx, cy = viewer[0] + 100.5, viewer[1] + 80.5
    page.mouse.move(cx, cy)
    page.wait_for_function("document.getElementById('probe').dataset.values !== undefined")
    before = px()
    # drag the picture left and up by 3 and 2 of its pixels
    page.mouse.down()
    page.mouse.move(cx - 3 * z, cy - 2 * z, steps=4)
    page.mouse.up()
    page.mouse.move(cx + 1, cy)
    page.mouse.move(cx, cy)
    page.wait_for_function(f"JSON.parse(document.getElementById('probe').dataset.values).x !== {before['x']}")
    after = px()
    assert (after["x"] - before["x"], after["y"] - before["y"]) == (3, 2)
    page.keyboard.press("f")
    assert rect() == fit and errors == []


def test_keys_do_one_thing_each(browser, fur):
    page, errors = open_mixer(browser, fur)
    page.focus("#exposure")
    page.keyboard.press("ArrowRight")  # the slider's own key: exposure up one step, the frame stays
    page.wait_for_function("document.body.dataset.drawn === '0:mix:0.1'")
    assert page.eval_on_selector("#frame", "e => e.value") == "0"
    page.keyboard.press("Escape")
    page.keyboard.press("ArrowRight")  # the page's: next frame, exposure as it was
    page.wait_for_function("document.body.dataset.drawn === '1:mix:0.1'")
    page.keyboard.press("m")  # from the mix to a pass, and back
    page.wait_for_function("document.body.dataset.drawn === '1:0:0.1'")
    page.keyboard.press("m")
    page.wait_for_function("document.body.dataset.drawn === '1:mix:0.1'")
    page.click("#play")  # a focused button keeps space and enter, but not the arrows
    page.keyboard.press("Space")  # the button's: pause again
    assert page.inner_text("#play") == "play"
    page.evaluate("hairpassReview.idle()")
    f = int(page.eval_on_selector("#frame", "e => e.value"))
    page.keyboard.press("ArrowLeft")
    page.wait_for_function(f"document.body.dataset.drawn.startsWith('{1 - f}:mix')", timeout=5000)
    assert errors == []


def test_wipe_shows_b_mixed_with_the_same_look(browser, fur, tmp_path):
    """A/B with the mixer: B's passes (here with the rim's diffuse taken out) mixed with A's look."""
    from comp import fileformat

    b = tmp_path / "b"
    b.mkdir()
    for f in (1, 2):
        im = exr.read(fur / f"fur.{f:04d}.exr")
        im.layers["diffuse_rim"] = np.zeros_like(im.layers["diffuse_rim"])
        exr.write(b / f"fur.{f:04d}.exr", im.layers)
    code, _, err = run_cli("review", fur, "--compare", b, "--no-sheet", "-o", tmp_path / "ab.html")
    assert code == 0, err
    page, errors = open_page(browser, tmp_path / "ab.html", drawn="0:mix:0", viewport=(1300, 900))
    set_control(page, "#mix-rim-diffuse", 2.0)
    px = shown(page)
    graph = json.loads(page.evaluate("hairpassReview.lookGraph()"))
    sides = {}
    for name, folder in (("a", fur), ("b", b)):
        for n in graph["nodes"]:
            if n["type"] == "Read":
                n["params"]["file"] = str(folder / "fur.####.exr")
        g = fileformat.from_dict(graph)
        sides[name] = np.round(review.display(g.evaluate(frame=1).rgba[..., :3]) * 255)
    wipe = SIZE[0] // 2
    assert np.abs(px[:, :wipe] - sides["a"][:, :wipe]).max() <= 1
    assert np.abs(px[:, wipe + 1:] - sides["b"][:, wipe + 1:]).max() <= 1
    assert np.abs(sides["a"] - sides["b"])[:, wipe + 1:].max() > 20  # the sides differ there
    assert (px[:, wipe] == [232, 163, 61]).all()  # the wipe's line
    assert errors == []


def test_without_webgl2_the_page_says_so_and_shows_the_pictures(playwright, fur):
    b = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS[:4] + ["--disable-3d-apis"])
    try:
        page, errors = open_page(b, fur / "review.html")  # the first pass, drawn from its picture
        assert not page.evaluate("Mixer.ok()")
        assert "no WebGL2" in page.inner_text("#mix-status") and not page.is_visible("#mix-tile")
        assert canvas_pixels(page)[..., :3].max() > 0 and errors == []
    finally:
        b.close()
