"""report.html in a real browser: nothing fetched, every formula rendered as math.

Debian's ``chromium`` (installed by .ci/run) runs headless, behind a dead
proxy (127.0.0.1:9), with a net log, and is driven over the DevTools
protocol on a pipe (``--remote-debugging-pipe``: NUL-separated JSON, read by
the browser on fd 3 and written on fd 4), so no port is opened. The page is
opened in a tab whose network events are already being recorded, so every
request the page makes is seen, even one its Content-Security-Policy
blocks; the net log must show no request of the page's either (the
browser's own background requests carry no initiator). Then a script
evaluated through the protocol, not by the page, measures the layout: every
formula is a MathML ``<math>`` laid out as math (display ``block math``),
every fraction's numerator sits above its denominator and every dot above
its symbol, and no TeX source shows outside the tables (an erratum may
quote TeX, as text). The page is the report of a small topology whose file
texts are hostile (tests/test_report.py), so no script or link may appear.
A page of TeX for MathJax from a CDN, as the report used to be, fails every
one of these checks (``test_the_checks_catch_a_cdn_tex_page``)."""

import fcntl
import json
import os
import re
import select
import signal
import subprocess
import time

import pytest

import rfsea_gen
from rfsea_gen.report import CSP, build_report, to_html

from harness import math_blocks, tool
from topologies import HOSTILE_DESCRIPTION, HOSTILE_LINE_ERRATUM, HOSTILE_ONE_LINE

pytestmark = pytest.mark.slow

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--proxy-server=127.0.0.1:9", "--remote-debugging-pipe"]
TIMEOUT = 60

# Evaluated in the page by the DevTools protocol (the page's CSP forbids its own scripts).
LAYOUT = r"""(() => {
  const box = e => e.getBoundingClientRect();
  const all = tag => [...document.getElementsByTagName(tag)];
  const maths = all("math");
  return {
    maths: maths.length,
    mathml: maths.filter(m => m.namespaceURI === "http://www.w3.org/1998/Math/MathML").length,
    display: [...new Set(maths.map(m => getComputedStyle(m).display))],
    fractions: all("mfrac").length,
    stacked: all("mfrac").filter(
      f => box(f.children[0]).bottom <= box(f.children[1]).top + 1).length,
    dotted: all("mover").length,
    above: all("mover").map(m => [box(m.children[0]), box(m.children[1])]).filter(
      ([base, dot]) => dot.top < base.top && dot.left < base.right && dot.right > base.left)
      .length,
    active: document.querySelectorAll(
      "script, a, link, iframe, object, embed, base, form, [href], [onerror]").length,
    images: all("img").filter(i => !i.src.startsWith("data:image/png;base64,")).length,
    title: document.title,
    text: document.body.innerText,
    prose: [...document.body.children].filter(e => e.tagName !== "TABLE")
      .map(e => e.innerText).join("\n"),
  };
})()"""


class Browser:
    """Chromium headless, spoken to over its DevTools pipe."""

    def __init__(self, exe, workdir):
        to_browser, self._write = os.pipe()
        self._read, from_browser = os.pipe()
        # above 4, so that placing them on 3 and 4 in the child cannot overwrite one
        keep = [fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10) for fd in (to_browser, from_browser)]
        os.close(to_browser)
        os.close(from_browser)

        def on_pipe_fds():
            os.dup2(keep[0], 3)
            os.dup2(keep[1], 4)

        self.netlog = workdir / "net.json"
        self.stderr = workdir / "stderr.txt"
        with open(self.stderr, "wb") as err:
            self.proc = subprocess.Popen(
                [exe, *FLAGS, f"--user-data-dir={workdir / 'profile'}",
                 f"--log-net-log={self.netlog}", "about:blank"],
                stdin=subprocess.DEVNULL, stdout=err, stderr=err, close_fds=False,
                preexec_fn=on_pipe_fds, start_new_session=True)
        for fd in keep:
            os.close(fd)
        self._buffer, self._id, self.events = b"", 0, []

    def _message(self, deadline):
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._read], [], [], left)[0]:
                raise TimeoutError(f"chromium did not answer within {TIMEOUT} s")
            chunk = os.read(self._read, 1 << 20)
            if not chunk:
                raise EOFError("chromium closed its pipe:\n"
                               + self.stderr.read_text(errors="replace")[-2000:])
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method, session=None, **params):
        """Call ``method``; the events that arrive meanwhile go to ``events``."""
        self._id += 1
        message = {"id": self._id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + TIMEOUT
        while True:
            answer = self._message(deadline)
            if answer.get("id") == self._id:
                assert "error" not in answer, f"{method}: {answer['error']}"
                return answer["result"]
            self.events.append(answer)

    def wait_for(self, event, since=0):
        deadline = time.monotonic() + TIMEOUT
        while not any(m.get("method") == event for m in self.events[since:]):
            self.events.append(self._message(deadline))

    def close(self):
        try:
            self.send("Browser.close")
            self.proc.wait(TIMEOUT)
        except (AssertionError, OSError, TimeoutError, EOFError, subprocess.TimeoutExpired):
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        finally:
            os.close(self._write)
            os.close(self._read)


def visit(exe, page, workdir):
    """Open ``page`` (a file) in a fresh browser: ``(layout, requests, netlog)`` with
    the URLs of every request the page made, as the page's network events and as
    the browser's net log (requests with an initiator) saw them."""
    url = page.resolve().as_uri()
    browser = Browser(exe, workdir)
    try:
        target = browser.send("Target.createTarget", url="about:blank")["targetId"]
        session = browser.send("Target.attachToTarget", targetId=target,
                               flatten=True)["sessionId"]
        browser.send("Network.enable", session)
        browser.send("Page.enable", session)
        since = len(browser.events)
        assert "errorText" not in browser.send("Page.navigate", session, url=url)
        browser.wait_for("Page.loadEventFired", since)
        layout = browser.send("Runtime.evaluate", session, expression=LAYOUT,
                              returnByValue=True)["result"]["value"]
    finally:
        browser.close()
    requests = [m["params"]["request"]["url"] for m in browser.events
                if m.get("method") == "Network.requestWillBeSent"
                and m["params"]["request"]["url"] != url]
    log = json.loads(browser.netlog.read_text())
    start = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    netlog = [e["params"]["url"] for e in log["events"]
              if e["type"] == start and e.get("params", {}).get("initiator", "not an origin")
              != "not an origin"]
    return layout, requests, netlog


def problems(layout, requests, netlog, formulas):
    """What is wrong with a visit to a report of ``formulas`` formulas: check -> why."""
    found = {}
    fetched = [u for u in requests if not u.startswith("data:image/png;base64,")]
    if fetched:
        found["requests"] = f"the page requested {fetched}"
    if [u for u in netlog if re.match(r"(https?|wss?)://", u)]:
        found["netlog"] = f"the net log has the page's requests {netlog}"
    if not layout["maths"] == layout["mathml"] == formulas:
        found["maths"] = (f"{layout['maths']} math elements ({layout['mathml']} MathML), "
                          f"not the {formulas} formulas")
    if layout["display"] != ["block math"]:
        found["display"] = f"formulas displayed as {layout['display']}, not as block math"
    if not layout["fractions"] or layout["stacked"] != layout["fractions"]:
        found["fractions"] = f"{layout['stacked']} of {layout['fractions']} fractions stacked"
    if not layout["dotted"] or layout["above"] != layout["dotted"]:
        found["dots"] = f"{layout['above']} of {layout['dotted']} dots above their symbol"
    tex = re.findall(r"\\(?:frac|dot|ddot|left|right|begin|mathrm|quad)\b|\\\[", layout["prose"])
    if tex:
        found["tex"] = f"TeX source on the page: {sorted(set(tex))}"
    if layout["active"] or layout["images"]:
        found["active"] = (f"{layout['active']} scripts or links, {layout['images']} images "
                           "not embedded")
    return found


@pytest.fixture(scope="module")
def chromium():
    return tool("chromium")


@pytest.fixture(scope="module")
def hostile_page(chromium, tmp_path_factory):
    """``(path of report.html, formulas)`` of the hostile topology."""
    work = tmp_path_factory.mktemp("browser")
    (work / "hostile.toml").write_text(HOSTILE_ONE_LINE)
    report = build_report(rfsea_gen.load(work / "hostile.toml"))
    page = work / "report.html"
    page.write_text(to_html(report))
    return page, math_blocks(report)


def test_report_renders_offline_as_mathml(chromium, hostile_page, tmp_path):
    page, formulas = hostile_page
    layout, requests, netlog = visit(chromium, page, tmp_path)
    assert problems(layout, requests, netlog, formulas) == {}
    # the file's texts are on the page as text, and none of them ran
    assert HOSTILE_DESCRIPTION in layout["text"]
    assert HOSTILE_LINE_ERRATUM in layout["text"]
    assert layout["title"] == "rfsea-gen report: onemass"


def test_the_checks_catch_a_cdn_tex_page(chromium, hostile_page, tmp_path):
    """The report as it was: TeX between \\[ \\] for MathJax from a CDN, no CSP."""
    page, formulas = hostile_page
    text = page.read_text().replace(f'<meta http-equiv="Content-Security-Policy" '
                                    f'content="{CSP}">', "")
    text = re.sub(r"<math display=\"block\">.*?</math>", r"\\[\\frac{1}{2} \\dot{x}\\]", text)
    text = text.replace("</head>", '<script async src="https://cdn.jsdelivr.net/npm/mathjax@3/'
                                   'es5/tex-chtml.js"></script></head>')
    old = tmp_path / "old.html"
    old.write_text(text)
    found = problems(*visit(chromium, old, tmp_path), formulas)
    assert set(found) == {"requests", "netlog", "maths", "display", "fractions", "dots",
                          "tex", "active"}, found
    assert "cdn.jsdelivr.net" in found["requests"] and "cdn.jsdelivr.net" in found["netlog"]
