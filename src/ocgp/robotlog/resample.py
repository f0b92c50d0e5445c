"""Time series on one clock: streams recorded at their own rates (poses, scalar readings)
brought to the stamps of a robot log.

A robot log row holds every quantity at one time, while a bag holds each topic at its own
stamps. :func:`resample` takes the streams, cuts the clock to the span every stream covers
(no extrapolation: a clock stamp before a stream's first message or after its last is
dropped, and counted), and interpolates each stream at the remaining stamps: positions and
scalars linearly, orientations by spherical linear interpolation
(:class:`scipy.spatial.transform.Slerp`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation, Slerp

from ocgp.errors import InvalidInputError
from ocgp.robotlog.schema import ZERO_NORM, Floats

__all__ = ["Resampled", "Stream", "resample", "uniform_clock"]


@dataclass(frozen=True)
class Stream:
    """One recorded quantity: ``values (k, d)`` at ``t (k,)`` seconds.

    ``kind`` is ``"pose"`` (``d = 7``: position and scalar-last quaternion) or ``"scalar"``
    (any ``d``, interpolated linearly). ``name`` (a topic) is named in errors and summaries.
    Use :meth:`of` to build one: it sorts by time and keeps the last of equal stamps.
    """

    name: str
    kind: str
    t: Floats
    values: Floats
    duplicates: int = 0

    @classmethod
    def of(cls, name: str, kind: str, t: ArrayLike, values: ArrayLike) -> Stream:
        """A stream sorted by time, the last message of each stamp kept (``duplicates``
        counts the others); an error naming the stream if it is empty, not finite, or a
        pose with a zero quaternion."""
        times = np.asarray(t, dtype=np.float64).reshape(-1)
        vals = np.asarray(values, dtype=np.float64)
        if vals.ndim == 1:
            vals = vals[:, None]
        if kind not in ("pose", "scalar"):
            raise InvalidInputError(f"stream {name}: kind must be 'pose' or 'scalar'; got {kind!r}")
        if times.size == 0:
            raise InvalidInputError(f"stream {name} has no messages")
        if vals.shape[0] != times.size or (kind == "pose" and vals.shape[1] != 7):
            raise InvalidInputError(f"stream {name}: values have shape {vals.shape}; expected "
                                    f"({times.size}, {7 if kind == 'pose' else 'd'})")
        bad = ~np.isfinite(vals).all(axis=1) | ~np.isfinite(times)
        if bad.any():
            raise InvalidInputError(f"stream {name}: message {int(np.argmax(bad)) + 1} holds a "
                                    "value that is not finite")
        if kind == "pose":
            zero = np.linalg.norm(vals[:, 3:], axis=1) < ZERO_NORM
            if zero.any():
                raise InvalidInputError(f"stream {name}: message {int(np.argmax(zero)) + 1} has a "
                                        "zero quaternion; a pose needs a rotation")
        order = np.argsort(times, kind="stable")
        times, vals = times[order], vals[order]
        keep = np.append(np.diff(times) > 0, True)  # the last of each run of equal stamps
        return cls(name, kind, times[keep], vals[keep], int((~keep).sum()))

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def at(self, times: Floats) -> Floats:
        """The stream at ``times (m,)`` inside its span: ``(m, d)``."""
        if self.t.size == 1:
            return np.repeat(self.values, times.size, axis=0)
        if self.kind == "scalar":
            return np.stack([np.interp(times, self.t, self.values[:, j])
                             for j in range(self.values.shape[1])], axis=1)
        pos = np.stack([np.interp(times, self.t, self.values[:, j]) for j in range(3)], axis=1)
        quats = Slerp(self.t, Rotation.from_quat(self.values[:, 3:]))(times).as_quat()
        out: Floats = np.hstack([pos, quats])
        return out


@dataclass(frozen=True)
class Resampled:
    """Every stream at the kept stamps of the clock.

    ``t (m,)`` the kept stamps; ``values`` one ``(m, d)`` per stream, in the order given;
    ``span`` the common ``(start, end)``; ``dropped_before`` / ``dropped_after`` the clock
    stamps outside it.
    """

    t: Floats
    values: list[Floats]
    span: tuple[float, float]
    dropped_before: int
    dropped_after: int


def uniform_clock(streams: Sequence[Stream], rate_hz: float) -> Floats:
    """Stamps at ``rate_hz`` over the span every stream covers."""
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise InvalidInputError(f"rate must be a finite number of Hz > 0; got {rate_hz!r}")
    start, end = _span(streams)
    n = int(np.floor((end - start) * rate_hz + 1e-9)) + 1
    out: Floats = start + np.arange(n) / rate_hz
    return out


def resample(clock: ArrayLike, streams: Sequence[Stream]) -> Resampled:
    """``streams`` at the stamps of ``clock (m,)`` that lie in the span all of them cover;
    an error if none does (naming the streams' spans)."""
    times = np.unique(np.asarray(clock, dtype=np.float64).reshape(-1))
    start, end = _span(streams)
    before, after = int(np.sum(times < start)), int(np.sum(times > end))
    kept = times[(times >= start) & (times <= end)]
    if kept.size == 0:
        raise InvalidInputError(
            f"no clock stamp lies in the span every stream covers ({start:.6f} to {end:.6f} s); "
            + "; ".join(f"{s.name}: {s.start:.6f} to {s.end:.6f} s" for s in streams))
    return Resampled(kept, [s.at(kept) for s in streams], (start, end), before, after)


def _span(streams: Sequence[Stream]) -> tuple[float, float]:
    if not streams:
        raise InvalidInputError("resample needs at least one stream")
    start, end = max(s.start for s in streams), min(s.end for s in streams)
    if start > end:
        first = max(streams, key=lambda s: s.start)
        last = min(streams, key=lambda s: s.end)
        raise InvalidInputError(
            f"the streams do not overlap in time: {last.name} ends at {last.end:.6f} s before "
            f"{first.name} starts at {first.start:.6f} s")
    return start, end
