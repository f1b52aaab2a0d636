"""The executed book, end to end (marked ``pipeline``).

Every chapter notebook is executed with the ``quick`` profile, the book is
built from those executed copies (warnings as errors), and headless Chromium
opens every page (:func:`browser_problems`): no console errors, every image
loaded, MathJax typeset at least one equation on each chapter page, every
figure of a chapter page captioned (its claim links resolving), no request
to a non-local URL, every mode-shape animation plays with the network cut off,
and every claim link of the scorecard, errata and conclusions pages resolves
to an element of the chapter page it names.
Screenshots of the landing page and one chapter page are saved to
``artifacts/``.

Every notebook is executed a second time, in the same pool of parallel
workers as the first (so the check costs CPU, not a serial second pass), and
under another OpenBLAS kernel (``$CFS_SECOND_KERNEL``, default
``Sandybridge``; the machine's own is Haswell-class): the two results JSON
must agree as :func:`cfs_book.determinism.compare_results` requires --
identical except for computed numbers, which may move by 1 % of their claim's
tolerance band -- and every claim's pass/fail must be the same.  With
``CFS_SECOND_KERNEL=`` (empty) the second execution uses the same kernel and
the JSON must be byte-identical.  The first execution may come from the cache
(``build/cache``); the second never does.  The second execution builds every
figure but renders none (:mod:`cfs_book.nofigures`): only its results JSON is
compared, and the book is built from the first (measured: a quarter of a
chapter's CPU time is the SVG rendering of its figures).
"""
from __future__ import annotations

import functools
import http.server
import json
import os
import shutil
import threading

import pytest

from cfs_book import pipeline, runner
from cfs_book.cache import inputs_digest
from cfs_book.determinism import compare_results, verdict_differences

pytestmark = pytest.mark.pipeline

ROOT = pipeline.ROOT
BUILD = ROOT / "build" / "quick"
ARTIFACTS = ROOT / "artifacts"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
SECOND_KERNEL = os.environ.get("CFS_SECOND_KERNEL", "Sandybridge") or None
SAME_KERNEL = (SECOND_KERNEL or None) == (os.environ.get("OPENBLAS_CORETYPE") or None)
SECOND = BUILD / "second-execution"


@pytest.fixture(scope="module")
def executions():
    """Both executions of every notebook (quick), in one pool of workers, longest first."""
    if BUILD.exists():
        shutil.rmtree(BUILD)
    first = pipeline.chapter_jobs("quick", BUILD / "book" / "chapters", BUILD / "results")
    second = pipeline.chapter_jobs("quick", SECOND / "chapters", SECOND / "results", coretype=SECOND_KERNEL,
                                   use_cache=False, figures=False)
    report = runner.run_jobs(first + second, inputs=inputs_digest(pipeline.ROOT))
    print(report.summary())
    # each execution's wall and CPU time, for benchmarks/ci_model.py
    (BUILD / "executions.json").write_text(json.dumps(
        [{"name": o.job.name, "status": o.status, "seconds": round(o.seconds, 2), "cpu_seconds": o.cpu_seconds}
         for o in report.outcomes], indent=1))
    n = len(first)
    return {"first": report.outcomes[:n], "second": report.outcomes[n:]}


@pytest.fixture(scope="module")
def built_book(executions):
    """The book built from the first execution of every notebook."""
    failed = [o for o in executions["first"] if o.status == "failed"]
    if failed:
        pytest.fail(str(runner.ChapterFailures(failed)), pytrace=False)
    return pipeline.build_book("quick", build_dir=BUILD, results_dir=BUILD / "results", execute=False)


def test_every_notebook_has_results(built_book):
    stems = pipeline.available_notebooks()
    assert stems, "no chapter notebooks found"
    for stem in stems:
        data = json.loads((BUILD / "results" / f"{stem}.json").read_text())
        assert data["notebook"] == stem and data["profile"] == "quick"
        assert data["claims"], f"{stem} recorded no claims"
        for c in data["claims"]:
            assert set(c) >= {"id", "thesis", "value", "rel_diff", "tol", "pass", "note"}


def test_every_chapter_page_built(built_book):
    html = built_book.parent
    for stem in pipeline.available_notebooks():
        page = html / "chapters" / f"{stem}.html"
        assert page.exists(), f"chapter page {page} missing"
    assert (html / "scorecard.html").exists()
    score = (html / "scorecard.html").read_text()
    for stem in pipeline.available_notebooks():
        assert stem in score, f"scorecard lacks {stem}"


def test_errata_and_conclusions_name_only_recorded_claims(built_book):
    """Every claim id in data/errata.yaml and data/conclusions.yaml is recorded by a notebook of the build."""
    from cfs_book import pages
    from cfs_support.results import load_results

    results = load_results(BUILD / "results")
    for what, ids in (("data/errata.yaml", pages.errata_claim_ids(pages.load_errata())),
                      ("data/conclusions.yaml", pages.conclusions_claim_ids(pages.load_conclusions()))):
        missing = pages.missing_claims(ids, results)
        assert not missing, f"{what} names claims no notebook recorded: {missing}"
    html = built_book.parent
    for name in ("errata.html", "conclusions.html"):
        assert (html / name).exists(), f"{name} not built"


def _pairs(executions):
    """(stem, first results, second results) of every notebook; a failed second execution fails the test."""
    failed = [o for o in executions["second"] if o.status == "failed"]
    if failed:
        pytest.fail(str(runner.ChapterFailures(failed)), pytrace=False)
    for a, b in zip(executions["first"], executions["second"]):
        yield a.job.stem, json.loads(a.job.results.read_text()), json.loads(b.job.results.read_text())


def test_results_are_deterministic(built_book, executions):
    problems = []
    for stem, first, second in _pairs(executions):
        problems += [f"{stem}: {p}" for p in compare_results(first, second, same_kernel=SAME_KERNEL)]
    how = "on the same kernel" if SAME_KERNEL else f"with the second under OPENBLAS_CORETYPE={SECOND_KERNEL}"
    assert not problems, f"two quick executions ({how}) differ beyond what is allowed:\n" + "\n".join(problems)


def test_claim_verdicts_do_not_depend_on_the_blas_kernel(built_book, executions):
    diffs = []
    for stem, first, second in _pairs(executions):
        diffs += [f"{stem}: {d}" for d in verdict_differences(first, second)]
    assert not diffs, (f"claims whose pass/fail changes under OPENBLAS_CORETYPE={SECOND_KERNEL}:\n"
                       + "\n".join(diffs))


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # noqa: D401 - silence the test log
        pass


@pytest.fixture(scope="module")
def served_book(built_book):
    handler = functools.partial(_QuietHandler, directory=str(built_book.parent))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


#: Book pages generated from the results (cfs_book.pages and the scorecard), whose claim links are checked.
LINKING_PAGES = ("scorecard.html", "errata.html", "conclusions.html")


def book_pages() -> list[str]:
    """Every page of the built book: landing, results pages, rerun, every chapter."""
    return ["index.html", *LINKING_PAGES, "rerun.html"] + [f"chapters/{s}.html" for s in pipeline.available_notebooks()]


_ANIMATION_STATE = """() => Array.from(document.querySelectorAll('.modeanim')).map(w => ({
    id: w.id, frame: +w.getAttribute('data-frame'),
    points: Array.from(w.querySelectorAll('polyline')).map(p => p.getAttribute('points') || '').join('|')}))"""

# every figure of a chapter page (an image or a mode-shape animation in a cell's output) is followed directly by
# its caption (cfs_support.figures), every caption follows a figure, and its claim links resolve on the same page
_FIGURE_CAPTIONS = """() => {
  const bad = [];
  for (const out of document.querySelectorAll('.cell_output')) {
    const items = Array.from(out.querySelectorAll('img, .modeanim, .figure-caption'))
      .filter(el => el.classList.contains('modeanim') || !el.closest('.modeanim'));
    items.forEach((el, k) => {
      const isCap = el.classList.contains('figure-caption');
      const other = isCap ? items[k - 1] : items[k + 1];
      if (!other || other.classList.contains('figure-caption') === isCap)
        bad.push(isCap ? `caption ${el.id} follows no figure`
                       : `figure ${el.getAttribute('src') || el.id} has no caption`);
    });
  }
  for (const a of document.querySelectorAll('.figure-caption a.claim-link')) {
    if (a.pathname !== location.pathname || !document.getElementById(decodeURIComponent(a.hash.slice(1))))
      bad.push(`caption claim link ${a.getAttribute('href')} has no target on this page`);
  }
  return bad;
}"""


def browser_problems(base_url: str, pages: list[str], chromium: str, artifacts=None) -> list[str]:
    """Open every page in headless Chromium and list what is wrong.

    Every page: no console error, every image loaded, no request to a non-local
    URL.  Chapter pages: MathJax typeset an equation, at least one figure, the
    claim anchors take no space, every figure directly followed by its caption
    whose claim links resolve on the page.  Pages with mode-shape animations: each one
    plays (its frame counter and its drawing change over time) with the
    network cut off.  Pages that link claims (scorecard, errata, conclusions):
    every link's target element exists on the chapter page it names.
    """
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    from playwright.sync_api import sync_playwright

    problems, links = [], {}
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=chromium,
            args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"],
        )
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        # a wait, not a timing assertion: on a loaded 2-core machine (make test runs the other kernels' unit tests
        # beside this stage) a page has been seen to take over 30 s to fall network-idle
        page.set_default_timeout(180_000)
        console_errors, remote = [], []
        page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: console_errors.append(str(e)))
        page.on("response", lambda r: console_errors.append(f"HTTP {r.status} {r.url}") if r.status >= 400 else None)

        def guard(route):
            url = route.request.url
            if url.startswith(base_url) or url.startswith("data:") or url.startswith("blob:"):
                route.continue_()
            else:
                remote.append(url)
                route.abort()

        page.route("**/*", guard)
        pending = set()
        page.on("request", lambda r: pending.add(r.url))
        page.on("requestfinished", lambda r: pending.discard(r.url))
        page.on("requestfailed", lambda r: pending.discard(r.url))
        for rel in pages:
            console_errors.clear()
            remote.clear()
            page.goto(f"{base_url}/{rel}", wait_until="load")
            try:
                page.wait_for_load_state("networkidle", timeout=15000)
            except PlaywrightTimeout:
                # Chromium sometimes never reports "networkidle" on a loaded machine although no request is
                # pending (seen on random pages); the checks below wait for what they need explicitly.
                print(f"{rel}: not network-idle after 15 s; pending: {sorted(pending)[:5]}")
            page.wait_for_function("Array.from(document.images).every(i => i.complete)", timeout=60000)
            broken = page.evaluate(
                "Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
            )
            if rel.startswith("chapters/"):
                try:
                    page.wait_for_selector("mjx-container", state="attached", timeout=120_000)
                except Exception:
                    problems.append(f"{rel}: no equation typeset by MathJax")
                n_img = page.evaluate("document.images.length")
                if n_img == 0:
                    problems.append(f"{rel}: chapter page has no figure")
                tall = page.evaluate("""() => Array.from(document.querySelectorAll('.claim-anchors')).map(
                    a => (a.closest('.output') || a).getBoundingClientRect().height).filter(h => h > 2).length""")
                if tall:
                    problems.append(f"{rel}: {tall} claim-anchor outputs take visible space")
                problems += [f"{rel}: {p}" for p in page.evaluate(_FIGURE_CAPTIONS)]
            before = page.evaluate(_ANIMATION_STATE)
            if before:
                page.wait_for_timeout(800)
                after = {a["id"]: a for a in page.evaluate(_ANIMATION_STATE)}
                for a in before:
                    b = after.get(a["id"])
                    if b is None or not b["frame"] > a["frame"] or b["points"] == a["points"]:
                        problems.append(f"{rel}: animation {a['id']} does not play offline "
                                        f"(frame {a['frame']} -> {None if b is None else b['frame']})")
            if rel in LINKING_PAGES:
                hrefs = page.evaluate("Array.from(document.querySelectorAll('a.claim-link')).map(a => a.href)")
                if not hrefs:
                    problems.append(f"{rel}: no claim links")
                for h in hrefs:
                    target, _, frag = h.partition("#")
                    links.setdefault(target, {}).setdefault(frag, rel)
            if broken:
                problems.append(f"{rel}: images not loaded {broken}")
            if console_errors:
                problems.append(f"{rel}: console errors {console_errors}")
            if remote:
                problems.append(f"{rel}: requests to non-local URLs {remote}")
            if artifacts is not None:
                if rel == "index.html":
                    page.screenshot(path=str(artifacts / "landing.png"), full_page=False)
                if rel == f"chapters/{pipeline.available_notebooks()[0]}.html":
                    page.screenshot(path=str(artifacts / "chapter.png"), full_page=False)
        for target, frags in sorted(links.items()):
            page.goto(target, wait_until="load")
            ids = list(frags)
            missing = page.evaluate("ids => ids.filter(i => !document.getElementById(i))", ids)
            for frag in missing:
                problems.append(f"{frags[frag]}: claim link {target}#{frag} has no target element")
        browser.close()
    return problems


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (make test installs it)")
def test_browser_check(served_book):
    ARTIFACTS.mkdir(exist_ok=True)
    problems = browser_problems(served_book, book_pages(), CHROMIUM, ARTIFACTS)
    assert not problems, "\n".join(problems)
