"""The page at ``/`` in a real browser (Debian's chromium, headless, driven by selenium): upload the
sample, see the depth image and the point cloud, turn it with the mouse, plot a trajectory; the
page loads nothing from outside.

``UNDEMON_BROWSER_TESTS=required`` (CI) fails instead of skipping when chromium is missing;
``UNDEMON_SCREENSHOT=PATH`` saves the page after the run (docs/images/serve_page.png).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from serve_process import ServerProcess, server_fixture

ROOT = Path(__file__).resolve().parents[3]
STREET = ROOT / "samples" / "street.png"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def _need_browser() -> None:
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not Path(p).is_file()]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("selenium")
    if missing:
        if os.environ.get("UNDEMON_BROWSER_TESTS") == "required":
            pytest.fail(f"browser test needs {', '.join(missing)} (apt-get install chromium chromium-driver)")
        pytest.skip(f"no {', '.join(missing)}")


server = server_fixture("--workers", "2")


@pytest.fixture(scope="module")
def browser():  # selenium.webdriver.Chrome
    _need_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,1720",
                "--hide-scrollbars", "--no-first-run", "--disable-extensions"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _wait(driver, script: str, timeout: float = 60):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, timeout, poll_frequency=0.1).until(lambda d: d.execute_script(script))


def test_page_shows_depth_point_cloud_and_trajectory(server: ServerProcess, browser) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    origin = f"http://{server.host}:{server.port}"
    browser.get(origin + "/")
    _wait(browser, "return document.body.dataset.ready === '1'")
    browser.find_element(By.ID, "file").send_keys(str(STREET))  # a real upload of the sample
    _wait(browser, "return document.body.dataset.depthLoaded === '1' && +document.body.dataset.cloudPoints > 1000")
    assert browser.execute_script("return document.getElementById('depth-img').naturalWidth") == 1242
    assert browser.execute_script("return document.getElementById('input-img').naturalHeight") == 375
    assert "1242x375" in browser.find_element(By.ID, "depth-status").text
    lit = ("const c = document.getElementById('cloud'); const d = c.getContext('2d').getImageData(0, 0, c.width, "
           "c.height).data; let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i] + d[i+1] + d[i+2] > 60) n++; "
           "return n;")
    assert browser.execute_script(lit) > 5000  # coloured points drawn
    before = browser.execute_script("return document.getElementById('cloud').toDataURL()")
    cloud = browser.find_element(By.ID, "cloud")
    ActionChains(browser).click_and_hold(cloud).move_by_offset(150, 40).release().perform()
    assert browser.execute_script("return document.getElementById('cloud').toDataURL()") != before  # it turned
    ActionChains(browser).click_and_hold(cloud).move_by_offset(-110, -25).release().perform()
    browser.find_element(By.ID, "sample-sequence").click()
    _wait(browser, "return document.body.dataset.trajectoryPoints === '20'")
    assert "20 frames, path length" in browser.find_element(By.ID, "odometry-status").text
    resources = browser.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert resources and all(url.startswith(origin + "/") or url.startswith("blob:") for url in resources), resources
    shot = os.environ.get("UNDEMON_SCREENSHOT")
    if shot:
        browser.execute_script("window.scrollTo(0, 0)")
        browser.save_screenshot(shot)


def test_page_reports_an_error_in_one_line(server: ServerProcess, browser, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By

    bad = tmp_path / "broken.png"
    bad.write_bytes(STREET.read_bytes()[:3000])
    browser.get(f"http://{server.host}:{server.port}/")
    _wait(browser, "return document.body.dataset.ready === '1'")
    browser.find_element(By.ID, "file").send_keys(str(bad))
    _wait(browser, "return document.getElementById('depth-status').className.includes('error')")
    assert "400: upload: truncated PNG" in browser.find_element(By.ID, "depth-status").text
