"""A rotsyncd child process for the CLI tests, listening on 127.0.0.1 port
0 and awaited by its ready line (as tests/support does for C++), and
read_line, a bounded read of one line from a pipe."""

import json
import os
import select
import signal
import subprocess
import tempfile
import time

READY_TIMEOUT = 10.0


def read_line(stream, timeout):
    """One line from a pipe within `timeout` seconds: '' on EOF or timeout."""
    deadline = time.monotonic() + timeout
    data = b""
    fd = stream.fileno()
    while not data.endswith(b"\n"):
        left = deadline - time.monotonic()
        if left <= 0:
            return ""
        ready, _, _ = select.select([fd], [], [], left)
        if not ready:
            return ""
        chunk = os.read(fd, 1)  # byte by byte: what follows stays unread
        if not chunk:
            return ""
        data += chunk
    return data.decode()


class Rotsyncd:
    """A rotsyncd child process (the binary at `path`), ready to serve:
    its gRPC and metrics addresses, port and whether it serves TLS, from the
    ready line."""

    def __init__(self, path, *extra_args):
        self.stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [path, "--listen", "127.0.0.1:0", "--metrics-listen",
             "127.0.0.1:0", *extra_args],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=self.stderr)
        line = read_line(self.proc.stdout, READY_TIMEOUT)
        if not line:
            self.proc.kill()
            self.proc.wait()
            raise RuntimeError(
                f"rotsyncd printed no ready line within {READY_TIMEOUT} s "
                f"(exit status {self.proc.returncode}); stderr:\n"
                + self.stderr_text())
        ready = json.loads(line)
        assert ready["event"] == "ready", line
        assert ready.get("pid", self.proc.pid) == self.proc.pid, line
        self.address = ready["listen"]
        self.port = self.address.rsplit(":", 1)[1]
        self.metrics_address = ready["metrics_listen"]
        self.tls = ready.get("tls")

    def stderr_text(self):
        self.stderr.seek(0)
        return self.stderr.read().decode(errors="replace")

    def terminate(self, timeout=10):
        """SIGTERM; its exit status (killed after `timeout` s, and raises)."""
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise
        finally:
            self.proc.stdout.close()

    def stop(self):
        """terminate(), checking exit status 0; the server's log."""
        rc = self.terminate()
        log = self.stderr_text()
        self.stderr.close()
        assert rc == 0, f"rotsyncd exit status {rc}:\n{log}"
        return log
