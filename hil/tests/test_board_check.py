"""`rfv board check` against the simulated board on a pty (as on a USB port), healthy and with
each fault of rfv.sil.injections put on the board: each one fails its own check, exit 1."""

import subprocess
import sys

import pytest

RFV = [sys.executable, "-c", "import sys; from rfv.cli import main; sys.exit(main(sys.argv[1:]))"]


def _check(*inject, seconds="2.2"):
    args = [*RFV, "sil", "--lockstep", "--duration", seconds, "--seed", "2"]
    for name in inject:
        args += ["--inject", name]
    sil = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = sil.stdout.readline().strip()
        assert path.startswith("/dev/pts/"), (path, sil.stderr.read())
        # listen until the simulated board ends its run and closes the port (a real board is
        # listened to for the default 2.5 s; a loaded machine may run the simulation slower)
        chk = subprocess.run([*RFV, "board", "check", "--port", path, "--listen", "30"], capture_output=True,
                             text=True, timeout=120)
    finally:
        try:
            sil.wait(timeout=30)
        except subprocess.TimeoutExpired:
            sil.kill()
            sil.wait()
    lines = {ln.split()[1] + (" " + ln.split()[2] if ln.split()[1] in ("reset", "INS", "radio", "board", "encoder") else ""):
             ln for ln in chk.stdout.splitlines() if ln.startswith("[")}
    return chk, lines


def test_healthy_board_passes_every_check():
    chk, lines = _check()
    assert chk.returncode == 0, chk.stdout + chk.stderr
    assert "[FAIL]" not in chk.stdout
    assert "found at 115200 baud, runs at 921600, serial port 1, model VN-100T-CR" in lines["VN-100"]
    assert "counts, edge timing alive" in lines["encoder 1"] and "counts, edge timing alive" in lines["encoder 2"]
    assert "pin, power_on, no fault record" in lines["reset cause"]
    assert chk.stdout.strip().endswith("checks passed") and " 0 of" not in chk.stdout


# Faults that fail different checks, so one simulated board carries several at once.
GROUPS = {
    ("vn-silent", "bus-fault", "hse-fail", "wheel1-stuck"): [
        ("VN-100", "not found"), ("reset cause", "BUS_FAULT in the previous run"), ("clock", "HSI_PLL"),
        ("encoder 1", "did not move")],
    ("vn-rate", "watchdog", "no-edges"): [
        ("VN-100", "RATE_EXCEEDS_BAUD"), ("reset cause", "watchdog"), ("encoder 1", "no edge times arrive"),
        ("encoder 2", "no edge times arrive")],
}


@pytest.mark.parametrize("inject", list(GROUPS), ids=["+".join(g) for g in GROUPS])
def test_each_injected_fault_fails_its_check_with_a_fix(inject):
    chk, lines = _check(*inject)
    assert chk.returncode == 1, chk.stdout + chk.stderr
    out = chk.stdout.splitlines()
    for failing, words in GROUPS[inject]:
        line = lines[failing]
        assert line.startswith("[FAIL]") and words in line, chk.stdout
        assert out[out.index(line) + 1].strip().startswith("fix: ")  # what to do, on the next line
    failed = {name for name, ln in lines.items() if ln.startswith("[FAIL]")}
    expect = {name for name, _ in GROUPS[inject]}
    if "vn-silent" in inject or "vn-rate" in inject:
        expect.add("INS fresh")  # follows from the VN-100 failure
    assert failed == expect, chk.stdout


def test_no_board_on_the_port_is_one_line_and_exit_2(tmp_path):
    chk = subprocess.run([*RFV, "board", "check", "--port", str(tmp_path / "ttyNONE")], capture_output=True,
                         text=True, timeout=30)
    assert chk.returncode == 2 and chk.stderr.count("\n") == 1 and "does not exist" in chk.stderr
