"""ROS map_server maps (a YAML file beside a PGM image) to and from a Grid.

The YAML keys are map_server's: image, resolution, origin [x, y, yaw], negate, occupied_thresh,
free_thresh, optionally mode (trinary, the default, or scale/raw are read as trinary here).
The file is flat `key: value` lines, so a twenty-line parser does it; no YAML dependency.
A pixel's occupancy p = (255 - v)/255 (v/255 with negate: 1); p > occupied_thresh -> 100,
p < free_thresh -> 0, else -1 (unknown). Image row 0 is the map's top (largest y), so rows are
flipped into the Grid's row 0 = origin convention. A non-zero yaw is refused (InputError):
the Grid has no rotation. PNG images are read with matplotlib (already a dependency).
"""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from wolfnav.errors import InputError
from wolfnav.mapgrid import Grid

REQUIRED = ("image", "resolution", "origin", "occupied_thresh", "free_thresh")


def parse_yaml(text: str, source: str = "") -> dict:
    """The flat `key: value` YAML of map_server: numbers, [lists], strings (quoted or not)."""
    doc: dict = {}
    for n, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].rstrip()
        if not line.strip():
            continue
        if ":" not in line:
            raise InputError(f"line {n}: expected 'key: value'", source=source)
        key, value = (s.strip() for s in line.split(":", 1))
        try:
            doc[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            doc[key] = value.strip("'\"")
    return doc


def read_pgm(path: Path) -> np.ndarray:
    """A binary (P5) or ASCII (P2) PGM as uint8/uint16 (rows top to bottom)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read image: {exc.strerror}", source=str(path)) from None
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:  # magic, width, height, maxval; comments run from # to the line end
        while pos < len(raw) and raw[pos:pos + 1].isspace():
            pos += 1
        if raw[pos:pos + 1] == b"#":
            pos = raw.find(b"\n", pos) + 1 or len(raw)
            continue
        end = pos
        while end < len(raw) and not raw[end:end + 1].isspace():
            end += 1
        if end == pos:
            raise InputError("truncated PGM header", source=str(path))
        tokens.append(raw[pos:end])
        pos = end
    magic = tokens[0]
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise InputError("bad PGM header", source=str(path)) from None
    if magic not in (b"P5", b"P2") or width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise InputError(f"not a PGM image (magic {magic!r}, {width}x{height}, maxval {maxval})", source=str(path))
    if magic == b"P2":
        words = raw[pos:].split()
        bad = next((i for i, w in enumerate(words) if not w.isdigit()), None)
        if bad is not None:
            raise InputError(f"pixel {bad}: {words[bad][:20]!r} is not a whole number >= 0", source=str(path))
        values = np.array([int(w) for w in words], dtype=np.int64)
        if values.size and values.max() > maxval:
            i = int(np.argmax(values > maxval))
            raise InputError(f"pixel {i}: {values[i]} is above maxval {maxval}", source=str(path))
    else:
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        data = raw[pos + 1:]  # one whitespace byte ends the header
        values = np.frombuffer(data[: len(data) - len(data) % dtype.itemsize], dtype=dtype)
    if values.size < width * height:
        raise InputError(f"image data too short: {values.size} of {width * height} pixels", source=str(path))
    img = values[: width * height].reshape(height, width).astype(np.float64)
    return img * (255.0 / maxval)


def _read_image(path: Path, yaml_src: str) -> np.ndarray:
    if path.suffix.lower() in (".pgm", ".pnm"):
        return read_pgm(path)
    if path.suffix.lower() == ".png":
        import matplotlib.image as mpimg

        try:
            img = mpimg.imread(str(path))
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read image: {exc}", source=str(path)) from None
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        return img * (255.0 if img.dtype.kind == "f" else 1.0)
    raise InputError(f"unsupported image type {path.suffix!r} (PGM or PNG)", source=yaml_src, field="image")


def load_map(yaml_path: str | Path) -> Grid:
    """A map_server YAML + image -> Grid (0 free, 100 occupied, -1 unknown)."""
    yaml_path = Path(yaml_path)
    src = str(yaml_path)
    try:
        doc = parse_yaml(yaml_path.read_text(), src)
    except OSError as exc:
        raise InputError(f"cannot read map: {exc.strerror}", source=src) from None
    except UnicodeDecodeError:
        raise InputError("not a text YAML file", source=src) from None
    for key in REQUIRED:
        if key not in doc:
            raise InputError("missing", source=src, field=key)
    res, origin = doc["resolution"], doc["origin"]
    if not isinstance(res, (int, float)) or isinstance(res, bool) or not res > 0:
        raise InputError(f"must be a number > 0, got {res!r}", source=src, field="resolution")
    if (not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3)
            or not all(isinstance(v, (int, float)) for v in origin)):
        raise InputError(f"must be [x, y, yaw], got {origin!r}", source=src, field="origin")
    if len(origin) == 3 and abs(origin[2]) > 1e-9:
        raise InputError(f"a rotated map (yaw {origin[2]}) is not supported", source=src, field="origin")
    occ_t, free_t = doc["occupied_thresh"], doc["free_thresh"]
    for key, v in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
            raise InputError(f"must be a number in [0, 1], got {v!r}", source=src, field=key)
    negate = doc.get("negate", 0)
    if negate not in (0, 1):
        raise InputError(f"must be 0 or 1, got {negate!r}", source=src, field="negate")
    image = Path(str(doc["image"]))
    img = _read_image(image if image.is_absolute() else yaml_path.parent / image, src)
    p = img / 255.0 if negate else (255.0 - img) / 255.0
    data = np.full(img.shape, -1, dtype=np.int8)
    data[p > occ_t] = 100
    data[p < free_t] = 0
    return Grid(data=np.ascontiguousarray(data[::-1]), resolution_m=float(res),
                origin=(float(origin[0]), float(origin[1])))


def save_map(grid: Grid, yaml_path: str | Path, image_name: str | None = None) -> Path:
    """Write a Grid as map_server files: ROS map_saver's pixels (free 254, occupied 0, unknown 205) and
    thresholds (occupied 0.65, free 0.196: unknown, p = 50/255, lands just above free_thresh)."""
    yaml_path = Path(yaml_path)
    image_name = image_name or yaml_path.with_suffix(".pgm").name
    occ = grid.data >= 50
    unknown = grid.data < 0
    img = np.full(grid.data.shape, 254, dtype=np.uint8)
    img[occ] = 0
    img[unknown] = 205
    img = img[::-1]  # row 0 of the image is the top
    header = f"P5\n# wolfnav map\n{grid.width} {grid.height}\n255\n".encode()
    (yaml_path.parent / image_name).write_bytes(header + np.ascontiguousarray(img).tobytes())
    ox, oy = grid.origin
    yaml_path.write_text(
        f"image: {image_name}\nmode: trinary\nresolution: {grid.resolution_m!r}\n"
        f"origin: [{ox!r}, {oy!r}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yaml_path

