"""The newer commands' failures and interrupts end as the older ones' do: one line on stderr
naming what failed or was refused, the documented exit status (:mod:`symbeam.cli.entry`), and
what was computed written (marked partial) or said to be lost."""

from __future__ import annotations

import json
import os
import re
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from symbeam.cli import entry
from symbeam.cli.commands import _common, optimize
from symbeam.limits import MAX_OUTPUT_TIMES

CLI = [sys.executable, "-m", "symbeam.cli"]
#: A small slew whose IPOPT iterations take about 0.5 s each: pass 0 ends after a few seconds, pass 1 takes tens.
SLOW_SLEW = ["optimize", "--angle", "1", "--time", "5", "--nodes", "5", "--modes", "2", "--baselines", "none",
             "--intervals", "400", "--kinematics", "full", "--quiet"]
SMALL_SLEW = ["optimize", "--angle", "1", "--time", "5", "--nodes", "5", "--modes", "2", "--baselines", "none",
              "--intervals", "10", "--corrections", "0"]


def interrupt(args: list[str], until, timeout: float = 60.0, env: dict | None = None) -> tuple[int, list[str], str]:
    """Run the command line with ``args``, send SIGINT once a line of its output satisfies
    ``until(stream, line)`` (``stream`` "out" or "err"), and return its exit status, its stderr
    lines and its stdout."""
    proc = subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})})
    seen = {"out": [], "err": []}
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ, "out")
    sel.register(proc.stderr, selectors.EVENT_READ, "err")
    deadline, sent = time.monotonic() + timeout, False
    try:
        while sel.get_map() and time.monotonic() < deadline:
            for key, _ in sel.select(timeout=1.0):
                line = key.fileobj.readline()
                if not line:
                    sel.unregister(key.fileobj)
                    continue
                seen[key.data].append(line.rstrip("\n"))
                if not sent and until(key.data, line):
                    proc.send_signal(signal.SIGINT)
                    sent = True
        status = proc.wait(timeout=30)
    finally:
        proc.kill()
    assert sent, f"never saw the line to interrupt at: {seen['err'][-5:]}"
    return status, seen["err"], "\n".join(seen["out"])


def symbeam_lines(lines: list[str]) -> list[str]:
    """The lines of symbeam's own messages (not the progress lines, not CasADi's)."""
    return [ln for ln in lines if re.match(r"symbeam( \w+)?: (error|failed|interrupted)", ln)]


def test_an_unreachable_scheduler_is_refused_alike_by_sweep_and_modes(tmp_path, monkeypatch, capsys):
    """One helper connects both: within its timeout, exit status 2, the option and address named."""
    pytest.importorskip("distributed")
    monkeypatch.setattr(_common, "SCHEDULER_TIMEOUT", 1)
    address = "tcp://127.0.0.1:1"
    for args in (["sweep", "torque", "--tau0", "1,2", "--json", str(tmp_path / "s.json")],
                 ["modes", "--gamma", "0:1:1"]):
        start = time.perf_counter()
        assert entry.main(args + ["--scheduler", address]) == entry.BAD_INPUT
        lines = capsys.readouterr().err.strip().splitlines()
        assert time.perf_counter() - start < 15
        assert f"--scheduler='{address}' is not allowed: the address of a running Dask scheduler" in lines[-1]
        assert "after 1 s" in lines[-1] and len(symbeam_lines(lines)) == 1, lines


def test_an_interrupted_sweep_writes_the_rows_finished(tmp_path):
    """Ctrl-C after the first batch: the JSON (marked partial) and the CSV hold the finished rows,
    the message says how many and where, exit status 130."""
    out, table = tmp_path / "s.json", tmp_path / "s.csv"
    status, err, _ = interrupt(["sweep", "torque", "--tau0", "1:40:1", "--t-end", "2", "--dt", "0.1",
                                "--json", str(out), "--csv", str(table)],
                               lambda stream, line: stream == "err" and " / 40 points" in line)
    assert status == entry.INTERRUPTED
    last = symbeam_lines(err)
    assert len(last) == 1, err
    done = int(re.search(r"interrupted at (\d+) of 40 points \(Ctrl-C\)", last[0]).group(1))
    assert 2 <= done < 40 and f"partial results written to {out}, {table}" in last[0]
    data = json.loads(out.read_text())
    assert data["partial"] is True and len(data["rows"]) == done
    assert all(r["status"] == "ok" for r in data["rows"])
    rows = table.read_text().strip().splitlines()
    assert rows[0].startswith("tau0,") and len(rows) == done + 1
    assert [float(r.split(",")[0]) for r in rows[1:]] == [r["parameters"]["tau0"] for r in data["rows"]]


@pytest.mark.parametrize("delay", [0.15, 0.3])
def test_ctrl_c_while_the_package_loads_ends_in_one_line(delay):
    """The entry point imports nothing heavy before its handling of Ctrl-C: a SIGINT in the first
    0.5 s (while the numerical libraries load) ends with one line and exit status 130."""
    launchers = [CLI]
    script = Path(sys.executable).with_name("symbeam")
    if script.exists():
        launchers.append([str(script)])
    for launcher in launchers:
        proc = subprocess.Popen(launcher + ["spinup", "--t-end", "50"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == entry.INTERRUPTED, (launcher, proc.returncode, err)
        assert "Traceback" not in err and len(symbeam_lines(err.splitlines())) == 1, err
        assert "interrupted" in err.splitlines()[-1]


def test_the_manoeuvre_time_is_refused_when_its_verification_cannot_be_held(tmp_path):
    """--time whose verification grid would pass the output-time limit, or the memory: refused
    up front (exit status 2), naming --time and the limit, nothing computed."""
    out = tmp_path / "o.json"
    run = subprocess.run(CLI + ["optimize", "--angle", "1", "--time", "1e6", "--json", str(out)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == entry.BAD_INPUT and not out.exists()
    assert len(run.stderr.strip().splitlines()) == 1
    assert "--time=1000000.0 is not allowed" in run.stderr and f"at most {MAX_OUTPUT_TIMES} output times" in run.stderr
    # within the output times, not within the memory allowed
    run = subprocess.run(CLI + SMALL_SLEW[:4] + ["1e4", *SMALL_SLEW[5:], "--json", str(out)],
                         capture_output=True, text=True, timeout=60, env={**os.environ, "SYMBEAM_MEMORY_GIB": "0.5"})
    assert run.returncode == entry.BAD_INPUT and not out.exists()
    assert "--time=10000.0 is not allowed: a size that fits in memory" in run.stderr and "0.5 GiB allowed" in run.stderr


def test_a_failed_verification_keeps_the_optimum(tmp_path, monkeypatch, capsys):
    """The verification runs out of memory after the optimum is found: the optimum is written,
    marked partial, and the one line says so (exit status 1)."""
    def compare(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(optimize, "compare", compare)
    out = tmp_path / "o.json"
    assert entry.main(SMALL_SLEW + ["--quiet", "--json", str(out)]) == entry.FAILED
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(symbeam_lines(lines)) == 1 and "failed: out of memory" in lines[-1]
    assert f"(partial results written to {out})" in lines[-1]
    data = json.loads(out.read_text())
    assert data["partial"] is True and data["status"] == "failed" and "the verifications failed" in data["error"]
    assert len(data["control"]["values"]) > 10 and data["T_f"] == 5.0


def test_ctrl_c_inside_ipopt_before_a_pass_ends_says_nothing_was_written(tmp_path):
    out = tmp_path / "o.json"
    args = [a for a in SLOW_SLEW if a != "--quiet"] + ["--verbose", "--json", str(out)]
    status, err, _ = interrupt(args, lambda stream, line: stream == "out" and re.match(r"\s+1\s+\S+e[-+]", line))
    assert status == entry.INTERRUPTED and not out.exists()
    last = symbeam_lines(err)
    assert len(last) == 1 and re.search(r"interrupted at IPOPT iteration \d+ of pass 0 \(Ctrl-C\); nothing was "
                                        "written$", last[0]), err


def test_ctrl_c_inside_ipopt_after_a_pass_writes_that_pass(tmp_path):
    out = tmp_path / "o.json"
    args = [a for a in SLOW_SLEW if a != "--quiet"] + ["--json", str(out)]
    status, err, _ = interrupt(args, lambda stream, line: stream == "err" and line.startswith("optimise: pass 0:"))
    assert status == entry.INTERRUPTED
    last = symbeam_lines(err)
    # in pass 1's IPOPT, or still in pass 0 (its record shown, the next correction being made)
    assert len(last) == 1 and re.search(r"interrupted at (IPOPT iteration \d+ of )?pass [01] \(Ctrl-C\)", last[0]), err
    assert f"(partial results written to {out})" in last[0]
    data = json.loads(out.read_text())
    assert data["partial"] is True and data["status"] == "interrupted" and len(data["passes"]) == 1


def test_an_optimisation_stopped_by_max_time_says_so_and_is_marked_partial(tmp_path):
    out = tmp_path / "o.json"
    run = subprocess.run(CLI + SMALL_SLEW + ["--max-time", "0.001", "--quiet", "--json", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == entry.FAILED
    lines = run.stderr.strip().splitlines()
    assert len(symbeam_lines(lines)) == 1 and "IPOPT stopped at Maximum_WallTime_Exceeded" in lines[-1], lines
    assert json.loads(out.read_text())["partial"] is True
