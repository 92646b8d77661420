"""Process environment of the rig's ROS 2 nodes (no rclpy import): loopback discovery, domain id, ament prefix."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ..errors import InterfaceMissing

REPO_ROOT = Path(__file__).resolve().parents[2]
INTERFACE_PACKAGES = ("tpjb_rig_msgs", "rosgraph_msgs", "diagnostic_msgs")
# Fast DDS profile confining every node's sockets to the loopback interface (network exposure, docs/RELIABILITY.md)
DDS_PROFILE = REPO_ROOT / "config" / "dds" / "fastdds_loopback.xml"
VIEWER_PREFIX = "TPJB_RERUN_VIEWER "   # the line the rerun bridge prints to say where the live view is
BUILD_HINT = "build it with `make setup` (runs tools/build_msgs.py into the venv)"


def ament_prefix() -> str:
    """The venv prefix, where the wheels and the built tpjb_rig_msgs are installed."""
    return sys.prefix


def default_domain_id() -> int:
    """A per-process domain id in 5..94 (keeps parallel test workers apart; ids <= 101 stay out of ephemeral ports)."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    base = int(worker[2:]) * 7 if worker.startswith("gw") and worker[2:].isdigit() else 0
    return (os.getpid() + base) % 90 + 5


def ros_env(domain_id: int, base: dict | None = None) -> dict[str, str]:
    """Environment for one node process: LOCALHOST discovery, the domain id, the ament prefix, the repo on sys.path."""
    if not 0 <= int(domain_id) <= 101:
        raise ValueError(f"domain_id = {domain_id}: must be in 0..101")
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if DDS_PROFILE.is_file() and env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") == "rmw_fastrtps_cpp":
        # Jazzy's rmw_fastrtps answers LOCALHOST with a UDP transport of its own, without an interface allowlist:
        # its send sockets bind 0.0.0.0 and the host's external address. The profile confines discovery (unicast
        # to 127.0.0.1, no multicast) and data (UDP on lo, shared memory) more strictly; rmw leaves a profile's
        # transports alone only outside LOCALHOST, hence SUBNET, which the allowlist narrows to the loopback.
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(DDS_PROFILE)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated; if set it overrides the discovery range
    env["ROS_DOMAIN_ID"] = str(int(domain_id))
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join([ament_prefix()] + [p for p in prefixes if p != ament_prefix()])
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT)] + [p for p in paths if p != str(REPO_ROOT)])
    env.setdefault("NUMBA_CACHE_DIR", str(REPO_ROOT / ".numba_cache"))
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_COLORIZED_OUTPUT"] = "0"
    return env


def ensure_ament_prefix() -> None:
    """Put the venv on AMENT_PREFIX_PATH of this process (the wheel bootstrapper does not)."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if ament_prefix() not in prefixes:
        os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join([ament_prefix()] + prefixes)


def check_interfaces(packages=INTERFACE_PACKAGES, env: dict | None = None) -> None:
    """Import each interface package in a fresh interpreter with the node environment; InterfaceMissing if one fails."""
    code = "import importlib, sys\nfor p in sys.argv[1:]:\n    importlib.import_module(p + '.msg')\n"
    out = subprocess.run([sys.executable, "-c", code, *packages], capture_output=True, text=True,
                         env=env if env is not None else ros_env(default_domain_id()), timeout=120)
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise InterfaceMissing(f"ROS 2 interface package missing: {last}; {BUILD_HINT}")
