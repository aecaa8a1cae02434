"""Headless Chromium driven by the DevTools protocol over a pipe (--remote-debugging-pipe:
NUL-terminated JSON on the child's fds 3 and 4), so no WebSocket client is needed. The
browser is Debian's `chromium`; a missing one is a failure naming what to install.
"""

import base64
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
import time

# WebGL through SwiftShader (no GPU on CI); --no-sandbox because CI runs as root.
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader",
                  "--use-angle=swiftshader", "--ignore-gpu-blocklist", "--disable-gpu-sandbox",
                  "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                  "--mute-audio", "--hide-scrollbars", "--remote-debugging-pipe"]


def chromium_path() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _above(fd: int, lowest: int) -> int:
    import fcntl
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, lowest)
    os.close(fd)
    return moved


class Browser:
    """One Chromium process and one page of it."""

    def __init__(self, width: int = 1280, height: int = 800):
        path = chromium_path()
        if path is None:
            raise AssertionError("chromium is not installed: tests/run.sh installs Debian's "
                                 "`chromium` (apt-get install chromium)")
        self.profile = tempfile.mkdtemp(prefix="quadsitl-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        # Moved above 4 first: dup2 onto the same number would keep the close-on-exec flag.
        to_browser_r = _above(to_browser_r, 10)
        from_browser_w = _above(from_browser_w, 10)

        def child_fds():
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        self.stderr_path = os.path.join(self.profile, "stderr.txt")
        with open(self.stderr_path, "wb") as err:
            self.popen = subprocess.Popen(
                [path, *CHROMIUM_FLAGS, f"--window-size={width},{height}",
                 f"--user-data-dir={self.profile}", "about:blank"],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
                close_fds=False, preexec_fn=child_fds, start_new_session=True)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.pid = self.popen.pid
        self._buffer = b""
        self._next_id = 0
        self._events = []
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=page["targetId"],
                                 flatten=True)["sessionId"]
        self.call("Page.enable", session=True)
        self.call("Runtime.enable", session=True)

    def _send(self, message: dict):
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")

    def _receive(self, timeout_s: float) -> dict:
        end = time.monotonic() + timeout_s
        while b"\0" not in self._buffer:
            if time.monotonic() > end:
                raise AssertionError(f"chromium said nothing for {timeout_s} s")
            if self.popen.poll() is not None:
                raise AssertionError(f"chromium exited with {self.popen.returncode}: "
                                     f"{open(self.stderr_path, errors='replace').read()[-2000:]}")
            ready, _, _ = select.select([self._from_browser], [], [], 0.1)
            if ready:
                self._buffer += os.read(self._from_browser, 1 << 20)
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, session: bool = False, timeout_s: float = 30.0, **params):
        """One DevTools command; its result, or an AssertionError with the error."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        self._send(message)
        while True:
            reply = self._receive(timeout_s)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise AssertionError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._events.append(reply)

    def console_errors(self) -> list[str]:
        """Exceptions the page threw, as DevTools reported them."""
        return [json.dumps(e["params"]["exceptionDetails"])[:500] for e in self._events
                if e.get("method") == "Runtime.exceptionThrown"]

    def goto(self, url: str):
        self.call("Page.navigate", session=True, url=url)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (promises awaited)."""
        result = self.call("Runtime.evaluate", session=True, expression=expression,
                           returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise AssertionError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout_s: float, what: str):
        """Polls `expression` until it is truthy; returns its value."""
        end = time.monotonic() + timeout_s
        last = None
        while time.monotonic() < end:
            try:
                last = self.evaluate(expression)
            except AssertionError as e:
                last = str(e)
            else:
                if last:
                    return last
            time.sleep(0.1)
        raise AssertionError(f"{what} not within {timeout_s} s (last: {last}); page errors: "
                             f"{self.console_errors()}")

    def probe(self) -> dict:
        """The page's test hook: what it rendered, read back from the drawn objects."""
        return self.evaluate("window.quadsitlView && window.quadsitlView.probe()")

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def close(self):
        """Stops the browser: Browser.close over the pipe, then by PID (SIGTERM, then
        SIGKILL to its process group, the renderer and GPU processes it started), and
        removes its profile. On this project's CI VM a browser that showed a live page
        sometimes leaves a thread in uninterruptible sleep (D, in the kernel's
        __flush_work) after SIGKILL: it is killed but not yet reaped, which is said, not
        waited for."""
        if self.popen.poll() is None:
            try:
                self._next_id += 1
                self._send({"id": self._next_id, "method": "Browser.close"})
            except OSError:
                pass
            try:
                self.popen.wait(3)
            except subprocess.TimeoutExpired:
                os.killpg(self.pid, signal.SIGTERM)
                try:
                    self.popen.wait(2)
                except subprocess.TimeoutExpired:
                    os.killpg(self.pid, signal.SIGKILL)
                    try:
                        self.popen.wait(10)
                    except subprocess.TimeoutExpired:
                        print(f"chromium (pid {self.pid}) was sent SIGKILL and is not reaped "
                              f"yet: {_state(self.pid)}")
        for fd in (self._to_browser, self._from_browser):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self.profile, ignore_errors=True)


def _state(pid: int) -> str:
    """Each thread's state and kernel wait channel, from /proc."""
    out = []
    for task in sorted(os.listdir(f"/proc/{pid}/task")):
        try:
            with open(f"/proc/{pid}/task/{task}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
            with open(f"/proc/{pid}/task/{task}/wchan") as f:
                out.append(f"{task} {state} {f.read() or '-'}")
        except OSError:
            pass
    return ", ".join(out)
