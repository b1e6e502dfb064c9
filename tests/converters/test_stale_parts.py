"""A conversion killed with SIGKILL leaves its ``.part``; the next one removes it, and no live one's."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from rliac_data.cli import main
from rliac_data.mcap.reader import open_dataset
from tests.converters.ensta.test_read_errors import craft_bag

#: A conversion that stops after its third frame and waits to be killed: its
#: .part is open and half written, as a robot's or a user's kill -9 leaves it.
STOPPING = """
import sys, time
from pathlib import Path
from rliac_data.converters import ConvertOptions
from rliac_data.converters.run import run_conversion
from rliac_data.mcap.writer import DatasetWriter

write_frame = DatasetWriter.write_frame
written = 0

def stop_after_three(self, frame):
    global written
    write_frame(self, frame)
    written += 1
    if written == 3:
        self._stream.flush()
        print("stopped", flush=True)
        time.sleep(600)

DatasetWriter.write_frame = stop_after_three
run_conversion(Path(sys.argv[1]), Path(sys.argv[2]), options=ConvertOptions(quiet=True))
"""


def start_stopping(bag: Path, out: Path) -> subprocess.Popen[str]:
    child = subprocess.Popen(
        [sys.executable, "-c", STOPPING, str(bag), str(out)],
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).parents[2],
    )
    assert child.stdout is not None
    assert child.stdout.readline() == "stopped\n", "the conversion did not reach its third frame"
    return child


def parts(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.name.endswith(".part"))


def test_a_conversion_removes_the_part_of_a_killed_one_and_keeps_a_live_ones(
    tmp_path: Path,
) -> None:
    bag = craft_bag(tmp_path / "k.bag", frames=12)
    out = tmp_path / "k.mcap"
    killed = start_stopping(bag, out)
    killed.send_signal(signal.SIGKILL)
    assert killed.wait(timeout=30) == -signal.SIGKILL
    (stale,) = parts(tmp_path)
    assert stale.name.startswith(".k.mcap.") and f"-{killed.pid}." in stale.name
    assert stale.stat().st_size > 0 and not out.exists()

    live = start_stopping(bag, out)  # the next conversion of the same target removes it
    try:
        (live_part,) = parts(tmp_path)
        assert f"-{live.pid}." in live_part.name
        # a conversion started beside a running one leaves the running one's alone
        result = CliRunner().invoke(main, ["convert", str(bag), str(out), "-q"])
        assert result.exit_code == 0, result.output
        assert "stale" not in result.output
        assert parts(tmp_path) == [live_part]
    finally:
        live.send_signal(signal.SIGKILL)
        live.wait(timeout=30)
    size = live_part.stat().st_size

    result = CliRunner().invoke(main, ["convert", str(bag), str(out), "-q", "--force"])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.output.splitlines() if "stale" in line]
    assert lines == [
        f"warning: {out}: removed 1 stale temporary file ({size / 2**10:.0f} KiB) of "
        f"processes that no longer run: {live_part.name}"
    ]
    assert parts(tmp_path) == []
    with open_dataset(out) as ds:
        assert len(ds) == 12
