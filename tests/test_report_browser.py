"""The report in a real browser: headless Chromium renders report.html offline; every image decodes
(naturalWidth > 0), the page logs no console error, loads no resource from the network, and a screenshot is
saved. Needs Debian's chromium (``.ci/run`` installs it); skipped elsewhere unless CI is set."""

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from prctl.app.report import build_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CI_STUDY = Path(__file__).resolve().parents[1] / "reports" / "ci.toml"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-default-apps", "--host-resolver-rules=MAP * ~NOTFOUND", "--virtual-time-budget=5000"]

# appended to a copy of the page: after load, write what the page saw into a <pre id="probe"> for --dump-dom
_PROBE = """<script>
window.addEventListener('load', () => {
  const imgs = Array.from(document.images).map(i => ({w: i.naturalWidth, h: i.naturalHeight, done: i.complete}));
  const res = performance.getEntriesByType('resource').map(r => r.name).filter(n => !n.startsWith('data:'));
  const links = Array.from(document.querySelectorAll("a[href^='#']")).map(
    a => !!document.getElementById(a.getAttribute('href').slice(1)));
  const p = document.createElement('pre'); p.id = 'probe';
  p.textContent = JSON.stringify({imgs: imgs, resources: res, links: links});
  document.body.appendChild(p);
});
</script>"""


def _chromium(*args, cwd):
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={cwd / 'profile'}", *args], capture_output=True,
                          text=True, timeout=180, cwd=cwd)


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"), reason="chromium not installed")
def test_report_renders_offline_in_chromium(tmp_path):
    assert CHROMIUM is not None, "CI must install Debian's chromium (.ci/run does)"
    out = tmp_path / "report"
    build_report(CI_STUDY, out)
    page = (out / "report.html").read_text()
    assert not re.search(r"""(src|href)\\s*=\\s*['"]?(https?:)?//""", page)  # nothing refers to the network
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", _PROBE + "</body>"))
    r = _chromium("--enable-logging=stderr", "--v=0", "--dump-dom", probe.as_uri(), cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r'<pre id="probe">(.*?)</pre>', r.stdout, re.S)
    assert m, r.stdout[-2000:]
    seen = json.loads(m.group(1).replace("&quot;", '"'))
    assert len(seen["imgs"]) == page.count("<img") >= 1
    assert all(i["w"] > 0 and i["h"] > 0 and i["done"] for i in seen["imgs"])
    assert seen["resources"] == []
    assert len(seen["links"]) >= 6 and all(seen["links"])  # the table of contents and the summary link to sections
    console = [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln and ("error" in ln.lower())]
    assert console == [], console
    shot = tmp_path / "report.png"
    r = _chromium(f"--screenshot={shot}", "--window-size=1200,1600", (out / "report.html").as_uri(), cwd=tmp_path)
    assert r.returncode == 0 and shot.stat().st_size > 10_000
    keep = os.environ.get("PRCTL_SCREENSHOT_DIR")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, Path(keep) / "report.png")
