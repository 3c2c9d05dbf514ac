"""``gtsctl warmup``: every compiled root compiled (or loaded) once, for a lab server."""

from __future__ import annotations

import json

import pytest

from gtsctl.cli import main
from gtsctl.simulation import kernel_cache, warmup

pytest.importorskip("numba")


def test_warmup_leaves_every_root_in_the_disk_cache(capsys):
    assert main(["warmup", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [t["what"] for t in d["targets"]] == list(warmup.TARGETS)
    assert all(t["seconds"] > 0.0 for t in d["targets"])
    assert d["cache"] == str(kernel_cache.cache_root())
    # a second warm-up finds every root in numba's disk cache: nothing is compiled again
    assert main(["warmup", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert [t["compiled"] for t in again["targets"]] == [False] * len(warmup.TARGETS)


def test_warmup_text_names_each_root_and_the_folder(capsys):
    assert main(["warmup"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(warmup.TARGETS) + 1 and out[-1].startswith("cache folder: ")
    assert all(" in " in line and line.endswith(" s") for line in out[:-1])


def test_unknown_target_is_refused():
    from gtsctl.errors import GtsctlInputError

    with pytest.raises(GtsctlInputError, match="'gpu'"):
        warmup.warmup(["gpu"])


def test_warmup_takes_no_arguments(capsys):
    assert main(["warmup", "extra"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "extra" in err[0]
