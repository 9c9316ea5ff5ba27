"""The documentation builds with warnings as errors, documents every public name, and renders in a browser.

The site is built once (into a temporary directory) with ``sphinx-build -W --keep-going``, as
``make docs`` does. Then, as a reader would see it: every name of ``pendulum.__all__`` and of each
public subpackage's ``__all__`` has an API page; every local link and image of every page points
to a file that exists (images: valid PNG or SVG); and in headless Chromium the start page and a
gallery page are rendered, screenshot into ``docs/_build/screenshots/``, and their live DOM holds
typeset math (MathJax output, no raw TeX left) and images that loaded (``naturalWidth > 0``).
Skipped, with the reason, where Sphinx (the ``docs`` extra) or Chromium is not installed.
"""

from __future__ import annotations

import html.parser
import importlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SCREENSHOTS = DOCS / "_build" / "screenshots"
SPHINX_MISSING = [
    name
    for name in ("sphinx", "numpydoc", "sphinx_gallery", "sphinxarg", "pydata_sphinx_theme", "sphinx-mathjax-offline")
    if importlib.util.find_spec(name) is None
]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        bool(SPHINX_MISSING), reason=f"the docs extra is not installed ({', '.join(SPHINX_MISSING)}): make docs"
    ),
]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The HTML site, built from docs/ as `make docs` builds it (warnings are errors)."""
    out = tmp_path_factory.mktemp("html")
    env = dict(os.environ, MPLBACKEND="Agg")
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q", "-d", str(out / ".doctrees"),
         str(DOCS), str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, f"sphinx-build failed:\n{result.stdout[-3000:]}\n{result.stderr[-6000:]}"
    return out


def public_names() -> list[str]:
    """Every public name: pendulum.__all__ and the __all__ of each public subpackage."""
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        import pendulum_docs
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    modules = pendulum_docs.public_modules()
    return [f"{module}.{name}" for module in modules for name in pendulum_docs.public_names(module)]


def test_the_public_modules_include_every_subpackage_with_an_all():
    import pendulum

    subpackages = {
        f"pendulum.{p.name}"
        for p in Path(pendulum.__file__).parent.iterdir()
        if p.is_dir() and (p / "__init__.py").exists() and p.name not in ("commands", "__pycache__")
    }
    documented = {name.rpartition(".")[0] for name in public_names()}
    with_all = {name for name in subpackages if hasattr(importlib.import_module(name), "__all__")}
    assert with_all <= documented, f"subpackages with an __all__ but no API pages: {sorted(with_all - documented)}"


def test_every_public_name_has_an_api_page(site):
    missing, undocumented = [], []
    for fullname in public_names():
        page = site / "api" / "generated" / f"{fullname}.html"
        if not page.exists():
            missing.append(fullname)
            continue
        text = page.read_text()
        if f'id="{fullname}"' not in text:
            # a re-exported name: its page links to the page that documents it
            target = re.search(r'href="(pendulum\.[\w.]+)\.html#([\w.]+)"', text)
            if target is None or f'id="{target.group(2)}"' not in (page.parent / f"{target.group(1)}.html").read_text():
                undocumented.append(fullname)
    assert not missing, f"no API page for {missing}"
    assert not undocumented, f"API pages that document nothing: {undocumented}"


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("href", "src"):
            if attrs.get(key) and tag in ("a", "img", "script", "link", "source"):
                self.links.append((tag, attrs[key]))


def _valid_image(path: Path) -> bool:
    head = path.read_bytes()[:512]
    return head.startswith(b"\x89PNG\r\n\x1a\n") or (b"<svg" in head or head.lstrip().startswith(b"<?xml"))


def test_no_page_links_to_a_missing_local_file_or_loads_anything_from_the_network(site):
    broken, remote, bad_images = [], [], []
    for page in site.rglob("*.html"):
        if page.relative_to(site).parts[0] == "_static":
            continue  # the theme's own template fragments, not pages
        parser = _Links()
        parser.feed(page.read_text())
        for tag, link in parser.links:
            parts = urlsplit(link)
            if parts.scheme in ("http", "https") or link.startswith("//"):
                if tag != "a":  # a link out is fine; a script, style or image from the network is not
                    remote.append(f"{page.relative_to(site)}: {link}")
                continue
            if parts.scheme or not parts.path:
                continue  # mailto:, javascript:, or a fragment on the same page
            target = (page.parent / unquote(parts.path)).resolve()
            if not target.exists():
                broken.append(f"{page.relative_to(site)}: {link}")
            elif tag == "img" and not _valid_image(target):
                bad_images.append(f"{page.relative_to(site)}: {link}")
    assert not broken, f"links to missing files: {broken[:20]}"
    assert not remote, f"resources loaded from the network: {remote[:20]}"
    assert not bad_images, f"images that are not valid PNG or SVG: {bad_images[:20]}"


def test_the_stability_page_holds_the_emitted_conditions_typeset(site):
    text = (site / "stability.html").read_text()
    assert text.count('class="math') >= 20
    assert r"\Delta_3 &gt; 0 &amp;\iff k_{2} &gt;" in text or r"\Delta_3 > 0 &\iff k_{2} >" in text


def test_the_benchmark_page_is_the_rendering_of_the_committed_results(site):
    import json

    from bench import report

    results = json.loads(report.RESULTS.read_text())
    text = (site / "benchmarks.html").read_text()
    for name, row in results["work_precision"]["equal_accuracy"]["fastest"].items():
        assert report.NAMES.get(name, name) in text
        assert f"{row['best_s'] * 1e3:.3g} ms" in text
    assert "work_precision.png" in text


# ---------------------------------------------------------------------------------------------
# In a real headless browser

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")

#: Run in the page after MathJax and the images had their time: what a reader would see.
PROBE = """
<script>
window.addEventListener('load', () => setTimeout(() => {
  const images = [...document.images].map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0]);
  const text = document.querySelector('main, article, body').innerText;
  const report = {
    mathjax: document.querySelectorAll('mjx-container').length,
    mathSpans: document.querySelectorAll('.math').length,
    rawTex: (text.match(/\\\\\\(|\\\\\\[|\\$\\$|\\\\frac|\\\\begin\\{/g) || []).length,
    images: images,
  };
  const pre = document.createElement('pre');
  pre.id = 'pendulum-probe';
  pre.textContent = JSON.stringify(report);
  document.body.appendChild(pre);
}, 3000));
</script>
"""


def _chromium(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--virtual-time-budget=20000",
         *args],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium here (make docs installs it with apt-get where it can)")
@pytest.mark.parametrize("page", ["index.html", "auto_examples/plot_paper_figures.html", "stability.html"])
def test_the_page_renders_in_a_browser_with_math_typeset_and_every_image_loaded(site, page, tmp_path):
    import json

    path = site / page
    probed = path.with_name(path.stem + ".probe.html")
    probed.write_text(path.read_text().replace("</body>", PROBE + "</body>"))
    dom = _chromium("--dump-dom", probed.as_uri())
    probed.unlink()
    found = re.search(r'<pre id="pendulum-probe">(.*?)</pre>', dom.stdout, flags=re.DOTALL)
    assert found, f"the page did not finish loading in Chromium: {dom.stderr[-2000:]}"
    report = json.loads(html.unescape(found.group(1)))
    if report["mathSpans"]:
        assert report["mathjax"] >= report["mathSpans"], f"math left untypeset by MathJax: {report}"
    assert report["rawTex"] == 0, f"raw TeX in the rendered text: {report}"
    not_loaded = [src for src, ok in report["images"] if not ok]
    assert not not_loaded, f"images that did not load: {not_loaded}"
    if page != "stability.html":
        assert report["images"], "expected figures on this page"

    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    shot = SCREENSHOTS / (page.replace("/", "_").removesuffix(".html") + ".png")
    _chromium("--window-size=1280,2000", f"--screenshot={shot}", path.as_uri())
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"no screenshot written: {shot}"
