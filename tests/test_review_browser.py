"""The review page in a real browser: Debian's chromium driven by Playwright (no browser download)."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from hairpass import review
from conftest import run_cli
from test_review import write_frames

CHROMIUM = "/usr/bin/chromium"
pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"])
        yield b
        b.close()


def open_page(browser, html):
    page = browser.new_page(viewport={"width": 900, "height": 700})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: errors.append(f"fetched {r.url}") if not r.url.startswith(("file:", "data:")) else None)
    page.goto(html.as_uri())
    page.wait_for_function("document.body.dataset.drawn === '0:0:0'")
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
