"""The project documents itself: no tracked file points outside the project, and every path or
relative link that README.md and docs/*.md name exists in the tree."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
# Spelled in pieces so that this file does not name them itself.
FORBIDDEN = ("../" + "shared", "/work/" + "shared", "CONTRACT" + ".md", "FORMULAS" + ".md")
DOCS = ["README.md"] + sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md"))
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
# a path-like word: letters, digits, . _ - * separated by slashes, at least one slash
PATHISH = re.compile(r"(?<![\w./*<>-])((?:\.{1,2}/)?[\w.*-]+(?:/[\w.*-]+)+/?)")


def tracked_files() -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True)
        return [f for f in out.stdout.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):  # an unpacked tarball: walk the tree instead
        skip = {".git", ".venv", "__pycache__", "logs"}
        return [str(p.relative_to(REPO)) for p in REPO.rglob("*")
                if p.is_file() and not skip & set(p.relative_to(REPO).parts) and ".egg-info" not in str(p)]


def top_level_names() -> set[str]:
    return {f.split("/", 1)[0] for f in tracked_files()}


def test_no_tracked_file_points_outside_the_project():
    hits = []
    for name in tracked_files():
        path = REPO / name
        if not path.is_file():  # deleted in the work tree, not yet in the index
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # binary (the test recording)
        for word in FORBIDDEN:
            for n, line in enumerate(text.splitlines(), 1):
                if word in line:
                    hits.append(f"{name}:{n}: {word}")
    assert not hits, "\n".join(hits)


def named_paths(doc: str) -> list[tuple[str, Path]]:
    """(as written, resolved) for every relative link and every in-tree path a document names.

    Links resolve from the document's folder, as a Markdown viewer does; other path-like words
    resolve from the repository root and count only when their first part is a top-level entry
    of the project (so ROS type names such as nav_msgs/msg/Path are not taken for paths).
    Placeholders (<run>, NAME) and outputs under logs/ are not expected to exist."""
    text = (REPO / doc).read_text(encoding="utf-8")
    base = (REPO / doc).parent
    out = []
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        out.append((target, (base / target.split("#", 1)[0]).resolve()))
    tops = top_level_names()
    for word in PATHISH.findall(LINK.sub(" ", text)):
        word = word.rstrip(".")
        first = word.split("/", 1)[0]
        if first in ("..", "."):
            out.append((word, (REPO / word).resolve()))
        elif first in tops and first != "logs":
            out.append((word, REPO / word))
    return out


def _exists(path: Path) -> bool:
    if any(c in str(path) for c in "*?"):
        return any(path.parent.glob(path.name))
    return path.exists()


@pytest.mark.parametrize("doc", DOCS)
def test_every_path_a_document_names_exists(doc):
    missing = [written for written, path in named_paths(doc)
               if not _exists(path) or not path.is_relative_to(REPO)]
    assert not missing, f"{doc} names paths that are not in the project: {missing}"


def test_the_path_finder_sees_links_and_paths_but_not_ros_types():
    found = {written for written, _ in named_paths("docs/interfaces.md")}
    assert "services/topics.py" in found and "sim2d/scenarios/*.toml" in found
    assert "nav_msgs/msg/Odometry" not in found
    assert "docs/interfaces.md" in {written for written, _ in named_paths("README.md")}
