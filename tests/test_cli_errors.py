"""Bad input to the CLI: one line naming the file and what is wrong, exit code 2, nothing half-written."""
import os
import shutil
import sys
from pathlib import Path

import pytest

from .ros_support import next_domain_id, run_cli

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A good rig-like MCAP and broken files of every kind."""
    from tests.test_rub import synthetic_run, write_mcap
    d = tmp_path_factory.mktemp("inputs")
    t, t_m, rev, cols, t_on = synthetic_run()
    write_mcap(d / "good.mcap", t, cols, t_m, rev, t_on)
    data = (d / "good.mcap").read_bytes()
    (d / "truncated.mcap").write_bytes(data[: len(data) // 2])
    (d / "zero.mcap").write_bytes(b"")
    (d / "magic.mcap").write_bytes(b"\x89MCAP0\r\n")
    (d / "random.mcap").write_bytes(os.urandom(20000))
    (d / "binary.yaml").write_bytes(bytes(range(256)) * 8)
    (d / "empty.yaml").write_text("")
    (d / "confdir").mkdir()
    return d


def fails_cleanly(r, *names):
    """Exit 2, a single stderr line without a traceback, naming each of `names`."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for n in names:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]


@pytest.mark.parametrize("name", ["zero", "magic", "random", "truncated"])
def test_view_of_a_broken_mcap_is_one_line_and_leaves_no_rrd(files, name, tmp_path):
    out = tmp_path / f"{name}.rrd"
    line = fails_cleanly(run_cli(["view", str(files / f"{name}.mcap"), "--out", str(out)], next_domain_id()),
                         files / f"{name}.mcap")
    assert not out.exists()
    assert {"zero": "empty", "magic": "only the MCAP magic", "random": "not an MCAP",
            "truncated": "truncated"}[name] in line


def test_view_into_an_impossible_out_path_names_it(files):
    fails_cleanly(run_cli(["view", str(files / "good.mcap"), "--out", "/dev/null/x.rrd"], next_domain_id()),
                  "/dev/null/x.rrd")


@pytest.mark.parametrize("name", ["zero", "magic", "random", "truncated"])
def test_score_of_a_broken_mcap_is_one_line(files, name):
    fails_cleanly(run_cli(["score", str(files / f"{name}.mcap")], next_domain_id()), files / f"{name}.mcap")


@pytest.mark.parametrize("config, says", [("confdir", "is a directory"), ("binary.yaml", "not a UTF-8"),
                                          ("empty.yaml", "rotor section"),
                                          (str(ROOT / "config" / "someya_4pad_lbp.yaml"), "rotor section")])
def test_run_with_an_unusable_config_stops_before_any_node(files, config, says, tmp_path):
    path = files / config if not config.startswith("/") else Path(config)
    r = run_cli(["run", "--model", "linear", "--duration", "0.1", "--config", str(path),
                 "--record", str(tmp_path / "run" / "rig.mcap")], next_domain_id())
    line = fails_cleanly(r)
    assert says in line
    assert not (tmp_path / "run").exists()          # no node started: no run directory, no logs


def test_run_into_an_unwritable_record_path_names_it(tmp_path):
    target = "/dev/null/sub/rig.mcap"
    fails_cleanly(run_cli(["run", "--model", "linear", "--duration", "0.1", "--record", target], next_domain_id()),
                  target)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only directory anyway")
def test_run_into_a_read_only_directory_names_it(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        fails_cleanly(run_cli(["run", "--model", "linear", "--duration", "0.1", "--record", str(ro / "rig.mcap")],
                              next_domain_id()), ro)
    finally:
        ro.chmod(0o700)


@pytest.mark.parametrize("model, key", [("linear", "thd.enabled=false"), ("linear", "bearing.preload=0.3"),
                                        ("tpjb", "simulation.transient_revolutions=5")])
def test_an_override_the_run_would_ignore_is_rejected_with_the_reason(model, key, tmp_path):
    r = run_cli(["run", "--model", model, "--duration", "0.1", "--set", key, "--record",
                 str(tmp_path / "r" / "rig.mcap")], next_domain_id())
    line = fails_cleanly(r, key.split("=")[0])
    assert "not used" in line and not (tmp_path / "r").exists()
