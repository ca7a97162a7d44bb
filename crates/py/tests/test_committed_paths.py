"""No committed text file names a folder of the machine that wrote it: the records the project
ships (``models/*/model.json``, ``docs/results*``, ``eval.json``) and every source and document
hold paths relative to the repository, never an absolute home, work or temporary path. The
truth is the repository's own file list (``git ls-files``, or a walk of the tree without the
ignored build folders where git is absent)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from typing import List

from conftest import REPO

#: An absolute path into a home, work or temporary folder: not preceded by a name character,
#: a dot or a tilde (so ``../data`` and ``~/.cargo`` are not matches, an absolute work folder is).
MACHINE_PATH = re.compile(r"(?<![\w.~$-])/(?:home|Users|root|work|tmp|var/folders|private/var)/")
SKIPPED_DIRS = {".git", "target", ".venv", "demo", "__pycache__", "node_modules"}


def committed_files() -> List[Path]:
    if shutil.which("git") and (REPO / ".git").exists():
        out = subprocess.run(
            ["git", "ls-files", "-z"], cwd=REPO, check=True, capture_output=True
        ).stdout
        return [REPO / p for p in out.decode().split("\0") if p]
    return [
        p
        for p in REPO.rglob("*")
        if p.is_file() and not SKIPPED_DIRS.intersection(p.relative_to(REPO).parts)
    ]


def test_no_committed_text_file_holds_a_machine_path() -> None:
    files = committed_files()
    assert len(files) > 100, "the repository's files were not found"
    found = []
    for path in files:
        if not path.is_file():  # listed by git but deleted in this working tree
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue  # binary (weights, images)
        text = data.decode("utf-8", errors="replace")
        for n, line in enumerate(text.splitlines(), 1):
            if MACHINE_PATH.search(line):
                found.append(f"{path.relative_to(REPO)}:{n}: {line.strip()[:120]}")
    assert not found, "absolute machine paths in committed files:\n" + "\n".join(found)


def test_the_pattern_finds_what_it_should() -> None:
    # A hand-made check of the pattern itself, so that the test above cannot pass vacuously.
    # (spelt in pieces, so that this file does not hold what it looks for)
    root = "/"
    for bad in [
        f'"out": "{root}work/runs/x"',
        f"cd {root}tmp/abc",
        f"at {root}home/me/x",
        f"'{root}Users/me/x'",
    ]:
        assert MACHINE_PATH.search(bad), bad
    for fine in ['"out": "../runs/x"', "~/.cargo/bin", "$HOME/x", "crates/work/tmp/x", "a/tmp/b"]:
        assert not MACHINE_PATH.search(fine), fine
