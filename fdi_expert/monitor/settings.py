"""How the monitor accumulates evidence over time. Times are seconds of the series' own time,
so the same settings hold at 1 Hz, 5 Hz and 0.2 Hz."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import InputError

POSITIVE = ("alarm_sigma", "clip_z", "change_alarm_sigma", "change_quiet_sigma", "gap_factor",
            "rate_window_s", "change_radius", "noise_memory_s", "white_slope")
"""The settings that must be above 0 (the monitor divides by them, or a window of 0 holds
nothing)."""


@dataclass(frozen=True, slots=True)
class MonitorSettings:
    """Settings of the persistence layer (all times in seconds).

    ``memories_s``: the EWMA memories, a fast one for rough faults and a slow one for soft;
    ``alarm_sigma``: how many healthy standard deviations of a memory map onto the knowledge
    base's ``threshold_z`` (a day at 1 Hz is thousands of windows per channel, so the monitor
    asks for more than a snapshot does); ``clip_z``: one sample moves a memory by at most
    lambda x this; ``on_s`` / ``off_s``: how long p_no_fault must stay below the threshold to
    raise an episode, and above ``off_threshold`` to end it; transients (speed or rack changing
    faster than ``speed_rate`` / ``rack_rate`` on a ``rate_window_s`` moving average) freeze the
    memories, and so does the ``hold_off_s`` after them and after every start or gap (a step
    of more than ``gap_factor`` sampling periods, or a stretch without valid speed and rack);
    ``reset_s`` / ``reset_band``: when the fast memory of a channel has been inside
    ``reset_band`` of its healthy spread for ``reset_s`` while the slow one still alarms, the
    slow memory forgets (a cleared fault must not be held for minutes); ``change_*``: while
    the engine stays within ``change_radius`` fade scales of one operating point, the slow
    memory after ``change_settle_s`` there is its reference, and a departure from it counts
    as evidence too, against the noise only and ``change_allowance`` of the model error (the
    model's error at one point does not change: a soft fault that appears during steady
    running stands out of it long before it stands out of the model error; only the noise
    spreads it, so ``change_alarm_sigma`` of its spread fall on the threshold); the reference
    is formed only from rows where every memory is within ``change_quiet_sigma`` of its healthy
    spread (a fault present while it forms never becomes the baseline), and it is kept across
    a gap or a stop of at most ``episode_gap_s`` when the engine comes back to the same point;
    an episode in progress continues across a stretch without usable rows of at most
    ``episode_gap_s`` and ends at its last usable row beyond; ``noise_memory_s`` /
    ``noise_min_samples``: the live noise of each channel (:mod:`.noise`) is a mean over this
    much steady time, used once it has this many differences; ``period_s``: the
    sampling period (None: the median of the first steps of the series); ``white_slope``: the
    membership's slope on a channel whose memories' healthy spread is white noise, as a
    multiple of the knowledge base's ``slope``, falling to the knowledge base's own as the
    wander's share of the spread grows (:func:`.calibration.membership_slopes`; 1: the
    knowledge base's on every channel).
    """

    memories_s: tuple[float, float] = (20.0, 100.0)
    alarm_sigma: float = 4.0
    clip_z: float = 4.0
    on_s: float = 10.0
    off_s: float = 30.0
    off_threshold: float = 0.8
    rack_rate: float = 0.3             # %/s
    speed_rate: float = 3.0            # rpm/s
    rate_window_s: float = 10.0
    hold_off_s: float = 30.0
    gap_factor: float = 5.0
    reset_s: float = 10.0
    reset_band: float = 1.0
    change_settle_s: float = 300.0
    change_radius: float = 0.5
    change_allowance: float = 0.25
    change_alarm_sigma: float = 3.0
    change_quiet_sigma: float = 3.5
    episode_gap_s: float = 600.0
    noise_memory_s: float = 3600.0
    noise_min_samples: int = 120
    period_s: float | None = None
    white_slope: float = 2.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            vals = v if isinstance(v, tuple) else (v,)
            if f.name == "period_s" and v is None:
                continue
            for x in vals:
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not x == x \
                        or x in (float("inf"), float("-inf")) or x < 0:
                    raise InputError(f"MonitorSettings.{f.name}: expected a finite number >= 0, "
                                     f"got {v!r}")
        for name in POSITIVE:
            if not getattr(self, name) > 0:
                raise InputError(f"MonitorSettings.{name}: expected a number > 0 (a spread or "
                                 f"a scale divides by it), got {getattr(self, name)!r}")
        if len(self.memories_s) != 2 or not 0 < self.memories_s[0] < self.memories_s[1]:
            raise InputError("MonitorSettings.memories_s: expected (fast, slow) with "
                             f"0 < fast < slow, got {self.memories_s!r}")
        if not 0.0 < self.off_threshold < 1.0:
            raise InputError(f"MonitorSettings.off_threshold: expected a number in (0, 1), got "
                             f"{self.off_threshold!r}")
        if self.period_s is not None and self.period_s <= 0:
            raise InputError(f"MonitorSettings.period_s: expected a positive number, got "
                             f"{self.period_s!r}")

    def to_dict(self) -> dict[str, Any]:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MonitorSettings:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise InputError(f"monitor settings: unknown key(s) {', '.join(sorted(unknown))}")
        values: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v)
                                  for k, v in d.items()}
        return cls(**values)                # each value checked by __post_init__
