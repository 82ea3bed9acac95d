"""``livesketch bench sds`` runs end to end (render, encode, UNet, backward) and prints one JSON line."""

from __future__ import annotations

import json

from livesketch.cli import main


def test_bench_sds_tiny_prints_one_json_line(capsys):
    args = ["bench", "sds", "--arch", "tiny", "--device", "cpu", "--frames", "2", "--size", "64", "--repeat", "1"]
    assert main(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["arch"] == "tiny" and result["frames"] == 2 and result["resolution"] == [64, 64]
    assert result["ms_per_step"] > 0 and result["cpu_ms_per_step"] > 0 and result["peak_rss_mb"] > 0
    assert len(result["ms_all"]) == 1
