"""One sample's clip around the channel's recent level (:func:`fdi_expert.monitor.stages.clip`):
a lone outlier is held to the clip, a persistent step passes whole, in any chunks."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from fdi_expert import Monitor, load_diagnoser
from fdi_expert.channels import ESTIMATED
from fdi_expert.model.simulate import load_scenario, simulate
from fdi_expert.monitor.stages import CLIP_WINDOW, clip
from fdi_expert.resources import shipped

C = 3
LIM = 4.0          # clip_z 4, a unit spread and no wander: the clip is at 4


def _ctx():
    return SimpleNamespace(fast=np.ones(C), own_wander=np.zeros(C),
                           settings=SimpleNamespace(clip_z=LIM))


def _clip(z, upd=None, segments=None, recent=()):
    n = z.shape[0]
    upd = np.ones(n, dtype=bool) if upd is None else upd
    segments = [(0, n, False, 1.0)] if segments is None else segments
    return clip(_ctx(), z, np.ones((n, C)), np.ones((n, C)), upd, segments, list(recent))


def test_a_lone_outlier_is_held_to_the_clip_a_persistent_step_passes_whole():
    rng = np.random.default_rng(5)
    z = rng.normal(0.0, 1.0, (40, C))
    z[10, 0] = 30.0                                    # a lone outlier
    z[20:, 1] += 12.0                                  # a step that stays
    _tail, out = _clip(z)
    assert out[10, 0] == pytest.approx(max(np.median(z[6:11, 0]), 0.0) + LIM)
    assert out[10, 0] < 6.0
    # the step's first two samples are clipped around the level before it, from the third
    # (three of five samples at the new level) it passes as it is
    for r in (20, 21):
        assert out[r, 1] == pytest.approx(max(np.median(z[r - 4:r + 1, 1]), 0.0) + LIM)
        assert out[r, 1] < z[r, 1] - 4.0
    np.testing.assert_array_equal(out[22:, 1], z[22:, 1])
    # a z within the clip is never changed, whatever the level
    inside = np.abs(z) <= LIM
    np.testing.assert_array_equal(out[inside], z[inside])


def test_the_window_is_the_channels_samples_across_chunks_and_starts_again_at_a_restart():
    rng = np.random.default_rng(11)
    n = 60
    z = rng.normal(0.0, 1.0, (n, C))
    z[15:, :] += 10.0
    z[rng.random((n, C)) < 0.2] = np.nan               # rows without a sample of a channel
    upd = rng.random(n) > 0.1                          # rows that do not update the memories
    segments = [(0, 30, False, 1.0), (30, n, True, 1.0)]
    whole_tail, whole = _clip(z, upd, segments)
    parts, recent = [], ()
    for a, b in [(0, 1), (1, 2), (2, 9), (9, 30), (30, 31), (31, 45), (45, n)]:
        seg = [(max(s, a) - a, min(e, b) - a, r and s >= a, p) for s, e, r, p in segments
               if s < b and e > a]
        recent, out = _clip(z[a:b], upd[a:b], seg, recent)
        recent = json.loads(json.dumps([[None if np.isnan(v) else v for v in row]
                                        for row in recent]))
        recent = [[np.nan if v is None else v for v in row] for row in recent]
        parts.append(out)
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    np.testing.assert_array_equal(np.array(recent), np.array(whole_tail))
    # right after the restart the level is 0 again: the samples before it are no part of it
    first = 30 + int(np.flatnonzero(upd[30:] & np.isfinite(z[30:, 0]))[0])
    assert whole[first, 0] == pytest.approx(min(z[first, 0], LIM))
    assert len(whole_tail) == CLIP_WINDOW - 1


@pytest.fixture(scope="module")
def bench():
    dx = load_diagnoser()
    run = simulate(dx.model, load_scenario(shipped("scenarios/paper-bench.yaml"), dx.model))
    t = run["time"][:900]
    return dx, t, {ch: run[ch][:900] for ch in ("engine_speed", "rack_position", *ESTIMATED)}


def test_a_cylinder_dropping_twice_as_much_reads_twice_the_evidence(bench):
    """On the paper's bench (healthy before 950 s), one exhaust temperature reading 15 K and
    30 K low from 600 s: both are well beyond one sample's clip, and the evidence follows the
    size of the drop. Clipped around 0 the two read nearly alike."""
    dx, t, d = bench
    ch = "exhaust_temp_cyl2"
    got = []
    for drop in (15.0, 30.0):
        x = {k: v.copy() for k, v in d.items()}
        x[ch][t >= 600.0] -= drop
        res = Monitor(dx).run(t, x)
        j = list(res.channels).index(ch)
        got.append(float(np.nanmean(res.evidence[(res.time >= 750.0) & (res.time < 900.0), j])))
    assert got[0] < 0 and 1.7 < got[1] / got[0] < 2.3, got


def test_a_run_with_a_persistent_step_gives_the_whole_run_in_any_chunks(bench, chunked):
    dx, t, d = bench
    x = {k: v.copy() for k, v in d.items()}
    x["exhaust_temp_cyl2"][t >= 600.0] -= 30.0
    x["exhaust_temp_cyl4"][t == 700.0] = np.nan        # a channel's missing sample

    def check(state):
        assert len(state["clip_recent"]) == CLIP_WINDOW - 1
    whole, got = chunked(dx, t, x, [1, 599, 1, 2, 3, 50, 1000], check)
    assert got.status.tolist() == whole.status.tolist()
    np.testing.assert_allclose(got.evidence, whole.evidence, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.p_no_fault, whole.p_no_fault, rtol=0, atol=1e-12)


def test_the_clipped_z_is_monotone_between_the_level_and_zero_and_the_return_passes_whole():
    """Around a level of 30 (a step that has persisted), a z between 0 and the level is kept
    as it is, and beyond both ends it is clipped to the nearer one: the clipped z never falls
    as z rises (before, z = 3.9 was kept and 4.1 read as 26, -30 as 26), and the residual's
    return to 0 at a repair passes whole instead of being held at the level minus the clip."""
    base = np.full((8, C), 30.0)
    zs = np.linspace(-60.0, 60.0, 241)
    got = []
    for v in zs:
        z = base.copy()
        z[7, 0] = v
        got.append(_clip(z)[1][7, 0])
    got = np.array(got)
    assert np.all(np.diff(got) >= 0.0)
    np.testing.assert_allclose(got, np.clip(zs, -LIM, 30.0 + LIM))
    z = np.vstack([np.full((10, C), 30.0), np.zeros((5, C))])            # the repair
    np.testing.assert_array_equal(_clip(z)[1][10:, 0], 0.0)


def test_a_channel_back_after_a_gap_of_its_own_starts_its_window_again():
    """The paper bench's cylinder 2 without a reading from 650 to 800 s (its memories restart
    when it reads again) and one bad sample (-30 K) on its return: its evidence there does not
    depend on what it read before the gap (a -30 K offset from 600 to 650 s; before, it kept
    its window, and the bad sample passed whole around the old level: -6.35 against -3.76)."""
    dx = load_diagnoser()
    run = simulate(dx.model, load_scenario(shipped("scenarios/paper-bench.yaml"), dx.model))
    t = run["time"][:900]
    d = {ch: run[ch][:900] for ch in ("engine_speed", "rack_position", *ESTIMATED)}
    ch = "exhaust_temp_cyl2"
    ev = []
    for offset in (0.0, 30.0):
        x = {k: v.copy() for k, v in d.items()}
        x[ch][(t >= 600) & (t < 650)] -= offset
        x[ch][(t >= 650) & (t < 800)] = np.nan
        x[ch][t == 800.0] -= 30.0
        res = Monitor(dx).run(t, x)
        j = list(res.channels).index(ch)
        ev.append(res.evidence[(res.time >= 800) & (res.time <= 804), j])
    np.testing.assert_allclose(ev[1], ev[0], atol=0.05)


def test_a_slow_memory_left_behind_by_the_fast_one_is_told_from_one_that_agrees():
    """The slow memory restarts from the fast one where it holds a deviation the fast one has
    left (a fault removed): farther from healthy, on its own side, by more than alarm_sigma of
    the two spreads without the model error. Not while a fault lasts (they agree), grows (the
    fast one leads) or on the healthy side of the fast one, nor by less than that."""
    from fdi_expert.monitor.memories import _left_behind
    # a slow memory back at healthy while the fast one still reads the fault (the sides
    # apart) was taken for one left behind (review helper-31): the slow one must be farther
    xs = np.array([44.0, 10.0, 10.0, -30.0, 5.0, 3.0, np.nan, -0.001, 6.0])
    xf = np.array([2.0, 10.5, 20.0, -1.0, 7.0, 0.0, 0.0, 5.0, -0.5])
    left = _left_behind(xs, np.full(9, 0.5), xf, np.full(9, 1.0), alarm_sigma=4.0)
    assert left.tolist() == [True, False, False, True, False, False, False, False, True]
