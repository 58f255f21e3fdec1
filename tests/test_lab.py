"""``make lab``: a Jupyter server of this environment opens a percent script as a notebook
(jupytext's contents manager) and runs its cell in the .venv kernel; nothing stays open."""

import json
import os
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
from pathlib import Path

import pytest

from thesislib.lab import lab_command, lab_environment, pick_port, port_free


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(1)
        return s.connect_ex(("127.0.0.1", port)) == 0


def _api(port, token, path, method="GET", body=None):
    req = urllib.request.Request(
        f"http://127.0.0.1:{port}{path}",
        method=method,
        data=None if body is None else json.dumps(body).encode(),
        headers={"Authorization": f"token {token}", "Content-Type": "application/json"},
    )
    with urllib.request.urlopen(req, timeout=30) as r:
        text = r.read().decode()
    return json.loads(text) if text else None


def _execute(ws, code: str, timeout: float = 120) -> str:
    """Run ``code`` on the kernel behind websocket ``ws``; its stdout once it is done."""
    msg_id = uuid.uuid4().hex
    ws.send(json.dumps({
        "header": {"msg_id": msg_id, "username": "test", "session": uuid.uuid4().hex,
                   "msg_type": "execute_request", "version": "5.3"},
        "parent_header": {}, "metadata": {}, "channel": "shell", "buffers": [],
        "content": {"code": code, "silent": False, "store_history": False,
                    "user_expressions": {}, "allow_stdin": False},
    }))  # fmt: skip
    out, replied, idle = [], None, False
    end = time.monotonic() + timeout
    while (replied is None or not idle) and time.monotonic() < end:
        msg = json.loads(ws.recv())
        if msg.get("parent_header", {}).get("msg_id") != msg_id:
            continue
        kind = msg["msg_type"]
        if kind == "stream" and msg["content"]["name"] == "stdout":
            out.append(msg["content"]["text"])
        elif kind == "error":
            raise AssertionError("\n".join(msg["content"]["traceback"]))
        elif kind == "execute_reply":
            replied = msg["content"]["status"]
        elif kind == "status" and msg["content"]["execution_state"] == "idle":
            idle = True
    assert replied == "ok", f"no reply to the cell within {timeout} s"
    return "".join(out)


def test_pick_port_says_which_is_busy():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        assert not port_free(busy)
        assert pick_port(busy) != busy and port_free(pick_port(busy))
    with pytest.raises(ValueError, match="port must be an integer in 1-65535, got 0"):
        pick_port(0)


def test_lab_main_reports_a_busy_port(monkeypatch, capsys):
    from thesislib import lab

    calls = []
    monkeypatch.setattr(lab.subprocess, "call", lambda cmd, env: calls.append(cmd) or 0)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        assert lab.main(["--port", str(busy), "--no-browser"]) == 0
    out = capsys.readouterr().out
    assert f"port {busy} is busy" in out
    assert f"--ServerApp.port={busy}" not in calls[0] and "--no-browser" in calls[0]


@pytest.mark.slow
def test_jupyter_server_opens_a_percent_script_as_a_notebook_and_runs_it(tmp_path):
    import websocket

    port, token = _free_port(), secrets.token_hex(16)
    env = {**lab_environment(), "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
           "JUPYTER_CONFIG_DIR": str(tmp_path / "config"), "SCALE": "quick"}  # fmt: skip
    log = open(tmp_path / "server.log", "wb")  # noqa: SIM115
    cmd = lab_command(port, browser=False, extra=[f"--IdentityProvider.token={token}"])
    server = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    kernel_ports, pid = [], None
    try:
        for _ in range(240):
            try:
                _api(port, token, "/api/status")
                break
            except OSError:
                assert server.poll() is None, (tmp_path / "server.log").read_text()
                time.sleep(0.5)
        model = _api(port, token, "/api/contents/notebooks/01_terrains.py?type=notebook")
        assert model["type"] == "notebook"
        nb = model["content"]
        assert nb["metadata"]["kernelspec"]["name"] == "python3"
        code = next(c for c in nb["cells"] if c["cell_type"] == "code")["source"]
        assert "from thesislib import terrains" in code
        kernel = _api(port, token, "/api/kernels", "POST", {"name": "python3"})
        ws = websocket.create_connection(
            f"ws://127.0.0.1:{port}/api/kernels/{kernel['id']}/channels",
            header=[f"Authorization: token {token}"],
            timeout=120,
        )
        try:
            assert "scale: quick" in _execute(ws, code)  # the notebook's first cell
            prefix, pid = _execute(ws, "import os, sys; print(sys.prefix, os.getpid())").split()
        finally:
            ws.close()
        assert Path(prefix).resolve() == Path(sys.prefix).resolve()  # the .venv kernel
        pid = int(pid)
        for f in (tmp_path / "runtime").glob("kernel-*.json"):
            info = json.loads(f.read_text())
            kernel_ports += [info[k] for k in info if k.endswith("_port")]
        assert kernel_ports, "no kernel connection file"
        _api(port, token, "/api/shutdown", "POST")
        server.wait(timeout=60)
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
        log.close()
    assert not _listening(port), f"the server's port {port} is still open"
    for _ in range(50):
        if pid is None or not _pid_alive(pid):
            break
        time.sleep(0.2)
    assert pid is not None and not _pid_alive(pid), f"kernel {pid} still runs"
    still = [p for p in kernel_ports if _listening(p)]
    assert not still, f"kernel ports still open: {still}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_a_notebook_opens_with_what_the_kernel_reports_so_it_is_not_marked_modified(tmp_path):
    # JupyterLab marks a notebook changed when the kernel it starts reports another
    # language_info or kernel display name than the notebook holds
    import shutil

    from thesislib.lab import KERNEL_DISPLAY_NAME, kernel_language_info
    from thesislib.lab_contents import LabContentsManager

    shutil.copy("notebooks/01_terrains.py", tmp_path / "a.py")
    model = LabContentsManager(root_dir=str(tmp_path)).get("a.py")
    meta = model["content"]["metadata"]
    assert meta["language_info"] == kernel_language_info()
    assert meta["kernelspec"]["display_name"] == KERNEL_DISPLAY_NAME
    env = lab_environment()  # names this environment's kernel as the notebooks do
    spec = Path(sys.prefix) / "share" / "jupyter" / "kernels" / "python3" / "kernel.json"
    assert json.loads(spec.read_text())["display_name"] == KERNEL_DISPLAY_NAME
    assert env["JUPYTER_PATH"].split(os.pathsep)[0].startswith(sys.prefix)
    # nothing of it is written back into the script when it is saved
    LabContentsManager(root_dir=str(tmp_path)).save(model, "a.py")
    assert "language_info" not in (tmp_path / "a.py").read_text()
    for path in sorted(Path("notebooks").glob("*.py")):  # every notebook names the kernel so
        assert f"display_name: {KERNEL_DISPLAY_NAME}\n" in path.read_text(), path
