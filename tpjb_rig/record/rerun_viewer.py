"""Rerun sinks and viewer processes: .rrd file, gRPC to a native viewer or to a served web viewer (loopback only)."""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
import uuid
import warnings
from pathlib import Path
from urllib.parse import quote

import rerun as rr

from ..errors import TpjbRigError, ViewerError
from .rerun_blueprint import make_blueprint
from .rerun_log import APPLICATION_ID

def rerun_executable() -> str:
    """The rerun CLI binary shipped in the rerun-sdk wheel (rerun_cli/rerun), else `rerun` on PATH.

    The venv's bin/rerun is a Python wrapper that runs this binary as its own child and does not forward
    SIGTERM; starting the binary itself keeps the viewer a direct child we can stop.
    """
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).parent / "rerun"
        if binary.is_file():
            return str(binary)
    except ImportError:
        pass
    found = shutil.which("rerun", path=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    if found is None:
        raise ViewerError("the rerun CLI was not found (pip install rerun-sdk)")
    return found


def disable_analytics(executable: str | None = None) -> None:
    """Turn off the rerun CLI's analytics non-interactively (also silences its first-run notice)."""
    subprocess.run([executable or rerun_executable(), "analytics", "disable"], stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=30, check=False)


def wait_for_port(port: int, proc: subprocess.Popen, timeout: float) -> None:
    """Wait until 127.0.0.1:port accepts TCP connections, or the process has died, or the timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise ViewerError(f"rerun exited with code {proc.returncode} before listening on 127.0.0.1:{port}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.1)
    raise ViewerError(f"rerun did not listen on 127.0.0.1:{port} within {timeout:g} s")


def grpc_url(port: int) -> str:
    """The proxy URL an SDK or a web viewer connects to."""
    return f"rerun+http://127.0.0.1:{port}/proxy"


def web_viewer_url(grpc_port: int, web_port: int) -> str:
    """URL of the served web viewer, pointed at the gRPC server."""
    return f"http://127.0.0.1:{web_port}/?url={quote(grpc_url(grpc_port), safe='')}"


def start_web_server(grpc_port: int, web_port: int, timeout: float = 30.0) -> subprocess.Popen:
    """Start `rerun --serve-web` bound to 127.0.0.1 as a child process; returns once both ports listen."""
    exe = rerun_executable()
    disable_analytics(exe)
    proc = subprocess.Popen([exe, "--serve-web", "--bind", "127.0.0.1", "--port", str(grpc_port),
                             "--web-viewer-port", str(web_port)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
    try:
        wait_for_port(grpc_port, proc, timeout)
        wait_for_port(web_port, proc, timeout)
    except ViewerError:
        stop_process(proc)
        raise
    return proc


def has_display() -> bool:
    """True when an X11 or Wayland display is available for a native viewer."""
    return any(os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def start_native_viewer(grpc_port: int, timeout: float = 30.0) -> subprocess.Popen:
    """Start the native rerun viewer (it hosts the gRPC server on 127.0.0.1:grpc_port)."""
    if not has_display():
        raise ViewerError("no display: neither DISPLAY nor WAYLAND_DISPLAY/WAYLAND_SOCKET is set")
    exe = rerun_executable()
    disable_analytics(exe)
    proc = subprocess.Popen([exe, "--bind", "127.0.0.1", "--port", str(grpc_port)], stdin=subprocess.DEVNULL)
    try:
        wait_for_port(grpc_port, proc, timeout)
    except ViewerError:
        stop_process(proc)
        raise
    return proc


def stop_process(proc: subprocess.Popen | None, timeout: float = 5.0) -> None:
    """Terminate a child process we started, then kill it if it does not exit."""
    if proc is None or proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout)


def new_recording(recording_id: str | None = None) -> rr.RecordingStream:
    """A fresh recording stream of the rig (no global state)."""
    return rr.RecordingStream(APPLICATION_ID, recording_id=recording_id or str(uuid.uuid4()))


def open_sinks(viewer: str, *, rrd_path: str | None = None, grpc_port: int = 9876, web_port: int = 9090,
               recording_id: str | None = None):
    """A recording stream with the sinks for `viewer` (web|native|rrd|none|auto) and the rig blueprint.

    Returns (stream or None, the sink actually used, the viewer child process or None, a line for the user).
    auto = native with a display, else rrd; native without a display falls back to rrd with a warning;
    none = no stream at all (unless rrd_path is given: then it is rrd). rrd_path with web/native also saves
    the stream to that file.
    """
    if viewer == "auto":
        viewer = "native" if has_display() else "rrd"
    if viewer == "native" and not has_display():
        warnings.warn("viewer native: no display (DISPLAY/WAYLAND_DISPLAY unset); saving an .rrd instead",
                      stacklevel=2)
        viewer = "rrd"
    if viewer == "none" and rrd_path:
        viewer = "rrd"
    if viewer == "none":
        return None, "none", None, "rerun logging off"
    if viewer not in ("web", "native", "rrd"):
        raise TpjbRigError(f"viewer = {viewer!r}: must be one of web, native, rrd, none, auto")
    if viewer == "rrd" and not rrd_path:
        raise TpjbRigError("viewer rrd needs an rrd_path")
    if rrd_path:
        Path(rrd_path).parent.mkdir(parents=True, exist_ok=True)
    file_sinks = [rr.FileSink(str(rrd_path))] if rrd_path else []
    rec = new_recording(recording_id)
    if viewer == "rrd":
        rec.set_sinks(*file_sinks, default_blueprint=make_blueprint())
        return rec, "rrd", None, f"saving {rrd_path} (open it with: rerun {rrd_path})"
    if viewer == "web":
        proc = start_web_server(grpc_port, web_port)
        desc = f"rerun web viewer: {web_viewer_url(grpc_port, web_port)}"
    else:
        proc = start_native_viewer(grpc_port)
        desc = f"rerun native viewer on {grpc_url(grpc_port)}"
    rec.set_sinks(rr.GrpcSink(grpc_url(grpc_port)), *file_sinks, default_blueprint=make_blueprint())
    if rrd_path:
        desc += f"; also saving {rrd_path}"
    return rec, viewer, proc, desc
