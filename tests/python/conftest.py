"""Fixtures of the Python client's tests: the real fuzzygeo-server on 127.0.0.1 port 0.

ctest runs these with PYTHONPATH=build/python and FUZZYGEO_SERVER_BINARY set
(tests/CMakeLists.txt); the server's exit status after SIGTERM must be 0.
"""

import os
import signal
import subprocess
import tempfile
import time

import pytest


class Server:
    def __init__(self, *args):
        binary = os.environ["FUZZYGEO_SERVER_BINARY"]
        self.dir = tempfile.mkdtemp(prefix="fuzzygeo-pytest-")
        self.out_path = os.path.join(self.dir, "stdout")
        self.log_path = os.path.join(self.dir, "stderr")
        with open(self.out_path, "wb") as out, open(self.log_path, "wb") as err:
            self.process = subprocess.Popen(
                [binary, "--store", "memory", "--listen", "127.0.0.1:0", *args],
                stdout=out, stderr=err)
        self.address = None
        deadline = time.monotonic() + 30
        while self.address is None and time.monotonic() < deadline:
            if self.process.poll() is not None:
                break
            with open(self.out_path) as f:
                text = f.read()
            at = text.find("listening on ")
            if at >= 0 and "\n" in text[at:]:
                self.address = text[at + 13:text.index("\n", at)].strip()
            else:
                time.sleep(0.025)
        if self.address is None:
            self.process.kill()
            raise RuntimeError(f"the server did not start; log: {self.log()}")

    def log(self) -> str:
        with open(self.log_path, errors="replace") as f:
            return f.read()

    def stop(self) -> int:
        self.process.send_signal(signal.SIGTERM)
        try:
            return self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            return self.process.wait()


@pytest.fixture(scope="session")
def server():
    s = Server()
    yield s
    code = s.stop()
    assert code == 0, f"fuzzygeo-server exited with {code}; log tail:\n{s.log()[-4000:]}"


@pytest.fixture()
def client(server):
    import fuzzygeo
    with fuzzygeo.Client(server.address, timeout=120) as c:
        yield c
