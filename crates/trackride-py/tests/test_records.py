"""Road files are read by the library's reader, the CLI's: the same limits (the
TRACKRIDE_MAX_* environment variables) and the same message for the same file."""

import os
import subprocess

import numpy as np
import pytest

import trackride as tr


def cli_error(cli, tmp_path, road, env=None):
    """The message of `trackride road --road file:ROAD`, which must refuse it (exit 2)."""
    p = subprocess.run(
        [str(cli), "road", "--road", f"file:{road}", "--length", "10", "--out", str(tmp_path / "r.csv")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, **(env or {})},
    )
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip()
    assert line.startswith("error: "), line
    return line[len("error: "):]


def py_error(road):
    with pytest.raises(ValueError) as e:
        tr.Road(f"file:{road}")
    return str(e.value)


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("nan.csv", "x,z\n0,0\n1,nan\n2,0\n", "{path}: line 3: z = `nan`: expected a finite number"),
        ("word.csv", "x,z\n0,0\n1,high\n", "{path}: line 3: z = `high`: expected a finite number"),
        ("no_z.csv", "x,height\n0,0\n1,0\n", "{path}: missing column `z` (header must contain x,z in metres)"),
        ("short.csv", "x,z\n0,0\n1\n", "{path}: CSV error: record 2 (line: 3, byte: 8): found record with 1 fields"),
    ],
)
def test_bad_road_files_give_the_clis_message(cli, tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    expected = message.format(path=path)
    got = py_error(path)
    if "CSV error" in expected:
        # The csv crate words the record's shape; what matters is that both say the same.
        assert got.startswith(f"{path}: CSV error: "), got
    else:
        assert got == expected
    assert cli_error(cli, tmp_path, path) == got


def test_too_many_rows_are_refused_as_by_the_cli(cli, tmp_path, monkeypatch):
    path = tmp_path / "long.csv"
    path.write_text("x,z\n" + "".join(f"{k},0\n" for k in range(20)))
    assert len(tr.Road(f"file:{path}").height(np.array([0.0, 19.0]))) == 2
    monkeypatch.setenv("TRACKRIDE_MAX_ROWS", "10")
    got = py_error(path)
    assert got == f"{path}: 20 rows, more than the limit of 10 (set TRACKRIDE_MAX_ROWS to raise it)"
    assert cli_error(cli, tmp_path, path) == got


def test_size_and_line_limits_and_bad_settings(cli, tmp_path, monkeypatch):
    path = tmp_path / "big.csv"
    path.write_text("x,z\n" + "0,0\n" * 300_000)
    monkeypatch.setenv("TRACKRIDE_MAX_INPUT_MB", "1")
    got = py_error(path)
    assert got == f"file:{path}: the road file is larger than the limit of 1 MiB (set TRACKRIDE_MAX_INPUT_MB to raise it)"
    # The CLI names its flag before the same words.
    assert cli_error(cli, tmp_path, path) == f"--road {got}"

    monkeypatch.setenv("TRACKRIDE_MAX_INPUT_MB", "lots")
    got = py_error(path)
    assert got == "TRACKRIDE_MAX_INPUT_MB=lots: expected a whole number > 0 (default 1024)"
    assert cli_error(cli, tmp_path, path) == got
    monkeypatch.delenv("TRACKRIDE_MAX_INPUT_MB")

    wide = tmp_path / "wide.csv"
    wide.write_text("x,z\n0," + "1" * 5000 + "\n")
    monkeypatch.setenv("TRACKRIDE_MAX_LINE_KB", "1")
    got = py_error(wide)
    assert got == f"{wide}: line 2 is longer than the limit of 1 KiB (set TRACKRIDE_MAX_LINE_KB to raise it)"
    assert cli_error(cli, tmp_path, wide) == got


def test_only_regular_files_are_read(tmp_path):
    assert py_error(tmp_path) == f"file:{tmp_path}: is a folder: the road file must be a regular file"
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    assert "must be a regular file" in py_error(fifo)


def test_a_good_file_reads_as_its_points(tmp_path):
    path = tmp_path / "road.csv"
    path.write_text(" x , z ,note\n0,0,a\n1, 0.5 ,b\n2,0,c\n")
    road = tr.Road(f"file:{path}")
    assert road == tr.Road.from_points(np.array([0.0, 1.0, 2.0]), np.array([0.0, 0.5, 0.0]), name=str(path))
    assert list(road.height(np.array([0.5, 1.0]))) == [0.25, 0.5]
