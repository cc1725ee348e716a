"""The sim/obstacles MarkerArray written straight into CDR bytes with numpy.

Built marker by marker and serialised by the codec, 100,000 obstacles took 8 s a message (10 a
second of sim time): the message is the same every time but for the stamps and the moving
obstacles' positions. So the byte layout of one marker is taken once from the codec itself (the
bytes of a one-, two- and three-marker array, and which bytes change when one field does), every
constant is written once, and each message copies that buffer and writes stamps and positions
as whole arrays. The bytes are those codec.encode gives for schemas.messages.marker_array of
schemas.messages.marker per obstacle: checked when the layout is built (else the slow way is
used), and by tests.

    mk = ObstacleMarkers(scenario.obstacles)
    payload = mk.payload(t_s, xy)      # xy: (N, 2) centers at t, scenario-file order
"""
from __future__ import annotations

import math
import struct

import numpy as np

from wolfnav.schemas import codec
from wolfnav.schemas import messages as m

TYPE = "visualization_msgs/msg/MarkerArray"
_F64 = np.dtype("<f8")
_I32 = np.dtype("<i4")
_U32 = np.dtype("<u4")
# Values whose every byte differs from 0.0 / 0, so that a diff finds all of a field's bytes.
_ODD_F64 = struct.unpack("<d", bytes(range(1, 9)))[0]
_ODD_INT = 0x04030201


def markers(t_s: float, obstacles, xy) -> list:
    """The Marker of each obstacle at its center xy[i] (the slow way, and the reference)."""
    out = []
    for o, (x, y) in zip(obstacles, np.asarray(xy, dtype=float).tolist()):
        sx, sy = (2.0 * o.radius_m,) * 2 if o.kind == "circle" else tuple(o.size)
        out.append(m.marker(t_s, o.index, o.kind, x, y, o.angle_rad if o.kind == "box" else 0.0, sx, sy))
    return out


# (name, dtype, how to set it on a Marker): the fields that differ between markers or messages
def _set_stamp_sec(mk, v):
    mk.header.stamp.sec = v


def _set_stamp_ns(mk, v):
    mk.header.stamp.nanosec = v


def _set_tex_sec(mk, v):
    mk.texture.header.stamp.sec = v


def _set_tex_ns(mk, v):
    mk.texture.header.stamp.nanosec = v


_FIELDS = {
    "sec": (_I32, _set_stamp_sec), "nanosec": (_U32, _set_stamp_ns),
    "tex_sec": (_I32, _set_tex_sec), "tex_nanosec": (_U32, _set_tex_ns),
    "id": (_I32, lambda mk, v: setattr(mk, "id", v)), "type": (_I32, lambda mk, v: setattr(mk, "type", v)),
    "x": (_F64, lambda mk, v: setattr(mk.pose.position, "x", v)),
    "y": (_F64, lambda mk, v: setattr(mk.pose.position, "y", v)),
    "qz": (_F64, lambda mk, v: setattr(mk.pose.orientation, "z", v)),
    "qw": (_F64, lambda mk, v: setattr(mk.pose.orientation, "w", v)),
    "sx": (_F64, lambda mk, v: setattr(mk.scale, "x", v)),
    "sy": (_F64, lambda mk, v: setattr(mk.scale, "y", v)),
}


class _Layout:
    """Byte records of the markers as the codec writes them: the first (right after the sequence
    length) and then a unit of `period` records that repeats (CDR aligns to the stream start, so a
    record's padding depends on where it begins), with each changing field's offset in each."""

    def __init__(self, probes: int = 5):
        enc = [codec.encode(TYPE, m.marker_array([_zero_marker() for _ in range(k)])) for k in range(probes + 1)]
        ends = [len(e) for e in enc]
        self.records = [enc[-1][ends[k]:ends[k + 1]] for k in range(probes)]
        tail = self.records[1:]
        self.period = next((p for p in (1, 2) if all(tail[i] == tail[i % p] for i in range(len(tail)))), None)
        if self.period is None:
            raise ValueError("marker records do not repeat with period 1 or 2")
        self.first, self.unit = self.records[0], self.records[1:1 + self.period]
        self.starts = [ends[k] for k in range(probes)]  # where record k begins in enc[-1]
        self.offsets = {}  # name -> [offset in the first record, in unit record 0, (in unit record 1)]
        for name, (dtype, set_field) in _FIELDS.items():
            odd = _ODD_F64 if dtype == _F64 else _ODD_INT
            found = []
            for k in range(1 + self.period):
                probe = [_zero_marker() for _ in range(probes)]
                set_field(probe[k], odd)
                diff = np.flatnonzero(np.frombuffer(codec.encode(TYPE, m.marker_array(probe)), np.uint8)
                                      != np.frombuffer(enc[-1], np.uint8))
                if diff.size != dtype.itemsize or diff[-1] - diff[0] != dtype.itemsize - 1:
                    raise ValueError(f"field {name}: {diff.size} bytes changed")
                found.append(int(diff[0]) - self.starts[k])
            self.offsets[name] = found


def _zero_marker():
    return m.marker(0.0, 0, "circle", 0.0, 0.0, 0.0, 0.0, 0.0)


class ObstacleMarkers:
    """The obstacles' MarkerArray payload at any t, see the module docstring."""

    def __init__(self, obstacles):
        self.obstacles = list(obstacles)
        n = len(self.obstacles)
        try:
            self._layout = _Layout() if n else None
        except ValueError:  # a codec whose layout is not as expected: serialise the slow way
            self._layout = None
        if self._layout is None:
            return
        self._base = self._buffer(n)
        yaw = [o.angle_rad if o.kind == "box" else 0.0 for o in self.obstacles]
        scale = [(2.0 * o.radius_m,) * 2 if o.kind == "circle" else tuple(o.size) for o in self.obstacles]
        for name, values in (
                ("id", [o.index for o in self.obstacles]),
                ("type", [m.Marker.CYLINDER if o.kind == "circle" else m.Marker.CUBE for o in self.obstacles]),
                ("qz", [math.sin(float(a) / 2.0) for a in yaw]),  # as messages.yaw_quaternion
                ("qw", [math.cos(float(a) / 2.0) for a in yaw]),
                ("sx", [sc[0] for sc in scale]), ("sy", [sc[1] for sc in scale])):
            self._write(self._base, name, values)
        if not self._matches_codec():
            self._layout = None

    def _buffer(self, n: int) -> np.ndarray:
        """The bytes of n zero markers after the 8-byte head (encapsulation, sequence length)."""
        lay = self._layout
        units = -(-(n - 1) // lay.period)
        raw = b"\x00\x01\x00\x00" + struct.pack("<I", n) + lay.first + b"".join(lay.unit) * units
        return np.frombuffer(raw[:8 + len(lay.first) + sum(len(r) for r in (lay.unit * units)[:n - 1])],
                             np.uint8).copy()

    def _write(self, buf: np.ndarray, name: str, values) -> None:
        """Put one field's value of every marker into buf (from _buffer)."""
        lay = self._layout
        dtype = _FIELDS[name][0]
        w = dtype.itemsize
        n = int(struct.unpack_from("<I", buf, 4)[0])
        vals = np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=dtype), (n,)))
        at = 8 + lay.offsets[name][0]
        buf[at:at + w] = vals[:1].view(np.uint8)
        unit_len = sum(len(r) for r in lay.unit)
        body = 8 + len(lay.first)
        sub_start = 0
        for k in range(lay.period):
            mine = vals[1 + k::lay.period]  # markers 1 + k, 1 + k + period, ...
            if mine.size:
                at = body + sub_start + lay.offsets[name][1 + k]
                idx = at + unit_len * np.arange(mine.size)[:, None] + np.arange(w)[None, :]
                buf[idx] = mine.view(np.uint8).reshape(-1, w)
            sub_start += len(lay.unit[k])

    def payload(self, t_s: float, xy: np.ndarray) -> bytes:
        """CDR bytes of the MarkerArray at sim time t_s with the centers xy (N, 2)."""
        if self._layout is None:
            return codec.encode(TYPE, m.marker_array(markers(t_s, self.obstacles, xy)))
        buf = self._base.copy()
        stamp = m.to_time(t_s)
        for name, value in (("sec", stamp.sec), ("nanosec", stamp.nanosec),
                            ("tex_sec", stamp.sec), ("tex_nanosec", stamp.nanosec)):
            self._write(buf, name, value)
        self._write(buf, "x", xy[:, 0])
        self._write(buf, "y", xy[:, 1])
        return buf.tobytes()

    def _matches_codec(self) -> bool:
        """The fast bytes equal the codec's for the first markers (the layout was read right)."""
        few = self.obstacles[:5]
        xy = np.array([o.center for o in few], dtype=float) + 0.25
        want = codec.encode(TYPE, m.marker_array(markers(1.25, few, xy)))
        probe = ObstacleMarkers.__new__(ObstacleMarkers)
        probe.obstacles, probe._layout = few, self._layout
        probe._base = self._buffer(len(few))
        probe._base[:] = self._base[:len(probe._base)]  # the constants of the first markers
        probe._base[4:8] = np.frombuffer(struct.pack("<I", len(few)), np.uint8)
        return probe.payload(1.25, xy) == want


__all__ = ["ObstacleMarkers", "markers"]
