"""Desired task-space trajectories and the external disturbance (Section 5, SPEC §2–3).

A trajectory is a frozen, validated description (:class:`Line`, :class:`BackAndForthLine`,
:class:`Circle`, :class:`SumOfSines`, :class:`SampledTrajectory` from a CSV file); its :meth:`function` is a
``casadi.Function`` ``name(t) -> xd, xd_dot, xd_ddot`` (m each, [m], [m/s], [m/s²]) with
derivatives obtained by differentiating x_d(t) symbolically. Being data, a trajectory is part
of a :class:`annsym.scenario.Scenario` and of the cache keys of what is compiled from it.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from annsym.dynamics import paper_disturbance_expr


def _from_position(name: str, t: ca.SX, xd: ca.SX) -> ca.Function:
    v = ca.jacobian(xd, t)
    a = ca.jacobian(v, t)
    return ca.Function(name, [t], [xd, v, a], ["t"], ["xd", "xd_dot", "xd_ddot"])


def _finite_tuple(label: str, values: tuple[float, ...]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not out or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{label}: must be a non-empty vector of finite numbers, got {values!r}")
    return out


def _positive(label: str, value: float) -> float:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{label}: must be a finite number > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Line:
    """x_d(t) = ``start`` + ``velocity``·t [m], m = len(start) task axes."""

    start: tuple[float, ...]
    velocity: tuple[float, ...]

    name = "line"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _finite_tuple("trajectory start", self.start))
        object.__setattr__(self, "velocity", _finite_tuple("trajectory velocity", self.velocity))
        if len(self.start) != len(self.velocity):
            raise ValueError("trajectory: start and velocity need the same number of axes")

    @property
    def m(self) -> int:
        return len(self.start)

    def position(self, s: ca.SX) -> ca.SX:
        """x_d at path time ``s`` [s], axis by axis v·s + x0 (v·s − |x0| for x0 < 0: the same
        value, written as the paper writes it)."""
        return ca.vertcat(
            *[v * s + x0 if x0 >= 0 else v * s - (-x0) for x0, v in zip(self.start, self.velocity, strict=True)]
        )

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        return _from_position(self.name, t, self.position(t))


@dataclass(frozen=True)
class BackAndForthLine(Line):
    """A :class:`Line` driven back and forth forever: the path time follows a smooth triangle
    s(t) = (period/4)(1 − cos(2πt/period)) ∈ [0, period/2] [s], so the arm covers the first
    ``period/2`` seconds of the line and returns, with ẋ_d continuous."""

    period: float = 20.0

    name = "line_back_and_forth"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "period", _positive("trajectory period", self.period))

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        s = self.period / 4 * (1 - ca.cos(2 * ca.pi * t / self.period))
        return _from_position(self.name, t, self.position(s))


@dataclass(frozen=True)
class Circle:
    """A circle of ``radius`` [m] and ``period`` [s] around ``centre`` [m] in the plane of
    task axes ``plane`` (indices into x_d), starting at the point nearest +plane[0]."""

    centre: tuple[float, ...]
    radius: float
    period: float
    plane: tuple[int, int] = (0, 1)

    name = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _finite_tuple("trajectory centre", self.centre))
        object.__setattr__(self, "radius", _positive("trajectory radius", self.radius))
        object.__setattr__(self, "period", _positive("trajectory period", self.period))
        a, b = self.plane
        if a == b or not (0 <= a < self.m and 0 <= b < self.m):
            raise ValueError(f"trajectory plane: two distinct axes of the {self.m} task axes, got {self.plane}")

    @property
    def m(self) -> int:
        return len(self.centre)

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        w = 2 * ca.pi / self.period
        a, b = self.plane
        axes = []
        for k, c in enumerate(self.centre):
            if k == a:
                axes.append(c + self.radius * ca.cos(w * t))
            elif k == b:
                axes.append(c + self.radius * ca.sin(w * t))
            else:
                axes.append(c)
        return _from_position(self.name, t, ca.vertcat(*axes))


@dataclass(frozen=True)
class SumOfSines:
    """x_d,i(t) = ``centre``_i + Σ_k ``amplitudes``_ik sin(2π ``frequencies``_ik t) [m]: on every
    task axis a sum of sinusoids of amplitudes [m] and frequencies [Hz] of its own (one tuple per
    axis, equal lengths within an axis). With incommensurate frequencies on the axes the
    reference excites the kinematic regressor Y_J(q, q̇_d) persistently, so that φ̂_J of (25) can
    approach φ_J (a straight line does not). Starts at x_d(0) = ``centre``."""

    centre: tuple[float, ...]
    amplitudes: tuple[tuple[float, ...], ...]
    frequencies: tuple[tuple[float, ...], ...]

    name = "sines"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _finite_tuple("trajectory centre", self.centre))
        if len(self.amplitudes) != self.m or len(self.frequencies) != self.m:
            raise ValueError(f"trajectory: amplitudes and frequencies need one tuple per axis ({self.m} axes)")
        amps = tuple(_finite_tuple(f"trajectory amplitudes[{i}]", a) for i, a in enumerate(self.amplitudes))
        freqs = tuple(
            tuple(_positive(f"trajectory frequencies[{i}]", f) for f in fs) for i, fs in enumerate(self.frequencies)
        )
        if any(len(a) != len(f) for a, f in zip(amps, freqs, strict=True)):
            raise ValueError("trajectory: every axis needs as many amplitudes as frequencies")
        object.__setattr__(self, "amplitudes", amps)
        object.__setattr__(self, "frequencies", freqs)

    @property
    def m(self) -> int:
        return len(self.centre)

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        axes = [
            c + sum(a * ca.sin(2 * ca.pi * f * t) for a, f in zip(amps, freqs, strict=True))
            for c, amps, freqs in zip(self.centre, self.amplitudes, self.frequencies, strict=True)
        ]
        return _from_position(self.name, t, ca.vertcat(*axes))


#: Stamps from which :meth:`SampledTrajectory.function` shows a progress bar of its splines.
SPLINE_PROGRESS_STAMPS = 20_000


@dataclass(frozen=True)
class SampledTrajectory:
    """x_d given at time stamps (e.g. read from a CSV file by :func:`read_trajectory_csv`).

    ``t`` (K,) [s] strictly increasing; ``xd`` (K rows of m) [m]; optionally ``xd_dot`` [m/s]
    and ``xd_ddot`` [m/s²] at the same stamps. Between the stamps each given signal is a cubic
    B-spline through the samples (CasADi's ``bspline`` interpolant, exported to C like every
    Function); a derivative not given is the spline's derivative **(choice)** — exact for data
    that is smooth at the sampling rate, but it differentiates noise too: smooth noisy data
    first, or give the derivative columns. Before t_0 and after t_K the reference holds its end
    values (the time is clamped).
    """

    t: tuple[float, ...]
    xd: tuple[tuple[float, ...], ...]
    xd_dot: tuple[tuple[float, ...], ...] | None = None
    xd_ddot: tuple[tuple[float, ...], ...] | None = None
    source: str = ""

    name = "sampled"

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        label = f"trajectory {self.source}".strip()
        if t.ndim != 1 or len(t) < 4:
            raise ValueError(f"{label}: needs at least 4 time stamps, got {t.size}")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError(f"{label}: the time stamps must be finite and strictly increasing")
        object.__setattr__(self, "t", tuple(float(v) for v in t))
        for key in ("xd", "xd_dot", "xd_ddot"):
            value = getattr(self, key)
            if value is None:
                continue
            arr = np.asarray(value, dtype=float)
            if arr.ndim != 2 or arr.shape[0] != len(t) or arr.shape[1] < 1:
                raise ValueError(f"{label}: {key} needs one row of m values per time stamp, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{label}: {key} has values that are not finite")
            object.__setattr__(self, key, tuple(tuple(float(v) for v in row) for row in arr))
        widths = {len(getattr(self, k)[0]) for k in ("xd", "xd_dot", "xd_ddot") if getattr(self, k) is not None}
        if len(widths) != 1:
            raise ValueError(f"{label}: xd, xd_dot and xd_ddot need the same number of axes")
        if self.xd_ddot is not None and self.xd_dot is None:
            raise ValueError(f"{label}: xd_ddot given without xd_dot")

    @property
    def m(self) -> int:
        return len(self.xd[0])

    def _spline(self, key: str, k: int) -> ca.Function:
        data = np.asarray(getattr(self, key))[:, k]
        return ca.interpolant(f"{key}_{k + 1}", "bspline", [list(self.t)], data.tolist())

    def function(self) -> ca.Function:
        """``sampled(t) -> xd, xd_dot, xd_ddot``; its splines' fit grows with the square of the
        stamps (10^5: about 10 s), so a long one shows a progress bar (on a terminal)."""
        from codegen.progress import NullBar, progress

        keys = [k for k in ("xd", "xd_dot", "xd_ddot") if getattr(self, k) is not None]
        long = len(self.t) >= SPLINE_PROGRESS_STAMPS
        with progress(len(keys) * self.m, "trajectory spline", "axis") if long else NullBar() as bar:

            def splines(key: str, tc: ca.SX) -> ca.SX:
                out = []
                for k in range(self.m):
                    out.append(self._spline(key, k)(tc))
                    bar.update(1)
                return ca.vertcat(*out)

            t = ca.SX.sym("t")
            # clamped with if_else: the derivative of fmin/fmax at the end stamps would be ½
            tc = ca.if_else(t < self.t[0], self.t[0], ca.if_else(t > self.t[-1], self.t[-1], t))
            xd = splines("xd", tc)
            v = ca.jacobian(xd, t) if self.xd_dot is None else splines("xd_dot", tc)
            a = ca.jacobian(v, t) if self.xd_ddot is None else splines("xd_ddot", tc)
        return ca.Function(self.name, [t], [xd, v, a], ["t"], ["xd", "xd_dot", "xd_ddot"])

    @property
    def duration(self) -> float:
        return self.t[-1] - self.t[0]

    def __repr__(self) -> str:
        # the data itself is long: its digest identifies it (cache keys, manifests)
        digest = hashlib.sha256(json.dumps([self.t, self.xd, self.xd_dot, self.xd_ddot]).encode()).hexdigest()
        return f"SampledTrajectory(source={self.source!r}, stamps={len(self.t)}, m={self.m}, sha256={digest[:16]})"


def read_trajectory_csv(path: str | Path) -> SampledTrajectory:
    """A :class:`SampledTrajectory` from a CSV file with a header row: ``t`` then the positions
    ``xd_1 … xd_m`` [m], optionally followed by ``xd_dot_1 … xd_dot_m`` [m/s] and then
    ``xd_ddot_1 … xd_ddot_m`` [m/s²]; one row per time stamp [s]. Errors name the file (and the
    line)."""
    from annsym.budget import check_trajectory_rows, read_limited

    path = Path(path)
    try:
        raw = read_limited(path, "csv", "trajectory")
        lines_in = max(raw.count(b"\n"), raw.count(b"\r"))  # before any parsing; the header is one line
        check_trajectory_rows(lines_in - 1, path)
        # utf-8-sig: a byte-order mark (what spreadsheets write) is not part of the header
        lines = raw.decode("utf-8-sig").splitlines()
    except OSError as exc:
        raise ValueError(f"trajectory: cannot read {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"trajectory: {path} is not UTF-8 text") from exc
    rows = [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise ValueError(f"trajectory: {path} is empty")
    header = [h.strip() for h in rows[0][1].split(",")]
    m = sum(1 for h in header if h.startswith("xd_") and h[3:].isdigit())
    want = ["t", *(f"xd_{k + 1}" for k in range(m))]
    for group in ("xd_dot", "xd_ddot"):
        if len(header) > len(want):
            want += [f"{group}_{k + 1}" for k in range(m)]
    if m == 0 or header != want:
        raise ValueError(
            f"trajectory: {path}:{rows[0][0]}: header must be t,xd_1..xd_m[,xd_dot_1..m[,xd_ddot_1..m]], got {header}"
        )
    data = []
    for lineno, ln in rows[1:]:
        cells = ln.split(",")
        if len(cells) != len(header):
            raise ValueError(f"trajectory: {path}:{lineno}: {len(cells)} values, the header has {len(header)}")
        try:
            data.append([float(c) for c in cells])
        except ValueError:
            raise ValueError(f"trajectory: {path}:{lineno}: not a number in {ln.strip()!r}") from None
    arr = np.array(data, dtype=float).reshape(len(data), len(header))
    groups = [arr[:, 1 + g * m : 1 + (g + 1) * m] for g in range((len(header) - 1) // m)]
    return SampledTrajectory(
        t=tuple(arr[:, 0]),
        xd=groups[0],
        xd_dot=groups[1] if len(groups) > 1 else None,
        xd_ddot=groups[2] if len(groups) > 2 else None,
        source=str(path),
    )


Trajectory = Line | BackAndForthLine | Circle | SumOfSines | SampledTrajectory

#: the trajectory types of this module: frozen dataclasses whose repr lists every field (a
#: SampledTrajectory's: the digest of its data) and whose code is annsym's own, which every
#: cache key hashes; their repr therefore identifies the Function they build
TRAJECTORY_TYPES = (Line, BackAndForthLine, Circle, SumOfSines, SampledTrajectory)


def trajectory_key(traj: object, m: int) -> str:
    """What identifies the Function of the trajectory ``traj`` (``m`` task axes) in a cache
    key, after checking that ``traj`` is one.

    One of :data:`TRAJECTORY_TYPES` (exactly, not a subclass): its repr, without building the
    Function. Any other object must have ``function()`` returning a ``casadi.Function``
    ``(t) -> (xd, xd_dot, xd_ddot)`` of m entries each; its key is the SHA-256 of the serialized
    Function — never the object's repr, which a user class may write as it likes. A Function
    that cannot be serialized (e.g. one loaded from a compiled library) is refused: the cache
    could not tell two of them apart. Errors are ValueError naming ``trajectory``.
    """
    if type(traj) in TRAJECTORY_TYPES:
        return repr(traj)
    build = getattr(traj, "function", None)
    if not callable(build):
        raise ValueError(
            "trajectory: must be a trajectory name, a .csv file or a trajectory object with a "
            f".function() method returning a casadi.Function, got {type(traj).__name__} {traj!r:.60}"
        )
    fn = build()
    if not isinstance(fn, ca.Function):
        raise ValueError(f"trajectory: .function() must return a casadi.Function, got {type(fn).__name__}")
    if fn.n_in() != 1 or fn.numel_in(0) != 1 or fn.n_out() != 3 or any(fn.numel_out(i) != m for i in range(3)):
        raise ValueError(
            f"trajectory: .function() must map t (1 value) to xd, xd_dot, xd_ddot ({m} values each), "
            f"got {fn.n_in()} input(s) and outputs of sizes {[fn.numel_out(i) for i in range(fn.n_out())]}"
        )
    try:
        blob = fn.serialize()
    except RuntimeError as exc:
        raise ValueError(
            f"trajectory: the Function {fn.name()!r} cannot be serialized, so the compile cache cannot key it "
            "(build it from CasADi expressions)"
        ) from exc
    return f"{type(traj).__qualname__} sha256={hashlib.sha256(blob.encode()).hexdigest()}"


#: The paper's line of Section 5, x_d(t) = (0.01t + 0.4021, 0.03t − 0.2001, 0.02t + 0.3818) [m].
PAPER_LINE = Line(start=(0.4021, -0.2001, 0.3818), velocity=(0.01, 0.03, 0.02))


def disturbance_function(n: int, scale: tuple[float, ...] | None = None) -> ca.Function:
    """``disturbance(t) -> tau_ed[n]`` [N m]: the paper's waveforms of Section 5, joint i taking
    component i mod 3, times ``scale[i]`` (None: 1 for every joint, the paper's τ_ed for n = 3).
    The scenario's disturbance gain multiplies it at run time."""
    t = ca.SX.sym("t")
    base = paper_disturbance_expr(t)
    if n == 3 and scale is None:
        tau = base
    else:
        scale = scale if scale is not None else (1.0,) * n
        if len(scale) != n:
            raise ValueError(f"disturbance scale: needs {n} entries, got {len(scale)}")
        tau = ca.vertcat(*[float(scale[i]) * base[i % 3] for i in range(n)])
    return ca.Function("disturbance", [t], [tau], ["t"], ["tau_ed"])
