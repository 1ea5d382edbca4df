"""A generated report opens in headless Chromium with no network and no console
error; the screenshot is kept.

The report is the README's main job on a shorter run: a 75 kg patient with the
frame fixed and walking (1 step, so the animation is written and linked), the
dynamics over one revolution.  Chromium (Debian's ``chromium``, installed by
tools/setup.sh) runs with networking features off and a fresh profile; its log
(``--enable-logging=stderr --v=0``) is scanned for console messages of level
warning or error from the page, and ``--dump-dom`` shows the page rendered.

The screenshot stays in pytest's temporary folder; set EXODRAKE_KEEP_SCREENSHOT=1
to copy it to reports/browser-test/screenshot.png as well (reports/*/ is not
tracked by git).  The same report is printed to ``report.pdf`` (``--pdf``), whose
text is read back with pypdf.  Without Chromium the test fails
and says how to install it, unless EXODRAKE_NO_BROWSER=1 is set (CI never sets it).
"""

import os
import re
import shutil
import subprocess
import unicodedata
from pathlib import Path

import pytest

from exodrake.provenance import REPO_ROOT
from exodrake.stages import report as report_pipeline

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--disable-default-apps", "--mute-audio")
TIMEOUT_S = 120
#: Chromium's own log lines that say nothing about the page (no D-Bus in a
#: container, no GPU process, ...): anything from a page is "CONSOLE" or "console".
PAGE_MESSAGE = re.compile(r"CONSOLE|console|Uncaught|Refused to|net::ERR_", re.I)


def chromium() -> str:
    if os.environ.get("EXODRAKE_NO_BROWSER") == "1":
        pytest.skip("EXODRAKE_NO_BROWSER=1: browser test skipped on request")
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    pytest.fail("Chromium was not found (looked for " + ", ".join(CHROMIUM_NAMES) + "): "
                "install Debian's chromium (`apt-get update && apt-get install -y chromium`, "
                "or run tools/setup.sh), or set EXODRAKE_NO_BROWSER=1 to skip this test")


def run_chromium(binary: str, profile: Path, *args) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("http_", "https_",
                                                                     "HTTP_", "HTTPS_"))}
    return subprocess.run(
        [binary, *FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
         *args], capture_output=True, text=True, timeout=TIMEOUT_S, env=env)


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "report"
    config = report_pipeline.ReportConfig(walk=True, walk_steps=1, dynamics_cycles=1,
                                          dynamics_samples_per_cycle=36)
    config.patient.patient_mass_kg = 75.0
    config.patient_id = "browser <test> & \"quotes\""
    report_pipeline.run(config=config, out_dir=out, pdf=True)
    return out


def test_report_renders_in_chromium_with_no_console_error(report_dir, tmp_path):
    binary = chromium()
    page = (report_dir / "index.html").resolve().as_uri()
    screenshot = tmp_path / "report.png"
    shot = run_chromium(binary, tmp_path / "profile-shot", f"--screenshot={screenshot}",
                        "--window-size=1280,4000", "--hide-scrollbars", page)
    assert shot.returncode == 0, shot.stderr[-2000:]
    assert screenshot.is_file() and screenshot.stat().st_size > 20_000, \
        "the screenshot is missing or blank"
    dom = run_chromium(binary, tmp_path / "profile-dom", "--dump-dom", page)
    assert dom.returncode == 0, dom.stderr[-2000:]

    # The page rendered: its structure, the escaped id as text, the embedded plots.
    html = dom.stdout
    assert "<h2>Verdict against the safety limits <span class=\"status-word\">" in html
    assert "browser &lt;test&gt; &amp; \"quotes\"" in html
    assert len(re.findall(r'<img [^>]*src="data:image/svg\+xml;base64,', html)) >= 8
    assert 'href="animation.html"' in html and (report_dir / "animation.html").is_file()

    # No console message from the page, no blocked or failed load.
    messages = [line for run in (shot, dom) for line in run.stderr.splitlines()
                if PAGE_MESSAGE.search(line)]
    assert not messages, "\n".join(messages)

    if os.environ.get("EXODRAKE_KEEP_SCREENSHOT") == "1":
        kept = REPO_ROOT / "reports" / "browser-test"
        kept.mkdir(parents=True, exist_ok=True)
        shutil.copy(screenshot, kept / "screenshot.png")


def test_the_console_scan_sees_a_page_error(tmp_path):
    """The scan is not vacuous: a page that throws is reported."""
    binary = chromium()
    page = tmp_path / "bad.html"
    page.write_text("<!DOCTYPE html><title>t</title><script>throw new Error('boom')"
                    "</script><p>x</p>")
    run = run_chromium(binary, tmp_path / "profile", "--dump-dom", page.as_uri())
    assert [line for line in run.stderr.splitlines()
            if PAGE_MESSAGE.search(line) and "boom" in line]


#: A4 in PostScript points, and the most pages a report may print to.
A4_PT = (595.28, 841.89)
MAX_PDF_PAGES = 12


def test_pdf_opens_with_the_verdict_and_the_sign_off_on_a4(report_dir):
    chromium()
    import json

    from pypdf import PdfReader

    reader = PdfReader(report_dir / "report.pdf")
    # NFKC: Chromium's fonts print "fi" and "ff" as ligatures.
    pages = [unicodedata.normalize("NFKC", p.extract_text()) for p in reader.pages]
    text = "\n".join(pages)
    verdict = json.loads((report_dir / "summary.json").read_text())["verdict"]
    assert 1 <= len(pages) <= MAX_PDF_PAGES
    box = reader.pages[0].mediabox
    assert abs(float(box.width) - A4_PT[0]) < 1.0 and abs(float(box.height) - A4_PT[1]) < 1.0
    # Page 1: the report it is, its verdict, the governing figure, the sign-off
    # block repeating the verdict.
    first = pages[0]
    assert "exodrake report: patient browser <test> & \"quotes\"" in first
    assert "Verdict against the safety limits" in first and verdict["status"] in first
    assert "Governing" in first and verdict["governing"]["quantity"] in first
    for field in ("Sign-off", "Reviewer", "Date", "Decision", "approved with conditions",
                  "Signature", "configuration hash"):
        assert field in first
    assert "Sign-off" not in "\n".join(pages[1:])
    for heading in ("Kinematics (frame fixed)", "Joint loads", "Validation", "Provenance"):
        assert heading in text
    assert "Normal gait beside ours" in text
    # The raw listings stay out of the print.
    assert "Appendix" not in text and "resolved configuration (JSON" not in text
    # Listed in the page's files.
    assert 'href="report.pdf"' in (report_dir / "index.html").read_text()


def _badge_rows(png: Path, colour: str) -> int:
    """Rows of a screenshot holding at least 60 pixels of the verdict badge's colour
    (the badge is a filled box about 40 px tall; the block's border 2 px)."""
    import matplotlib.image as mpimg
    import numpy as np

    rgb = (mpimg.imread(png)[..., :3] * 255).round()
    target = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])
    match = np.all(np.abs(rgb - target) <= 2, axis=2)
    return int((match.sum(axis=1) >= 60).sum())


def test_the_verdict_is_on_the_first_screen_of_a_1400_px_window(report_dir, tmp_path):
    """The status badge shows in the first 900 px of a 1400 px wide window; the
    same page with 1000 px of space above the verdict does not show it there."""
    import json

    from exodrake.reporting.html import STATUS_COLOURS

    binary = chromium()
    status = json.loads((report_dir / "summary.json").read_text())["verdict"]["status"]
    colour = STATUS_COLOURS[status]
    rows = {}
    pushed = tmp_path / "pushed.html"  # self-contained: it renders anywhere
    pushed.write_text((report_dir / "index.html").read_text().replace(
        '<section id="verdict"', '<div style="height:1000px"></div><section id="verdict"', 1))
    for name, page in (("page", report_dir / "index.html"), ("pushed", pushed)):
        shot = tmp_path / f"{name}.png"
        run = run_chromium(binary, tmp_path / f"profile-{name}", f"--screenshot={shot}",
                           "--window-size=1400,900", "--hide-scrollbars",
                           page.resolve().as_uri())
        assert run.returncode == 0, run.stderr[-2000:]
        rows[name] = _badge_rows(shot, colour)
    assert rows["page"] >= 20, rows  # the badge, whole, on the first screen
    assert rows["pushed"] == 0, rows  # the measure sees a verdict that is not there


def test_the_same_page_prints_to_the_same_pdf_bytes(tmp_path):
    chromium()
    from exodrake.interop.pdf import print_to_pdf

    page = tmp_path / "p.html"
    page.write_text("<!DOCTYPE html><title>t</title><p>same page, same bytes</p>")
    print_to_pdf(page, tmp_path / "a.pdf")
    print_to_pdf(page, tmp_path / "b.pdf")
    assert (tmp_path / "a.pdf").read_bytes() == (tmp_path / "b.pdf").read_bytes()


def test_pdf_without_chromium_exits_2_before_running_anything(tmp_path, monkeypatch, capsys):
    from tests.helpers import exit_status

    from exodrake.interop import pdf

    monkeypatch.setattr(pdf, "CHROMIUM_NAMES", ("no-such-chromium",))
    out = tmp_path / "report"
    assert exit_status(["report", "--patient-mass", "75", "--no-walk", "--pdf",
                        "--out", str(out)]) == 2
    assert "--pdf: Chromium was not found" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def _colour_centre_x(png: Path, kind: str) -> tuple[int, float]:
    """(pixel count, mean x / width) of the patient's skin-coloured pixels
    ("skin": the mean x of those in the top 15 % of their height, the thighs at
    the hip, which the frame carries whatever the legs' pose) or of the
    green-grey floor ("floor") in a screenshot."""
    import matplotlib.image as mpimg
    import numpy as np

    rgb = mpimg.imread(png)[..., :3]
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    if kind == "skin":
        mask = (r - b > 0.2) & (r > g) & (g > b) & (r > 0.5)
    else:
        mask = (g - r > 0.03) & (g - b > 0.03)
    rows, cols = np.nonzero(mask)
    if kind == "skin" and rows.size:
        cols = cols[rows <= rows.min() + 0.15 * (rows.max() - rows.min())]
    return int(mask.sum()), float(cols.mean() / rgb.shape[1])


def test_the_animation_follows_the_machine_and_shows_the_patient(report_dir, tmp_path):
    """Two screenshots of animation.html as it plays (Chromium's virtual time): the
    patient's leg is drawn, and its hip stays where it was on the screen while
    the floor moves past (the frame walked about 0.2 m between them)."""
    binary = chromium()
    page = (report_dir / "animation.html").resolve().as_uri()
    shots = {}
    budgets_ms = (300, 1400)
    for budget_ms in budgets_ms:
        shot = tmp_path / f"animation_{budget_ms}.png"
        run = run_chromium(binary, tmp_path / f"profile-{budget_ms}",
                           "--enable-unsafe-swiftshader", "--window-size=900,650",
                           f"--virtual-time-budget={budget_ms}", f"--screenshot={shot}", page)
        assert run.returncode == 0, run.stderr[-2000:]
        errors = [line for line in run.stderr.splitlines()
                  if re.search(r"Uncaught|Refused to|net::ERR_", line)]
        assert not errors, "\n".join(errors)
        shots[budget_ms] = {k: _colour_centre_x(shot, k) for k in ("skin", "floor")}
    early, late = shots[budgets_ms[0]], shots[budgets_ms[1]]
    assert early["skin"][0] > 1000 and late["skin"][0] > 1000  # the patient's leg is drawn
    floor_shift = late["floor"][1] - early["floor"][1]
    patient_shift = late["skin"][1] - early["skin"][1]
    assert abs(floor_shift) > 0.005, shots  # the animation played: the floor moved
    assert abs(patient_shift) < 0.5 * abs(floor_shift), shots  # the view follows
    if os.environ.get("EXODRAKE_KEEP_SCREENSHOT") == "1":
        kept = REPO_ROOT / "reports" / "browser-test"
        kept.mkdir(parents=True, exist_ok=True)
        shutil.copy(tmp_path / f"animation_{budgets_ms[1]}.png", kept / "animation.png")


def test_the_print_is_a4_by_default_and_letter_on_request(tmp_path):
    """The page's own @page size decides the PDF's paper (Chromium honours it)."""
    chromium()
    from pypdf import PdfReader

    from exodrake.interop.pdf import print_to_pdf
    from exodrake.reporting.html import PAPER_SIZES, html_page

    sizes = {}
    for paper in ("a4", "letter"):
        page = tmp_path / f"{paper}.html"
        page.write_text(html_page("t", "<p>paper</p>", PAPER_SIZES[paper]))
        print_to_pdf(page, tmp_path / f"{paper}.pdf")
        box = PdfReader(tmp_path / f"{paper}.pdf").pages[0].mediabox
        sizes[paper] = (float(box.width), float(box.height))
    assert abs(sizes["a4"][0] - A4_PT[0]) < 1.0 and abs(sizes["a4"][1] - A4_PT[1]) < 1.0
    assert abs(sizes["letter"][0] - 612.0) < 1.0 and abs(sizes["letter"][1] - 792.0) < 1.0
