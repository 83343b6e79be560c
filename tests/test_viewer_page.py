"""The exported page in headless Chromium: loads offline without console errors, the
slider moves the limb, selecting a muscle draws its curve, exports match the table.

Screenshots go to tests/artifacts/ (git-ignored). Skipped when Debian's chromium and
chromium-driver (or selenium) are not installed.
"""

from __future__ import annotations

import base64
import io
import shutil
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pipeline.io.scene import BodyTrack, Ellipsoid, Torus, read_scene, write_scene
from pipeline.io.tables import read_table
from pipeline.viewer.meshcat_live import value_color
from pipeline.viewer.page import export_html
from pipeline.viewer.results import muscle_values, result_tables
from tests.synthetic_results import synthetic_results, synthetic_scene, timeseries_results

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
ARTIFACTS = Path(__file__).parent / "artifacts"

if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
    pytest.skip(f"needs {CHROMIUM} and {CHROMEDRIVER} (apt-get install chromium chromium-driver)",
                allow_module_level=True)
webdriver = pytest.importorskip("selenium.webdriver", reason="needs selenium (pip install selenium)")
from PIL import Image  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402


@pytest.fixture(scope="module")
def driver():
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="natmus-chromium-")
    for flag in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--enable-unsafe-swiftshader",          # software WebGL without the deprecation warning
                 "--window-size=1400,850", f"--user-data-dir={profile}"]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    drv = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)   # no Selenium Manager
    yield drv
    drv.quit()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    folder = synthetic_results(tmp_path_factory.mktemp("results") / "elbow")
    return folder, export_html(folder)


def _open(driver, html: Path):
    driver.get_log("browser")                               # drop earlier pages' messages
    driver.get(html.resolve().as_uri())
    for _ in range(100):
        if driver.execute_script("return !!(window.natmus && window.natmus.ready)"):
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"page never became ready; console: {driver.get_log('browser')}")
    time.sleep(0.3)                                         # a few animation frames


def _errors(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def _shot(element) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(element.screenshot_as_png)).convert("RGB")).astype(int)


def _set_slider(driver, frame: int):
    driver.execute_script("const s = document.getElementById('slider'); s.value = arguments[0];"
                          "s.dispatchEvent(new Event('input'));", frame)
    time.sleep(0.3)


def _save(array: np.ndarray, name: str):
    ARTIFACTS.mkdir(exist_ok=True)
    Image.fromarray(array.astype(np.uint8)).save(ARTIFACTS / name)


def test_page_opens_offline_without_console_errors(driver, page):
    _open(driver, page[1])
    assert _errors(driver) == []
    remote = driver.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
        ".filter(u => !u.startsWith('file:') && !u.startsWith('blob:') && !u.startsWith('data:'))")
    assert remote == []
    assert driver.execute_script("return document.querySelector('#meshcat-pane canvas') !== null")


def test_slider_moves_the_limb_in_the_3d_view(driver, page):
    _open(driver, page[1])
    pane = driver.find_element(By.ID, "meshcat-pane")
    _set_slider(driver, 0)
    rest = _shot(pane)
    _set_slider(driver, 40)                                 # t = 1 s: elbow flexed 2 rad
    flexed = _shot(pane)
    _save(rest, "viewer_3d_t0.png")
    _save(flexed, "viewer_3d_t1.png")
    _save(np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")),
          "viewer_page_t1.png")
    assert driver.execute_script("return natmus.frame()") == 40
    changed = np.any(np.abs(rest - flexed) > 40, axis=2)
    assert changed.mean() > 0.01, f"only {changed.mean():.2%} of the 3D pixels changed"
    # the change is where the forearm swings: the hanging forearm's lower half of the pane
    # and the raised forearm's upper half both differ
    h = changed.shape[0]
    assert changed[: h // 2].any() and changed[h // 2:].any()
    assert _errors(driver) == []


def test_muscle_color_follows_activation_and_rc_toggle(driver, page):
    folder, html = page
    _open(driver, html)
    _set_slider(driver, 40)
    scene = read_scene(folder)
    tables = result_tables(folder).values()
    for kind in ("activation", "RC"):
        driver.execute_script("natmus.setColorBy(arguments[0])", kind)
        shown = driver.execute_script("return natmus.muscleColor('BIC')")
        want = value_color(muscle_values(scene, tables, kind)[40, 0], kind)
        np.testing.assert_allclose(shown, want, atol=2e-3)


def test_selecting_a_muscle_draws_its_curve(driver, page):
    _open(driver, page[1])
    driver.find_element(By.ID, "items-none").click()
    assert driver.execute_script("return natmus.plotted()") == []
    plot = driver.find_element(By.ID, "plot")
    before = _shot(plot)
    driver.find_element(By.CSS_SELECTOR, "#items input[value='TRI']").click()
    plotted = driver.execute_script("return natmus.plotted()")
    assert [(s["name"], s["column"]) for s in plotted] == [("TRI", "TRI.activation")]
    after = _shot(plot)
    _save(after, "viewer_plot_TRI.png")
    rgb = np.array([int(plotted[0]["color"][k:k + 2], 16) for k in (1, 3, 5)])
    curve = lambda img: np.sum(np.all(np.abs(img - rgb) < 30, axis=2))   # noqa: E731
    assert curve(before) < 20 < curve(after)
    # TRI activation rises linearly 0.05 → 0.45: its pixels' rows move up from left to right
    ys, xs = np.nonzero(np.all(np.abs(after - rgb) < 30, axis=2))
    left, right = ys[xs < np.percentile(xs, 20)].mean(), ys[xs > np.percentile(xs, 80)].mean()
    assert right < left - 50


def test_exported_csv_holds_the_plotted_columns_of_the_table(driver, page):
    folder, html = page
    _open(driver, html)
    driver.execute_script("natmus.selectItems(['BIC', 'TRI']); natmus.setQuantity('force')")
    text = driver.execute_script("return natmus.csvText()")
    lines = text.splitlines()
    assert lines[0] == "# time [s]" and lines[1] == "# BIC.force [N]"
    (ARTIFACTS / "export.csv").parent.mkdir(exist_ok=True)
    (ARTIFACTS / "export.csv").write_text(text)
    got = read_table(ARTIFACTS / "export.csv")                     # our own CSV format
    assert got.names == ["time", "BIC.force", "TRI.force"] and got.units["TRI.force"] == "N"
    tab = read_table(folder / "muscles.csv")
    np.testing.assert_allclose(got["time"], tab["time"], atol=1e-6)
    np.testing.assert_allclose(got.columns["TRI.force"], tab.columns["TRI.force"], rtol=1e-5)


def test_exported_xlsx_is_a_zip_with_the_sheet(driver, page):
    _open(driver, page[1])
    driver.execute_script("natmus.selectItems(['BIC']); natmus.setQuantity('RC')")
    b64 = driver.execute_async_script(
        "const done = arguments[0]; const r = new FileReader();"
        "r.onload = () => done(r.result.split(',')[1]); r.readAsDataURL(natmus.xlsxBlob());")
    z = zipfile.ZipFile(io.BytesIO(base64.b64decode(b64)))
    assert z.testzip() is None                                    # CRCs check out
    sheet = z.read("xl/worksheets/sheet1.xml").decode()
    assert "BIC.RC [-]" in sheet and sheet.count("<row ") == 1 + 81


def test_png_save_produces_an_image_of_the_plot(driver, page):
    _open(driver, page[1])
    url = driver.execute_script("return document.getElementById('plot').toDataURL('image/png')")
    img = Image.open(io.BytesIO(base64.b64decode(url.split(",")[1])))
    assert img.size[0] > 300 and img.size[1] > 150


def test_timeseries_only_page_plots_without_3d(driver, tmp_path):
    folder = timeseries_results(tmp_path / "iso")
    _open(driver, export_html(folder))
    assert _errors(driver) == []
    assert driver.execute_script("return document.body.classList.contains('no3d')")
    driver.execute_script("natmus.selectItems(['MA', 'RC'])")
    assert [s["name"] for s in driver.execute_script("return natmus.plotted()")] == ["MA", "RC"]
    _save(np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")),
          "viewer_timeseries.png")


def _open_with_forearm_shape(driver, tmp_path, shape):
    """The page of a synthetic elbow whose forearm also holds ``shape(origin)``, origin 90° about z at z = −0.1 m."""
    folder = synthetic_results(tmp_path / "elbow", n=11)
    t, bodies, muscles, arrows = synthetic_scene(11)
    origin = np.eye(4)
    origin[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]       # 90° about z
    origin[:3, 3] = (0.0, 0.0, -0.1)
    forearm = bodies[1]
    bodies[1] = BodyTrack(forearm.name, forearm.shapes + [shape(origin)], forearm.transforms)
    write_scene(folder, t, bodies, muscles, arrows, title="synthetic elbow")
    _open(driver, export_html(folder))


def test_translucent_ellipsoid_is_drawn_with_its_semi_axes_and_pose(driver, tmp_path):
    """A wrapping surface's ellipsoid on the forearm: the unit sphere scaled by the semi-axes, turned by the
    shape's quaternion, translucent."""
    _open_with_forearm_shape(driver, tmp_path, lambda origin: Ellipsoid((0.05, 0.02, 0.03), origin, opacity=0.35))
    assert _errors(driver) == []
    mesh = driver.execute_script(                          # meshcat's node holds the shape's group
        "const group = natmus.view.viewer.scene_tree.find(['natmus', 'bodies', 'forearm', '2']).object;"
        "const m = group.children[0].children[0];"
        "return {scale: m.scale.toArray(), position: m.position.toArray(), quaternion: m.quaternion.toArray(),"
        "        opacity: m.material.opacity, transparent: m.material.transparent};")
    np.testing.assert_allclose(mesh["scale"], [0.05, 0.02, 0.03], atol=1e-12)
    np.testing.assert_allclose(mesh["position"], [0.0, 0.0, -0.1], atol=1e-12)
    np.testing.assert_allclose(mesh["quaternion"], [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-6)
    assert mesh["opacity"] == 0.35 and mesh["transparent"]


def test_translucent_torus_is_drawn_with_its_radii_and_pose(driver, tmp_path):
    """A wrapping surface's torus on the forearm: three.js's TorusGeometry of its outer (centre circle) and inner
    (tube) radius about its own z, turned by the shape's quaternion, translucent."""
    _open_with_forearm_shape(driver, tmp_path, lambda origin: Torus(0.012, 0.04, origin, opacity=0.35))
    assert _errors(driver) == []
    mesh = driver.execute_script(
        "const group = natmus.view.viewer.scene_tree.find(['natmus', 'bodies', 'forearm', '2']).object;"
        "const m = group.children[0].children[0];"
        "return {type: m.geometry.type, radius: m.geometry.parameters.radius, tube: m.geometry.parameters.tube,"
        "        position: m.position.toArray(), quaternion: m.quaternion.toArray(),"
        "        opacity: m.material.opacity, transparent: m.material.transparent};")
    assert (mesh["type"], mesh["radius"], mesh["tube"]) == ("TorusGeometry", 0.04, 0.012)
    np.testing.assert_allclose(mesh["position"], [0.0, 0.0, -0.1], atol=1e-12)
    np.testing.assert_allclose(mesh["quaternion"], [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-6)
    assert mesh["opacity"] == 0.35 and mesh["transparent"]
