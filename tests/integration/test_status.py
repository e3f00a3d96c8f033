"""status.json: a run killed outright (no chance to write its end) reads back as "died"."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import pytest

from pedstate.errors import InputError
from pedstate.reporting.jobs import read_job
from pedstate.training.lifecycle import check_not_running, read_status, running_fields, write_status


def gone_pid() -> int:
    """The pid of a process that has ended."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_running_is_running_while_its_process_lives_and_died_once_gone(tmp_path):
    write_status(tmp_path, status="running", **running_fields())
    assert read_status(tmp_path)["status"] == "running"
    pid = gone_pid()
    write_status(tmp_path, status="running", pid=pid, pid_start=None, host=socket.gethostname())
    status = read_status(tmp_path)
    assert status["status"] == "died" and f"process {pid}" in status["error"]
    # the pid reused by another process: its start time differs, so still "died"
    write_status(tmp_path, status="running", pid=os.getpid(), pid_start="1", host=socket.gethostname())
    assert read_status(tmp_path)["status"] == "died"


def test_another_hosts_run_or_an_old_record_cannot_be_judged(tmp_path):
    write_status(tmp_path, status="running", pid=gone_pid(), pid_start=None, host="elsewhere.example")
    assert read_status(tmp_path)["status"] == "running"
    write_status(tmp_path, status="running")
    assert read_status(tmp_path)["status"] == "running"


def test_resume_refuses_a_directory_whose_run_still_trains(tmp_path, caplog):
    write_status(tmp_path, status="running", **running_fields())
    with pytest.raises(InputError, match=f"process {os.getpid()} is still training"):
        check_not_running(tmp_path)
    write_status(tmp_path, status="running", pid=gone_pid(), pid_start=None, host=socket.gethostname())
    check_not_running(tmp_path)  # died: resuming is what it is for
    assert "ended without recording its end" in caplog.text


def test_the_report_names_a_died_job(tmp_path):
    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "overrides.yaml").write_text("- seed=0\n")
    write_status(tmp_path, status="running", pid=gone_pid(), pid_start=None, host=socket.gethostname())
    job = read_job(tmp_path)
    assert job.status == "died" and not job.finished and "ended without recording" in job.error
    (tmp_path / "status.json").write_text(json.dumps({"status": "running"}))  # written before pids were
    assert read_job(tmp_path).status == "killed or unfinished"
