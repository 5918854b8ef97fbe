"""`sectorpilot keys` and the signing options of `sectorpilot sitl` and `python -m autopilot`:
key files of mode 0600, one-line errors with exit status 2, never a key in the output
except where asked for (`keys show`)."""

from __future__ import annotations

import hashlib
import os
import stat
import subprocess
import sys

import pytest

from .ground import SECTORPILOT, assert_one_line_error, sectorpilot


def test_create_writes_a_random_key_readable_by_its_owner_only(tmp_path):
    path = tmp_path / "vehicle.key"
    p = sectorpilot("keys", "create", path)
    assert p.returncode == 0, p.stderr
    text = path.read_text().strip()
    assert len(bytes.fromhex(text)) == 32
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert text not in p.stdout and "fingerprint" in p.stdout
    other = tmp_path / "other.key"
    assert sectorpilot("keys", "create", other).returncode == 0
    assert other.read_text() != path.read_text()

    assert_one_line_error(sectorpilot("keys", "create", path), contains="exists")
    assert path.read_text().strip() == text
    assert sectorpilot("keys", "create", path, "--force").returncode == 0
    assert path.read_text().strip() != text


def test_a_passphrase_key_is_its_sha256_as_mavproxy_uses(tmp_path):
    path = tmp_path / "pass.key"
    p = subprocess.run([SECTORPILOT, "keys", "create", str(path), "--passphrase"], input="sitl-demo\n",
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert path.read_text().strip() == hashlib.sha256(b"sitl-demo").hexdigest()


def test_show_prints_the_key_info_only_its_fingerprint(tmp_path):
    path = tmp_path / "vehicle.key"
    sectorpilot("keys", "create", path)
    key = path.read_text().strip()
    assert sectorpilot("keys", "show", path).stdout.strip() == key
    info = sectorpilot("keys", "info", path)
    assert info.returncode == 0 and key not in info.stdout
    assert hashlib.sha256(bytes.fromhex(key)).hexdigest()[:16] in info.stdout


@pytest.mark.parametrize("problem", ["missing", "world-readable", "not hex"])
def test_bad_key_files_are_one_line_errors(tmp_path, problem):
    path = tmp_path / "vehicle.key"
    if problem != "missing":
        path.write_text("zz" * 32 if problem == "not hex" else "ab" * 32)
        os.chmod(path, 0o644 if problem == "world-readable" else 0o600)
    assert_one_line_error(sectorpilot("keys", "show", path), status=2)


def test_sitl_refuses_a_signing_policy_without_a_usable_key(tmp_path):
    assert_one_line_error(sectorpilot("sitl", "--gcs-signing", "require"), contains="--signing-key")
    bad = tmp_path / "bad.key"
    bad.write_text("ab" * 32)
    os.chmod(bad, 0o644)
    assert_one_line_error(sectorpilot("sitl", "--signing-key", bad), contains="chmod 600")
    p = sectorpilot("sitl", "--bind", "everywhere")
    assert p.returncode == 2 and "IPv4 address" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.parametrize("args, says", [
    (["--gcs-signing", "require"], "--signing-key"),
    (["--link", "192.0.2.7:14550"], "--bind 0.0.0.0"),
    (["--signing-key", "/nonexistent-dir/k", "--gcs-signing", "maybe"], "invalid choice"),
])
def test_the_autopilot_refuses_bad_security_options_in_one_line(args, says):
    p = subprocess.run([sys.executable, "-m", "autopilot", "--hil", "127.0.0.1:9", *args],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and says in p.stderr and "Traceback" not in p.stderr, p.stderr
