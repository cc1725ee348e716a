"""The recorder's logic without zenoh: validate, write, count, flush on time.

    rec = Recorder(LogWriter(path, namespace))
    rec.on_message(key, payload, log_time_ns)    # in the service loop, never in a zenoh callback
    rec.tick(now_ns)                             # closes the chunk once flush_period_s has passed
    rec.finish()                                 # counts into the file's metadata, summary, index

A payload whose key has a known ROS type (LogWriter.key_type) is checked with the codec (structure
only: NaN/inf are recorded as sent); one that does not decode, or whose key has no known type,
goes into the sidecar file beside the recording, so every channel keeps a schema and the bag
stays readable by every ros2 tool. Nothing is dropped; `undecoded/<key>` counts what went aside.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from wolfnav.params import param
from wolfnav.schemas import codec
from wolfnav.recorder.writer import LogWriter


@dataclass(frozen=True)
class RecorderParams:
    """The recorder's section of a parameters file (docs/interfaces.md §8)."""

    flush_s: float = param(0.5, "close the current chunk at least this often: a SIGKILL loses at most this much",
                           min=1e-3)
    drain_quiet_s: float = param(0.3, "on stop, go on taking what still arrives until nothing has for this long ...",
                                 min=0.0)
    drain_max_s: float = param(5.0, "... or for at most this long (a live bus is never quiet)", min=0.0)


class Recorder:
    def __init__(self, writer: LogWriter, flush_period_s: float = 0.5, validate: bool = True):
        self.writer = writer
        self.flush_period_ns = int(flush_period_s * 1e9)
        self.validate = validate
        self.received: Counter[str] = Counter()  # counted by the node as messages arrive
        self.written: Counter[str] = Counter()
        self.invalid: Counter[str] = Counter()
        self._last_flush_ns: int | None = None
        self._dirty = False

    def on_message(self, key: str, payload: bytes, log_time_ns: int) -> None:
        typename = self.writer.key_type(key)
        reason = "no known ROS type for this key" if typename is None else ""
        if self.validate and typename is not None:
            try:
                codec.decode(typename, payload, check_finite=False)
            except codec.DecodeError as exc:
                reason = str(exc)
        if reason:
            self.writer.set_aside(key, payload, log_time_ns, reason)
            self.invalid[key] += 1
        else:
            self.writer.write(key, payload, log_time_ns)
        self.written[key] += 1
        self._dirty = True

    def tick(self, now_ns: int) -> bool:
        """Flush when flush_period_s has passed since the last flush; returns whether it did."""
        if self._last_flush_ns is None:
            self._last_flush_ns = now_ns
        if self._dirty and now_ns - self._last_flush_ns >= self.flush_period_ns:
            self.writer.flush()
            self._last_flush_ns = now_ns
            self._dirty = False
            return True
        return False

    def counts(self) -> dict[str, str]:
        """received/written/undecoded per key, as MCAP metadata strings."""
        out = {}
        for key in sorted(set(self.received) | set(self.written)):
            out[f"received/{key}"] = str(self.received[key])
            out[f"written/{key}"] = str(self.written[key])
            if self.invalid[key]:
                out[f"undecoded/{key}"] = str(self.invalid[key])
        out["received"] = str(sum(self.received.values()))
        out["written"] = str(sum(self.written.values()))
        out["undecoded"] = str(sum(self.invalid.values()))  # in the sidecar file, not in the MCAP
        return out

    def mismatched(self) -> list[str]:
        """Keys whose received and written counts differ (none, unless something is broken)."""
        return [k for k in set(self.received) | set(self.written) if self.received[k] != self.written[k]]

    def finish(self) -> None:
        self.writer.finish(self.counts())
