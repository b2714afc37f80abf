"""Kinematics experiment (paper §3, Fig. 9–10; line-gear-math.md §7): the test-rig line
protocol, recordings, and the instant transmission ratio.

Pure Python/numpy: no FreeCAD, no pyserial.  The serial side lives in ``freecad.linegear.rig``.

Protocol (version 1).  ASCII lines ending in ``\\n`` (a ``\\r`` before it is allowed)::

    $LGH,<version>,<cpr1>,<cpr2>,<period_us>,<bits>*HH      header
    $LGS,<seq>,<t_us>,<count1>,<count2>*HH                  one sample

All fields are unsigned decimal integers.  ``cpr1``/``cpr2``: encoder counts per revolution of
the driving (1) and driven (2) shaft (after quadrature decoding); ``period_us``: the nominal
sample period in µs; ``bits``: width of the two position counters, 16 or 32.  ``seq``: sample
number, 32-bit, +1 per sample; ``t_us``: device time of the sample in µs, a 32-bit counter that
wraps (Arduino ``micros()``); ``count1``/``count2``: raw position counters modulo 2**bits.
``HH``: CRC-8 of every byte between ``$`` and ``*`` (exclusive), as two hex digits — polynomial
0x07, initial value 0x00, no reflection, no final XOR (CRC-8/SMBUS; check value
``crc8(b"123456789") == 0xF4``).  It catches every error burst up to 8 bits, so any single
changed character.  The device sends the header at start and again every few seconds, so a
recorder that opens the port mid-stream learns the settings quickly.  Counters are unwrapped
from consecutive samples, so each counter must move less than half its range
(2**(bits-1) counts) between two samples.
"""
from __future__ import annotations

import collections
import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from .params import DesignError

PROTOCOL_VERSION = 1
COUNTER_BITS = (16, 32)
MAX_LINE = 96                 # bytes: longest legal line is 53; anything longer is malformed
SEQ_MOD = 1 << 32
TIME_MOD = 1 << 32
COLUMNS = ("seq", "t_us", "count1", "count2", "host_s")
CSV_MAGIC = "# linegear rig recording"

HEADER = "header"
SAMPLE = "sample"
MALFORMED = "malformed"
CHECKSUM = "checksum"
BLANK = "blank"


# ---------------------------------------------------------------------------------------------
# Checksum and formatting
# ---------------------------------------------------------------------------------------------
def _crc8_table():
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return bytes(table)


_CRC8 = _crc8_table()


def crc8(data: bytes) -> int:
    """CRC-8/SMBUS (poly 0x07, init 0, no reflection, no final XOR) of ``data``."""
    crc = 0
    for b in data:
        crc = _CRC8[crc ^ b]
    return crc


@dataclass(frozen=True)
class Header:
    """The device's settings, from its ``$LGH`` line."""
    cpr1: int                    # counts per revolution, driving shaft
    cpr2: int                    # counts per revolution, driven shaft
    period_us: int               # nominal sample period [µs]
    bits: int                    # counter width: 16 or 32
    version: int = PROTOCOL_VERSION

    @property
    def period(self) -> float:
        return self.period_us * 1e-6


@dataclass(frozen=True)
class Sample:
    seq: int                     # sample number, mod 2**32
    t_us: int                    # device time [µs], mod 2**32
    count1: int                  # driving counter, mod 2**bits
    count2: int                  # driven counter, mod 2**bits


def _frame(payload: str) -> str:
    return f"${payload}*{crc8(payload.encode('ascii')):02X}\r\n"


def format_header(h: Header) -> str:
    return _frame(f"LGH,{h.version},{h.cpr1},{h.cpr2},{h.period_us},{h.bits}")


def format_sample(s: Sample) -> str:
    return _frame(f"LGS,{s.seq},{s.t_us},{s.count1},{s.count2}")


# ---------------------------------------------------------------------------------------------
# Parsing: one line at a time, never raising
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ParsedLine:
    kind: str                               # header, sample, malformed, checksum, blank
    header: Optional[Header] = None
    sample: Optional[Sample] = None
    reason: str = ""


def _uint(text: str, limit: int, name: str):
    if not text or len(text) > 10 or not text.isdigit() or not text.isascii():
        return None, f"{name} {text[:12]!r} is not an unsigned integer"
    v = int(text)
    if v >= limit:
        return None, f"{name} {v} does not fit ({limit - 1} at most)"
    return v, ""


def parse_line(line, bits: Optional[int] = None) -> ParsedLine:
    """Classify one line (bytes or str, with or without its line end).  ``bits``, once known
    from a header, bounds the sample counters.  Never raises on any input."""
    try:
        if isinstance(line, (bytes, bytearray)):
            if len(line) > MAX_LINE:
                return ParsedLine(MALFORMED, reason=f"line longer than {MAX_LINE} bytes")
            try:
                text = bytes(line).decode("ascii")
            except UnicodeDecodeError:
                return ParsedLine(MALFORMED, reason="non-ASCII bytes")
        else:
            text = str(line)
            if len(text) > MAX_LINE:
                return ParsedLine(MALFORMED, reason=f"line longer than {MAX_LINE} bytes")
            if not text.isascii():
                return ParsedLine(MALFORMED, reason="non-ASCII characters")
        text = text.strip()
        if not text:
            return ParsedLine(BLANK)
        if text[0] != "$":
            return ParsedLine(MALFORMED, reason="does not start with '$'")
        star = text.rfind("*")
        if star < 0 or len(text) - star != 3:
            return ParsedLine(MALFORMED, reason="no '*HH' checksum at the end")
        payload, hh = text[1:star], text[star + 1:]
        try:
            want = int(hh, 16)
        except ValueError:
            return ParsedLine(MALFORMED, reason=f"checksum {hh!r} is not two hex digits")
        if "$" in payload or "*" in payload:
            return ParsedLine(MALFORMED, reason="stray '$' or '*' inside the line")
        got = crc8(payload.encode("ascii"))
        if got != want:
            return ParsedLine(CHECKSUM, reason=f"CRC-8 is {got:02X}, line says {hh.upper()}")
        fields = payload.split(",")
        tag = fields[0]
        if tag == "LGH":
            if len(fields) < 2:
                return ParsedLine(MALFORMED, reason="header without a protocol version")
            version, why = _uint(fields[1], SEQ_MOD, "version")
            if version is None:
                return ParsedLine(MALFORMED, reason=why)
            if version != PROTOCOL_VERSION:
                return ParsedLine(MALFORMED, reason=f"unsupported protocol version {version} "
                                  f"(this LineGear reads version {PROTOCOL_VERSION})")
            if len(fields) != 6:
                return ParsedLine(MALFORMED, reason=f"header has {len(fields) - 1} fields, "
                                  "version 1 has 5")
            vals = []
            for name, txt in zip(("cpr1", "cpr2", "period_us", "bits"), fields[2:]):
                v, why = _uint(txt, SEQ_MOD, name)
                if v is None:
                    return ParsedLine(MALFORMED, reason=why)
                vals.append(v)
            cpr1, cpr2, period_us, b = vals
            if cpr1 < 1 or cpr2 < 1:
                return ParsedLine(MALFORMED, reason="counts per revolution must be ≥ 1")
            if period_us < 1:
                return ParsedLine(MALFORMED, reason="sample period must be ≥ 1 µs")
            if b not in COUNTER_BITS:
                return ParsedLine(MALFORMED, reason=f"counter width {b} bits (16 or 32)")
            return ParsedLine(HEADER, header=Header(cpr1, cpr2, period_us, b, version))
        if tag == "LGS":
            if len(fields) != 5:
                return ParsedLine(MALFORMED, reason=f"sample has {len(fields) - 1} fields, "
                                  "version 1 has 4")
            limit = 1 << (bits or 32)
            vals = []
            for name, txt, lim in zip(("seq", "t_us", "count1", "count2"), fields[1:],
                                      (SEQ_MOD, TIME_MOD, limit, limit)):
                v, why = _uint(txt, lim, name)
                if v is None:
                    return ParsedLine(MALFORMED, reason=why)
                vals.append(v)
            return ParsedLine(SAMPLE, sample=Sample(*vals))
        return ParsedLine(MALFORMED, reason=f"unknown line type {tag[:8]!r}")
    except Exception as e:          # never raise on a bad line, whatever it holds
        return ParsedLine(MALFORMED, reason=f"unreadable line ({type(e).__name__})")


# ---------------------------------------------------------------------------------------------
# The stream: header state, sequence checks, counters of everything that was skipped
# ---------------------------------------------------------------------------------------------
ACCEPTED = "accepted"            # a valid sample, to be recorded
BEFORE_HEADER = "before_header"  # a valid sample before any header: settings unknown, skipped
DUPLICATE = "duplicate"          # same seq as the previous sample: skipped
RESTARTED = "restarted"          # seq went backwards: the device restarted
CONFIG_CHANGED = "config_changed"  # a header with other settings than the first one


@dataclass
class StreamEvent:
    kind: str                    # ACCEPTED, HEADER, BLANK, MALFORMED, CHECKSUM, BEFORE_HEADER,
    sample: Optional[Sample] = None  # DUPLICATE, RESTARTED, CONFIG_CHANGED
    header: Optional[Header] = None
    lost: int = 0                # samples missing just before this one (seq gap)
    reason: str = ""


class StreamDecoder:
    """Feeds lines from the device one by one; keeps the header and the counts.

    ``counts`` holds: samples (accepted), headers, blank, malformed, checksum, before_header,
    duplicate, lost (seq numbers never received, e.g. the samples of corrupted lines)."""

    def __init__(self):
        self.header: Optional[Header] = None
        self.last_seq: Optional[int] = None
        self.counts = collections.Counter()
        self.last_bad_reason = ""

    @property
    def bad_lines(self) -> int:
        return self.counts[MALFORMED] + self.counts[CHECKSUM]

    def feed(self, line) -> StreamEvent:
        p = parse_line(line, self.header.bits if self.header else None)
        if p.kind in (MALFORMED, CHECKSUM):
            self.counts[p.kind] += 1
            self.last_bad_reason = p.reason
            return StreamEvent(p.kind, reason=p.reason)
        if p.kind == BLANK:
            self.counts[BLANK] += 1
            return StreamEvent(BLANK)
        if p.kind == HEADER:
            self.counts["headers"] += 1
            if self.header is not None and p.header != self.header:
                return StreamEvent(CONFIG_CHANGED, header=p.header,
                                   reason=f"device settings changed from {self.header} "
                                   f"to {p.header}")
            self.header = p.header
            return StreamEvent(HEADER, header=p.header)
        s = p.sample
        if self.header is None:
            self.counts[BEFORE_HEADER] += 1
            return StreamEvent(BEFORE_HEADER, sample=s)
        lost = 0
        if self.last_seq is not None:
            step = (s.seq - self.last_seq) % SEQ_MOD
            if step == 0:
                self.counts[DUPLICATE] += 1
                return StreamEvent(DUPLICATE, sample=s)
            if step >= SEQ_MOD // 2:
                return StreamEvent(RESTARTED, sample=s,
                                   reason=f"sample number went back from {self.last_seq} to "
                                   f"{s.seq}: the device restarted")
            lost = step - 1
        self.counts["lost"] += lost
        self.counts["samples"] += 1
        self.last_seq = s.seq
        return StreamEvent(ACCEPTED, sample=s, lost=lost)


# ---------------------------------------------------------------------------------------------
# Unwrapping and shaft angles
# ---------------------------------------------------------------------------------------------
def unwrap_counter(raw, bits: int) -> np.ndarray:
    """Continuous counts from a counter modulo 2**bits: each step taken as the one of
    smallest magnitude, in [-2**(bits-1), 2**(bits-1)).  Starts at raw[0]."""
    raw = np.asarray(raw, dtype=np.int64)
    if raw.size == 0:
        return raw.copy()
    full, half = 1 << bits, 1 << (bits - 1)
    step = (np.diff(raw) + half) % full - half
    return np.concatenate(([raw[0]], raw[0] + np.cumsum(step)))


def count_wraps(raw, bits: int) -> int:
    """How many times a counter passed through its wrap point (either way)."""
    raw = np.asarray(raw, dtype=np.int64)
    if raw.size < 2:
        return 0
    u = unwrap_counter(raw, bits)
    return int(np.count_nonzero(np.diff(np.floor_divide(u, 1 << bits))))


def unwrap_time(t_us) -> np.ndarray:
    """Device time in seconds from the first sample, through 32-bit µs wraps."""
    t = np.asarray(t_us, dtype=np.int64)
    if t.size == 0:
        return np.zeros(0)
    step = np.diff(t) % TIME_MOD
    return np.concatenate(([0], np.cumsum(step))).astype(float) * 1e-6


def shaft_angles(count1, count2, header: Header):
    """Driving and driven shaft angles φ1, φ2 [rad] from the raw counters, 0 at the first
    sample: φ_j = 2π·(C_j − C_j[0]) / cpr_j."""
    c1 = unwrap_counter(count1, header.bits)
    c2 = unwrap_counter(count2, header.bits)
    phi1 = 2.0 * math.pi * (c1 - c1[0]) / header.cpr1 if c1.size else np.zeros(0)
    phi2 = 2.0 * math.pi * (c2 - c2[0]) / header.cpr2 if c2.size else np.zeros(0)
    return phi1, phi2


class LiveRatio:
    """Running instant ratio for progress displays: Δφ1/Δφ2 over the last ``window`` seconds of
    device time.  Feed accepted samples in order."""

    def __init__(self, header: Header, window: float = 0.15):
        self.header = header
        self.window = float(window)
        self._hist = collections.deque()
        self._last = None            # (raw t, raw c1, raw c2)
        self._acc = [0.0, 0, 0]      # unwrapped t [s], C1, C2

    def feed(self, s: Sample) -> Optional[float]:
        h = self.header
        full, half = 1 << h.bits, 1 << (h.bits - 1)
        if self._last is not None:
            t0, a0, b0 = self._last
            self._acc[0] += ((s.t_us - t0) % TIME_MOD) * 1e-6
            self._acc[1] += (s.count1 - a0 + half) % full - half
            self._acc[2] += (s.count2 - b0 + half) % full - half
        self._last = (s.t_us, s.count1, s.count2)
        now = tuple(self._acc)
        self._hist.append(now)
        while len(self._hist) > 2 and now[0] - self._hist[1][0] >= self.window:
            self._hist.popleft()
        return self.ratio()

    def ratio(self) -> Optional[float]:
        if len(self._hist) < 2:
            return None
        t0, a0, b0 = self._hist[0]
        t1, a1, b1 = self._hist[-1]
        if t1 - t0 < self.window * 0.999 or b1 == b0:
            return None
        return ((a1 - a0) / self.header.cpr1) / ((b1 - b0) / self.header.cpr2)

    def time(self) -> float:
        return self._acc[0]


# ---------------------------------------------------------------------------------------------
# Recordings (CSV)
# ---------------------------------------------------------------------------------------------
def header_comment(h: Header) -> str:
    return (f"# protocol={h.version} cpr1={h.cpr1} cpr2={h.cpr2} period_us={h.period_us} "
            f"bits={h.bits}")


class RecordingWriter:
    """Writes a recording line by line, flushing each line so nothing read is ever lost.

    Layout: ``# linegear rig recording``, optional ``# key=value ...`` lines, the header as
    ``# protocol=1 cpr1=… cpr2=… period_us=… bits=…``, the column line
    ``seq,t_us,count1,count2,host_s``, then one row per sample (raw device values; host_s =
    host clock in seconds since the recording started)."""

    def __init__(self, path, meta: Optional[Dict[str, str]] = None):
        self.path = os.fspath(path)
        self.fh = open(self.path, "w", newline="", encoding="ascii", errors="replace")
        self.rows = 0
        self.header: Optional[Header] = None
        self.fh.write(CSV_MAGIC + "\n")
        if meta:
            self.fh.write("# " + " ".join(f"{k}={str(v).replace(' ', '_')}"
                                          for k, v in meta.items()) + "\n")
        self.fh.flush()

    def write_header(self, h: Header):
        if self.header is not None:
            raise ValueError("a recording holds one device header")
        self.header = h
        self.fh.write(header_comment(h) + "\n" + ",".join(COLUMNS) + "\n")
        self.fh.flush()

    def write_sample(self, s: Sample, host_s: float = float("nan")):
        self.fh.write(f"{s.seq},{s.t_us},{s.count1},{s.count2},{host_s:.6f}\n")
        self.fh.flush()
        self.rows += 1

    def close(self):
        if not self.fh.closed:
            self.fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_recording(path, header: Header, samples, host_s=None, meta=None):
    """Write a whole recording at once (simulations, tests)."""
    with RecordingWriter(path, meta) as w:
        w.write_header(header)
        for k, s in enumerate(samples):
            w.write_sample(s, float("nan") if host_s is None else host_s[k])
    return path


@dataclass
class Recording:
    header: Header
    seq: np.ndarray
    t_us: np.ndarray
    count1: np.ndarray
    count2: np.ndarray
    host_s: np.ndarray
    meta: Dict[str, str] = field(default_factory=dict)
    path: str = ""

    def __len__(self):
        return int(self.seq.size)

    def samples(self) -> List[Sample]:
        return [Sample(int(a), int(b), int(c), int(d))
                for a, b, c, d in zip(self.seq, self.t_us, self.count1, self.count2)]


def read_recording(path) -> Recording:
    """Read a CSV written by ``RecordingWriter``; a clear DesignError on anything else."""
    path = os.fspath(path)

    def bad(reason):
        return DesignError("recording", path, "a CSV written by `linegear rig record` or "
                           "`linegear rig simulate --csv`", reason)

    try:
        with open(path, encoding="ascii", errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as e:
        raise bad(f"cannot read it ({e.strerror or e})") from None
    if not lines or lines[0].strip() != CSV_MAGIC:
        raise bad(f"first line is not {CSV_MAGIC!r}")
    meta: Dict[str, str] = {}
    k = 1
    while k < len(lines) and lines[k].startswith("#"):
        for tok in lines[k][1:].split():
            if "=" in tok:
                key, _, val = tok.partition("=")
                meta[key] = val
        k += 1
    try:
        header = Header(int(meta["cpr1"]), int(meta["cpr2"]), int(meta["period_us"]),
                        int(meta["bits"]), int(meta["protocol"]))
    except (KeyError, ValueError):
        raise bad("no device header (# protocol=… cpr1=… cpr2=… period_us=… bits=…): "
                  "the device never sent one") from None
    if header.bits not in COUNTER_BITS or header.cpr1 < 1 or header.cpr2 < 1 \
            or header.period_us < 1:
        raise bad(f"impossible device header {header}")
    if k >= len(lines):
        raise bad("no column line")
    cols = [c.strip() for c in lines[k].split(",")]
    need = COLUMNS[:4]
    if any(c not in cols for c in need):
        raise bad(f"columns are {cols}, need {list(need)}")
    idx = [cols.index(c) for c in need]
    ih = cols.index("host_s") if "host_s" in cols else None
    rows = []
    hosts = []
    for n, text in enumerate(lines[k + 1:], start=k + 2):
        if not text.strip():
            continue
        parts = text.split(",")
        try:
            rows.append([int(parts[i]) for i in idx])
            hosts.append(float(parts[ih]) if ih is not None and ih < len(parts)
                         and parts[ih] else float("nan"))
        except (ValueError, IndexError):
            raise bad(f"line {n}: {text[:40]!r} is not a sample row") from None
    a = np.array(rows, dtype=np.int64).reshape(-1, 4)
    return Recording(header, a[:, 0], a[:, 1], a[:, 2], a[:, 3], np.array(hosts, dtype=float),
                     meta, path)


# ---------------------------------------------------------------------------------------------
# Analysis: instant transmission ratio per interval, per direction (paper §3, Fig. 10)
# ---------------------------------------------------------------------------------------------
FORWARD = "forward"
REVERSE = "reverse"
STANDSTILL = 0.05     # below 5 % of the typical driving speed an interval is standstill


@dataclass
class DirectionStats:
    n: int                       # instant-ratio intervals used
    mean: float                  # mean instant ratio
    rel_error_mean: float        # (mean − i) / i
    max_rel_error: float         # max |r_k − i| / i
    std: float                   # standard deviation of r_k (ddof = 1)
    overall: float               # Σ Δφ1 / Σ Δφ2 over the used intervals
    duration: float              # seconds covered by the used intervals

    def as_dict(self):
        return dict(self.__dict__)


@dataclass
class RigAnalysis:
    ratio: float                 # design ratio i
    interval: float              # [s]
    header: Header
    n_samples: int
    duration: float              # device time covered [s]
    wraps: Dict[str, int]
    t_mid: np.ndarray            # interval mid-times [s from the first sample]
    instant: np.ndarray          # instant ratio Δφ1/Δφ2 per interval (nan where Δφ2 = 0)
    direction: np.ndarray        # +1 forward, −1 reverse, 0 standstill
    used: np.ndarray             # bool: interval enters the statistics
    excluded: Dict[str, int]
    driven_inverted: bool        # the driven encoder counts the other way (sign flipped)
    stats: Dict[str, Optional[DirectionStats]]
    resampled: bool

    def as_dict(self):
        return {
            "ratio": self.ratio, "interval": self.interval,
            "header": dict(self.header.__dict__), "samples": self.n_samples,
            "duration": self.duration, "wraps": dict(self.wraps),
            "excluded": dict(self.excluded), "driven_inverted": self.driven_inverted,
            "resampled": self.resampled,
            "directions": {k: (v.as_dict() if v else None) for k, v in self.stats.items()},
        }


def _check_positive(name, value, allowed="> 0"):
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise DesignError(name, value, allowed, "must be a positive finite number")


def instant_ratio(rec: Recording, ratio: float, interval: float = 0.15,
                  min_speed: float = 0.5, trim: int = 1) -> RigAnalysis:
    """The paper's instant transmission ratio from a recording.

    1. unwrap time and counters, shaft angles φ1, φ2 (``shaft_angles``);
    2. resample both angles onto a grid of step ``interval`` on device time (linear
       interpolation; the grid points are the samples themselves when the sample period equals
       the interval and the timing is regular); intervals that span a gap in the data of more
       than 3 sample periods are left out;
    3. instant ratio per interval r_k = Δφ1_k / Δφ2_k (line-gear-math.md §7, the paper's
       Fig. 10 plots it around i);
    4. direction from the sign of Δφ1 (forward: the driving counter counts up); intervals where
       the driving shaft turns slower than ``min_speed`` × its typical speed in that direction
       (90th percentile), or slower than 5 % of the typical speed overall, are the turnaround /
       standstill and are left out, and so are the first and last ``trim`` intervals of each
       run in one direction (acceleration, backlash take-up);
    5. per direction: mean ratio, its relative error against i, largest instant relative
       error, standard deviation, count.
    """
    _check_positive("ratio", ratio, "> 0 (the design transmission ratio i)")
    _check_positive("interval", interval, "> 0 s")
    if not (0.0 <= min_speed < 1.0):
        raise DesignError("min_speed", min_speed, "[0, 1)", "fraction of the typical driving "
                          "speed below which an interval counts as turnaround")
    if int(trim) != trim or trim < 0:
        raise DesignError("trim", trim, "integer ≥ 0", "intervals dropped at each end of a run")
    h = rec.header
    if len(rec) < 2:
        raise DesignError("recording", rec.path or "(data)", "at least 2 samples",
                          f"holds {len(rec)} sample(s)")
    if interval < h.period * (1 - 1e-9):
        raise DesignError("interval", interval, f"≥ the sample period {h.period:g} s",
                          "an interval shorter than the sample period has no data")
    t = unwrap_time(rec.t_us)
    phi1, phi2 = shaft_angles(rec.count1, rec.count2, h)
    duration = float(t[-1])
    n_int = int(math.floor(duration / interval + 1e-9))
    if n_int < 1:
        raise DesignError("interval", interval, f"≤ the recording's length {duration:g} s",
                          "the recording is shorter than one interval")
    grid = np.arange(n_int + 1) * interval
    dt = np.diff(t)
    regular = (abs(interval - h.period) < 1e-9 * interval and t.size == n_int + 1
               and np.allclose(t, grid, rtol=0, atol=1e-9))
    if regular:
        g1, g2 = phi1, phi2
    else:
        g1 = np.interp(grid, t, phi1)
        g2 = np.interp(grid, t, phi2)
    d1 = np.diff(g1)
    d2 = np.diff(g2)
    excluded = collections.Counter()
    ok = np.ones(n_int, dtype=bool)
    # data gaps: a raw step longer than 3 nominal periods inside an interval
    gap_idx = np.nonzero(dt > 3.0 * h.period)[0]
    for j in gap_idx:
        a = max(0, int(math.floor(t[j] / interval)))
        b = min(n_int, int(math.ceil(t[j + 1] / interval)))
        ok[a:b] = False
    excluded["data_gap"] = int(np.count_nonzero(~ok))
    speed = np.abs(d1)
    ref = float(np.percentile(speed[ok], 90)) if ok.any() else 0.0
    if ref <= 0.0:
        raise DesignError("recording", rec.path or "(data)", "a driving shaft that turns",
                          "the driving encoder count does not change")
    # each direction against its own typical speed (forward and reverse may run at different
    # speeds), and never below STANDSTILL × the overall typical speed (encoder jitter at rest)
    moving = ok & (speed >= STANDSTILL * ref)
    for sgn in (1, -1):
        mine = moving & (np.sign(d1) == sgn)
        if mine.any():
            ref_dir = float(np.percentile(speed[mine], 90))
            moving &= ~(mine & (speed < min_speed * ref_dir))
    excluded["turnaround"] = int(np.count_nonzero(ok & ~moving))
    # orientation of the driven encoder (Eq. i = ω1/ω2 > 0 for the pair)
    prod = d1[moving] * d2[moving]
    inverted = bool(prod.size and np.median(prod) < 0)
    if inverted:
        d2 = -d2
    direction = np.where(moving, np.sign(d1), 0).astype(int)
    used = direction != 0
    # runs of one direction: drop `trim` intervals at each end
    trimmed = 0
    k = 0
    while k < n_int:
        if direction[k] == 0:
            k += 1
            continue
        e = k
        while e + 1 < n_int and direction[e + 1] == direction[k]:
            e += 1
        cut = np.zeros(e - k + 1, dtype=bool)
        cut[:trim] = True
        if trim:
            cut[-trim:] = True
        trimmed += int(np.count_nonzero(cut & used[k:e + 1]))
        used[k:e + 1] &= ~cut
        k = e + 1
    excluded["run_ends"] = trimmed
    still = used & (d2 == 0)
    excluded["driven_still"] = int(np.count_nonzero(still))
    used &= ~still
    with np.errstate(divide="ignore", invalid="ignore"):
        inst = np.where(d2 != 0, d1 / np.where(d2 != 0, d2, 1.0), np.nan)   # r_k = Δφ1/Δφ2
    stats = {}
    for name, sgn in ((FORWARD, 1), (REVERSE, -1)):
        m = used & (direction == sgn)
        n = int(np.count_nonzero(m))
        if n == 0:
            stats[name] = None
            continue
        r = inst[m]
        mean = float(np.mean(r))
        stats[name] = DirectionStats(
            n=n, mean=mean, rel_error_mean=(mean - ratio) / ratio,
            max_rel_error=float(np.max(np.abs(r - ratio)) / ratio),
            std=float(np.std(r, ddof=1)) if n > 1 else 0.0,
            overall=float(np.sum(d1[m]) / np.sum(d2[m])),
            duration=n * interval)
    wraps = {"count1": count_wraps(rec.count1, h.bits), "count2": count_wraps(rec.count2, h.bits),
             "t_us": int(np.count_nonzero(np.diff(rec.t_us.astype(np.int64)) < 0))}
    return RigAnalysis(ratio=float(ratio), interval=float(interval), header=h,
                       n_samples=len(rec), duration=duration, wraps=wraps,
                       t_mid=(np.arange(n_int) + 0.5) * interval, instant=inst,
                       direction=direction, used=used, excluded=dict(excluded),
                       driven_inverted=inverted, stats=stats, resampled=not regular)


def format_analysis(a: RigAnalysis, name: str = "") -> str:
    """The paper's figures per direction as a text table."""
    h = a.header
    lines = []
    if name:
        lines.append(f"recording: {name}")
    lines.append(f"  {a.n_samples} samples over {a.duration:.3f} s (device time); period "
                 f"{h.period_us / 1000:g} ms, cpr1 {h.cpr1}, cpr2 {h.cpr2}, {h.bits}-bit counters"
                 f" (wraps: count1 {a.wraps['count1']}, count2 {a.wraps['count2']}, "
                 f"time {a.wraps['t_us']})")
    lines.append(f"  interval {a.interval:g} s{' (resampled)' if a.resampled else ''}, "
                 f"design ratio i = {a.ratio:g}"
                 + ("; driven encoder counts backwards (sign flipped)" if a.driven_inverted
                    else ""))
    lines.append(f"  {'direction':<10}{'intervals':>10}{'mean ratio':>14}{'rel. err. mean':>16}"
                 f"{'max |instant rel. err.|':>25}{'std':>12}")
    for name_, s in a.stats.items():
        if s is None:
            lines.append(f"  {name_:<10}{0:>10}   (no intervals in this direction)")
            continue
        lines.append(f"  {name_:<10}{s.n:>10}{s.mean:>14.6f}{100 * s.rel_error_mean:>+15.4f}%"
                     f"{100 * s.max_rel_error:>24.4f}%{s.std:>12.6f}")
    ex = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in a.excluded.items() if v)
    lines.append(f"  left out: {ex or 'nothing'}")
    return "\n".join(lines)


def draw_instant_ratio(fig, a: RigAnalysis, title: str = "Instant transmission ratio"):
    """Fig. 10 of the paper: instant ratio against time, a) forward, b) reverse."""
    fig.clear()
    axes = []
    for k, (name, sgn, tag) in enumerate(((FORWARD, 1, "a) forward rotation"),
                                          (REVERSE, -1, "b) reverse rotation"))):
        ax = fig.add_subplot(2, 1, k + 1)
        m = a.used & (a.direction == sgn)
        x = np.where(m, a.t_mid, np.nan)               # NaN breaks the line between runs
        y = np.where(m, a.instant, np.nan)
        ax.plot(x, y, ".-", lw=0.8, ms=3, label="instant ratio")
        ax.axhline(a.ratio, color="C3", lw=1.0, label=f"design i = {a.ratio:g}")
        s = a.stats[name]
        if s is not None:
            tag += (f"\nmean {s.mean:.5f} ({100 * s.rel_error_mean:+.4f} %), "
                    f"max |instant error| {100 * s.max_rel_error:.3f} %, n = {s.n}")
        ax.set_title(tag, fontsize="small")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("Δφ1 / Δφ2")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper right")
        axes.append(ax)
    fig.suptitle(title)
    fig.tight_layout()
    return axes


def plot_instant_ratio(a: RigAnalysis, path, title: str = "Instant transmission ratio"):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9, 6.5), dpi=110)
    FigureCanvasAgg(fig)
    draw_instant_ratio(fig, a, title)
    fig.savefig(path)
    return fig
