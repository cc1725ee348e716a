"""The BARN worlds shipped with wolfnav: 250 scenario files in one archive (bench/data/barn-worlds.tar.xz).

    files = extract("logs/bench/nav-.../worlds")     # barn-001.toml ... as files `wolfnav run` can take
    pack(src_folder, "services/bench/data/barn-worlds.tar.xz")   # how the archive was made

Where they come from, the licence and the choices made: bench/data/README.md and bench/data/LICENSE-BARN.
Each file carries `[meta] shortest_path_m` (wolfnav.bench.pathcheck), added by `pack`, for BARN's t_opt.
"""
from __future__ import annotations

import io
import tarfile
import tomllib
from pathlib import Path

ARCHIVE = Path(__file__).resolve().parent / "data" / "barn-worlds.tar.xz"


def extract(folder: str | Path) -> list[Path]:
    """Write every world into `folder`; their paths in BARN's order."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with tarfile.open(ARCHIVE, "r:xz") as tar:
        members = sorted((mb for mb in tar.getmembers() if mb.isfile() and mb.name.endswith(".toml")),
                         key=lambda mb: mb.name)
        out = []
        for mb in members:
            path = folder / Path(mb.name).name  # flat: no path from the archive is trusted
            path.write_bytes(tar.extractfile(mb).read())
            out.append(path)
    return out


def with_shortest(text: str, source: str) -> str:
    """The scenario text with `[meta] shortest_path_m` put before its first obstacle."""
    from wolfnav.bench.pathcheck import shortest_length
    from wolfnav.world.scenario import parse_scenario

    scenario = parse_scenario(tomllib.loads(text), source=source)
    length, _ = shortest_length(scenario)
    head, sep, rest = text.partition("[[obstacle]]")
    return f"{head.rstrip()}\n\n[meta]\nshortest_path_m = {length:.4f}\n\n{sep}{rest}"


def pack(src: str | Path, archive: str | Path = ARCHIVE) -> int:
    """Make the archive from a folder of BARN scenario files (stable order, fixed times: same bytes)."""
    files = sorted(Path(src).glob("barn-*.toml"))
    with tarfile.open(archive, "w:xz", preset=9) as tar:
        for f in files:
            data = with_shortest(f.read_text(), str(f)).encode()
            info = tarfile.TarInfo(f.name)
            info.size, info.mtime, info.mode = len(data), 0, 0o644
            tar.addfile(info, io.BytesIO(data))
    return len(files)
