"""The SAE J1939 adapter: logs and a live (virtual) bus decode to channel rows in edge units.

Every log here is written by the test from :func:`encode_frames` of known values, with the real
file formats (candump -l text, python-can's ASCWriter and BLFWriter), at the rates a marine
engine controller sends them, interleaved, with a few ms of jitter.
"""

from __future__ import annotations

import itertools
import math
import re
import threading
import time
import uuid
import warnings

import can
import numpy as np
import pytest

from fdi_expert import validation
from fdi_expert.errors import InputError
from fdi_expert.io import j1939 as J
from fdi_expert.io.series import read_series, write_csv
from fdi_expert.validation import CODE, reason_codes

T0 = 1_670_000_000.0
SECONDS = 6
MARKER = (T0, 0x18FF0000, bytes(8))   # a proprietary PGN (0xFF00): not decoded, starts the log

# PGN -> (period s, phase s within the second, channels it carries)
SCHEDULE = {
    61444: (0.02, 0.005, ("engine_speed",)),
    65170: (0.1, 0.03, ("rack_position", "engine_power")),
    65263: (0.5, 0.2, ("pump_inlet_pressure",)),
    65270: (0.5, 0.3, ("charge_air_pressure", "charge_air_temp")),
    65276: (1.0, 0.45, ("fuel_filter_inlet_pressure",)),
    65187: (1.0, 0.55, tuple(f"exhaust_temp_cyl{k}" for k in range(1, 5))),
    65186: (1.0, 0.6, ("exhaust_temp_cyl5", "exhaust_temp_cyl6")),
    65176: (1.0, 0.65, ("turbine_inlet_temp_flywheel", "turbine_inlet_temp_gear")),
}

# half a bit of each SPN, in edge units
TOL = {"engine_speed": 0.0625, "rack_position": 0.2, "engine_power": 0.25,
       "pump_inlet_pressure": 0.02, "fuel_filter_inlet_pressure": 0.02 + 0.01,
       **{f"exhaust_temp_cyl{k}": 0.015625 for k in range(1, 7)},
       "turbine_inlet_temp_flywheel": 0.015625, "turbine_inlet_temp_gear": 0.015625,
       "charge_air_pressure": 0.01, "charge_air_temp": 0.5}


def values(second: int) -> dict[str, float]:
    """The engine state during second ``second`` of the log (constant within the second)."""
    s = float(second)
    return {
        "engine_speed": 1500.0 + 7.3 * s, "rack_position": 61.0 + 0.9 * s,
        "engine_power": 412.3 + 3.1 * s, "pump_inlet_pressure": 4.13 + 0.05 * s,
        "fuel_filter_inlet_pressure": 4.71 + 0.04 * s,
        **{f"exhaust_temp_cyl{k}": 452.37 + 4.1 * k + 1.7 * s for k in range(1, 7)},
        "turbine_inlet_temp_flywheel": 521.11 + s, "turbine_inlet_temp_gear": 517.9 - s,
        "charge_air_pressure": 2.23 + 0.02 * s, "charge_air_temp": 47.0 + s,
    }


def engine_frames(seconds: int = SECONDS, *, seed: int = 1939,
                  source_address: int = 0x00) -> list[tuple[float, int, bytes]]:
    """Frames of ``seconds`` seconds at mixed rates with up to 3 ms of jitter, time-ordered."""
    rng = np.random.default_rng(seed)
    frames: list[tuple[float, int, bytes]] = []
    for second in range(seconds):
        v = values(second)
        for pgn, (period, phase, channels) in SCHEDULE.items():
            for n in range(round(1.0 / period)):
                t = T0 + second + phase + n * period + rng.uniform(-0.003, 0.003)
                row = {ch: v[ch] for ch in channels}
                if pgn == 65276:          # SPN 95 = fuel filter inlet - pump inlet
                    row["pump_inlet_pressure"] = v["pump_inlet_pressure"]
                frames += [f for f in J.encode_frames([(t, row)], source_address=source_address)
                           if J.pgn_of(f[1]) == pgn]
    frames.sort(key=lambda f: f[0])
    return frames


def assert_rows_match_values(time_s: np.ndarray, columns: dict[str, np.ndarray], *,
                             t0: float = T0) -> None:
    """Row k stands at t0 + k and holds the values of second k - 1."""
    assert time_s.dtype == np.float64
    np.testing.assert_allclose(time_s, t0 + np.arange(1, SECONDS + 1), rtol=0, atol=1e-6)
    for i in range(SECONDS):
        expect = values(i)
        for ch in J.CHANNEL_IDS:
            got = columns[ch][i]
            assert abs(got - expect[ch]) <= TOL[ch] + 1e-9, (i, ch, got, expect[ch])


def write_candump(path, frames) -> None:
    with open(path, "w", encoding="ascii") as fh:
        for t, arbitration_id, data in frames:
            fh.write(f"({t:.6f}) can0 {arbitration_id:08X}#{data.hex().upper()}\n")


def messages(frames) -> list[can.Message]:
    return [can.Message(timestamp=t, arbitration_id=i, data=d, is_extended_id=True, channel=0)
            for t, i, d in frames]


def rows_equal(a, b) -> bool:
    if len(a) != len(b):
        return False
    for (ta, ra, sa), (tb, rb, sb) in zip(a, b):
        if ta != tb or ra.keys() != rb.keys() or sa != sb:
            return False
        if any(not (ra[k] == rb[k] or (math.isnan(ra[k]) and math.isnan(rb[k]))) for k in ra):
            return False
    return True


# -- the database -----------------------------------------------------------------------------

def test_the_shipped_database_carries_each_channel_spn_with_its_j1939_layout():
    db = J.load_database()
    spn = {s.spn: (m, s) for m in db.messages for s in m.signals}
    assert set(spn) == set(J.CHANNEL_SPN.values()) | {J.FILTER_DP_SPN}
    for ch, n in J.CHANNEL_SPN.items():
        assert J.SIGNAL_CHANNEL[spn[n][1].name] == ch
    layout = {n: (J.pgn_of(m.frame_id), s.start, s.length, s.scale, s.offset, s.unit)
              for n, (m, s) in spn.items()}
    assert layout[190] == (61444, 24, 16, 0.125, 0, "rpm")
    assert layout[1210] == (65170, 24, 8, 0.4, 0, "%")
    assert layout[1242] == (65170, 48, 16, 0.5, 0, "kW")
    assert layout[94] == (65263, 0, 8, 4, 0, "kPa")
    assert layout[95] == (65276, 16, 8, 2, 0, "kPa")
    assert layout[102] == (65270, 8, 8, 2, 0, "kPa")
    assert layout[105] == (65270, 16, 8, 1, -40, "degC")
    for n in (*range(1137, 1143), 1180, 1181):
        assert layout[n][2:] == (16, 0.03125, -273, "degC")
    assert layout[1137][:2] == (65187, 0) and layout[1140][:2] == (65187, 48)
    assert layout[1141][:2] == (65186, 0) and layout[1142][:2] == (65186, 16)
    assert layout[1180][:2] == (65176, 0) and layout[1181][:2] == (65176, 16)
    assert all(m.is_extended_frame and m.protocol == "j1939" for m in db.messages)
    text = J.DBC_PATH.read_text(encoding="ascii")
    assert "J1939DA" in text and "OlegShishlyannikov/canscope" in text


def test_importing_the_adapter_does_not_import_cantools_or_python_can():
    import subprocess
    import sys
    code = ("import sys, fdi_expert, fdi_expert.io.j1939; "
            "print(sorted(m for m in ('can', 'cantools') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert out.strip() == "[]"


# -- logs -------------------------------------------------------------------------------------

def test_a_candump_log_decodes_to_the_encoded_values_in_edge_units_at_1_s_rows(tmp_path):
    frames = engine_frames()
    path = tmp_path / "engine.log"
    write_candump(path, [MARKER, *frames])
    assert path.read_text().splitlines()[1].startswith(f"({frames[0][0]:.6f}) can0 18F00400#")
    out = J.decode_log(path)
    assert set(out) == {"time", *J.CHANNEL_IDS}
    assert_rows_match_values(out["time"], out)
    # the frames of the log, read back, are the frames written
    back = list(J.read_log(path))
    assert [(i, d) for _, i, d in back[1:]] == [(i, d) for _, i, d in frames]
    np.testing.assert_allclose([t for t, _, _ in back[1:]], [t for t, _, _ in frames], atol=1e-6)


@pytest.mark.parametrize("suffix", [".asc", ".blf"])
def test_vector_asc_and_blf_logs_decode_to_the_encoded_values(tmp_path, suffix):
    path = tmp_path / f"engine{suffix}"
    writer = can.ASCWriter(str(path)) if suffix == ".asc" else can.BLFWriter(str(path))
    for msg in messages([MARKER, *engine_frames()]):
        writer.on_message_received(msg)
    writer.stop()
    out = J.decode_log(path)
    # ASC times are absolute too, from the date of the file's header (they used to start
    # from 0, and the rows then straddled the seconds: the last one held half a period)
    assert_rows_match_values(out["time"], out)
    assert set(out) == {"time", *J.CHANNEL_IDS}


def test_decoded_values_pass_validation_and_go_through_the_series_csv(tmp_path):
    path = tmp_path / "engine.log"
    write_candump(path, engine_frames())
    out = J.decode_log(path)
    codes = reason_codes({ch: out[ch] for ch in J.CHANNEL_IDS}, running=np.ones(SECONDS, bool))
    assert all(not c.any() for c in codes.values()), codes
    write_csv(tmp_path / "engine.csv", out)
    series = read_series(tmp_path / "engine.csv")
    np.testing.assert_allclose(series.channels["exhaust_temp_cyl3"], out["exhaust_temp_cyl3"],
                               rtol=1e-6)


# -- J1939 ranges -----------------------------------------------------------------------------

def _frame(pgn: int, data: bytes, t: float = T0 + 0.5, sa: int = 0x00) -> tuple[float, int, bytes]:
    return (t, (6 << 26) | (pgn << 8) | sa, data)


def _one_row(frames):
    rows = list(J.decode_frames(frames))
    assert len(rows) == 1
    return rows[0][1]


def test_not_available_bytes_are_unobserved_and_error_bytes_carry_the_error_status():
    frames = [
        _frame(61444, bytes.fromhex("ffffffffffffffff")),              # speed: not available
        _frame(65187, bytes.fromhex("00fe" "fffe" "ffff" "fbfd")),     # error, error, NA, reserved
        _frame(65186, bytes.fromhex("00ff" "20c8" "ffffffff")),        # NA (0xFF00), 0xC820
        _frame(65263, bytes.fromhex("feffffffffffffff")),              # SPN 94: error
        _frame(65170, bytes.fromhex("ffffffffffff" "00fe")),           # power: error
        _frame(65176, bytes.fromhex("80fe" "ffff" "ffffffff")),        # error 0xFE80, NA
    ]
    (t, row, status), = list(J.decode_frames(frames))
    errors = {ch for ch, st in status.items() if st == "error"}
    assert errors == {"exhaust_temp_cyl1", "exhaust_temp_cyl2", "pump_inlet_pressure",
                      "engine_power", "turbine_inlet_temp_flywheel"}
    assert all(math.isnan(row[ch]) for ch in errors)        # an error is never a value
    assert status["engine_speed"] == "na" and math.isnan(row["engine_speed"])
    assert status["exhaust_temp_cyl3"] == "na" and status["exhaust_temp_cyl4"] == "reserved"
    assert status["exhaust_temp_cyl5"] == "na" and math.isnan(row["exhaust_temp_cyl5"])
    assert status["exhaust_temp_cyl6"] == "ok"
    assert row["exhaust_temp_cyl6"] == 0xC820 * 0.03125 - 273          # 1328.0 °C: a value
    assert status["turbine_inlet_temp_gear"] == "na"
    assert status["fuel_filter_inlet_pressure"] == "missing"           # SPN 95 never sent
    assert status["charge_air_temp"] == "missing"
    # validation gets the values only: no J1939 code of its own; 1328 °C is out of range
    codes = reason_codes({ch: np.array([v]) for ch, v in row.items()}, running=np.ones(1, bool))
    assert codes["exhaust_temp_cyl6"][0] == CODE["range"]
    assert {ch for ch, c in codes.items() if c[0]} == {"exhaust_temp_cyl6"}


@pytest.mark.parametrize("channel", [c for c in J.CHANNEL_IDS
                                     if c != "fuel_filter_inlet_pressure"])
def test_every_channel_has_its_status_from_the_raw_bits(channel):
    msg, p = J._codec().by_key[channel]

    def frame(code: int) -> tuple[float, int, bytes]:
        raw = {q.signal: (1 << q.bits) - 1 for q in msg.params}
        raw[p.signal] = code << (p.bits - 8)
        return _frame(msg.pgn, bytes(msg.message.encode(raw, scaling=False, padding=True,
                                                         strict=False)))

    for code, status in ((0xFF, "na"), (0xFB, "reserved"), (0xFE, "error")):
        with warnings.catch_warnings():
            warnings.simplefilter("error")                   # no warning: the DBC decides
            (_, row, st), = list(J.decode_frames([frame(code)]))
        assert math.isnan(row[channel]) and st[channel] == status, (code, row[channel])
    (_, row, st), = list(J.decode_frames([frame(0x10)]))
    assert st[channel] == "ok" and math.isfinite(row[channel])


def test_the_filter_inlet_pressure_needs_both_spns_and_an_error_of_either_is_its_error():
    pip_ok, pip_na, pip_err = (bytes([v]) + b"\xff" * 7 for v in (105, 0xFF, 0xFE))
    dp_ok, dp_na, dp_err = (b"\xff\xff" + bytes([v]) + b"\xff" * 5 for v in (20, 0xFF, 0xFE))
    ok = _one_row([_frame(65263, pip_ok), _frame(65276, dp_ok)])
    assert ok["fuel_filter_inlet_pressure"] == pytest.approx(4.2 + 0.4)
    for pip, dp, want in ((pip_na, dp_ok, "na"), (pip_ok, dp_na, "na"), (pip_err, dp_na, "na"),
                          (pip_err, dp_ok, "error"), (pip_ok, dp_err, "error")):
        (_, row, st), = list(J.decode_frames([_frame(65263, pip), _frame(65276, dp)]))
        assert math.isnan(row["fuel_filter_inlet_pressure"])
        assert st["fuel_filter_inlet_pressure"] == want


def test_validation_knows_no_j1939_code_a_number_read_from_a_file_is_checked_physically():
    """What a J1939 code decodes to, given as a plain number (a snapshot, a CSV): 1774.97 °C
    and 8191.875 rpm are out of range; 101.6 % (SPN 1210's 0xFE) is a plausible rack reading,
    which only the decoder's status can call an error."""
    codes = reason_codes({"exhaust_temp_cyl1": np.array([1774.97, 1759.0]),
                          "engine_speed": np.array([8191.875, 8128.0]),
                          "rack_position": np.array([101.6, 102.0])}, running=np.ones(2, bool))
    assert codes["exhaust_temp_cyl1"].tolist() == [CODE["range"]] * 2
    assert codes["engine_speed"].tolist() == [CODE["range"]] * 2
    assert codes["rack_position"].tolist() == [0, 0]
    assert "j1939_not_available" not in validation.REASONS
    assert not [n for n in vars(validation) if "J1939" in n]


def test_encoding_a_nan_sends_not_available():
    (t, arbitration_id, data), = J.encode_frames(
        [(1.0, {"exhaust_temp_cyl1": math.nan, "exhaust_temp_cyl2": 480.0})],
        source_address=0x17, priority=None)
    assert arbitration_id == 0x1CFEA317                  # EPT1 at its default priority 7
    assert data[:2] == b"\xff\xff" and data[4:] == b"\xff" * 4
    assert int.from_bytes(data[2:4], "little") == round((480.0 + 273) / 0.03125)


# -- rows -------------------------------------------------------------------------------------

def test_rows_stream_from_an_infinite_generator():
    def forever():
        for n in itertools.count():
            yield from J.encode_frames([(T0 + 0.01 * n, {"engine_speed": 1000.0 + n})])
    rows = list(itertools.islice(J.decode_frames(forever()), 3))
    assert [r.time for r in rows] == [T0, T0 + 1.0, T0 + 2.0]
    assert [r.values["engine_speed"] for r in rows] == [1000.0, 1100.0, 1200.0]


def test_values_are_held_for_max_age_and_a_silent_period_is_a_gap():
    frames = J.encode_frames([(T0 + 0.5, {"exhaust_temp_cyl1": 450.0})])
    frames += J.encode_frames([(T0 + s + 0.1, {"engine_speed": 1500.0}) for s in range(6)])
    frames += J.encode_frames([(T0 + 20.1, {"engine_speed": 1600.0})])
    frames.sort(key=lambda f: f[0])
    rows = list(J.decode_frames(frames))
    assert [r.time - T0 for r in rows] == [1, 2, 3, 4, 5, 6, 21]
    temps = [r.values["exhaust_temp_cyl1"] for r in rows]
    assert temps[:3] == [450.0] * 3                     # ages 0.5, 1.5, 2.5 s <= 3 s
    assert all(math.isnan(v) for v in temps[3:])        # 3.5 s and older
    assert [r.status["exhaust_temp_cyl1"] for r in rows] == ["ok"] * 3 + ["missing"] * 4
    assert all(math.isnan(r.values["charge_air_temp"]) for r in rows)   # never sent
    assert rows[-1].values["engine_speed"] == 1600.0


def test_row_times_at_a_decimal_period_are_written_as_decimals(tmp_path, run_cli):
    """--period 0.1 wrote 1670000000.1000001 (k * 0.1 in binary)."""
    frames = J.encode_frames([(T0 + 0.02 * n + 0.01, {"engine_speed": 1500.0})
                              for n in range(100)])
    path = tmp_path / "fast.log"
    write_candump(path, frames)
    code, _, err = run_cli("j1939", "decode", path, "--out", tmp_path / "s.csv", "--period", "0.1")
    assert code == 0, err
    times = [ln.split(",", 1)[0] for ln in (tmp_path / "s.csv").read_text().splitlines()[1:]]
    assert times[:3] == ["1670000000.1", "1670000000.2", "1670000000.3"], times[:3]
    assert all(len(t.partition(".")[2]) <= 1 for t in times), times


def test_a_last_row_whose_period_the_log_does_not_cover_is_dropped():
    """A log cut 0.3 s into a second: the 1 Hz PGNs of that second never came, so its row
    would hold their older values as if they were of that period."""
    frames = engine_frames(seconds=SECONDS + 1)
    cut = [f for f in frames if f[0] < T0 + SECONDS + 0.3]
    rows = list(J.decode_frames(cut))
    assert [r.time - T0 for r in rows] == list(range(1, SECONDS + 1))
    whole = list(J.decode_frames(frames))
    assert rows_equal(rows, whole[:SECONDS]) and len(whole) == SECONDS + 1


def two_engines(seconds: int = 3) -> list[tuple[float, int, bytes]]:
    """Engine A (source address 0x00) sends speed only; engine B (0x01) everything: a source
    address chosen per PGN took A's speed and B's boost and temperatures."""
    a = [f for f in engine_frames(seconds, seed=1) if J.pgn_of(f[1]) == 61444]
    b = engine_frames(seconds, seed=2, source_address=0x01)
    first = J.encode_frames([(T0, {"engine_speed": 1500.0})])        # A is heard first
    return first + sorted(a + b, key=lambda f: f[0])


def test_one_source_address_for_every_pgn_a_second_one_dropped_with_one_warning():
    frames = two_engines()
    with pytest.warns(J.J1939Warning) as caught:
        rows = list(J.decode_frames(frames))
    ours = [str(w.message) for w in caught if issubclass(w.category, J.J1939Warning)]
    assert len(ours) == 1, ours                          # one warning per address, one line
    assert re.fullmatch(r"source addresses 0x00 and 0x01 both send J1939 parameters of the "
                        r"channel table \(PGN \d+ \w+ from 0x01\): two ECUs on one bus; "
                        r"keeping 0x00, the first seen, for every PGN \(choose with "
                        r"--source-address, or source_address=\)", ours[0]), ours[0]
    assert all(r.status["charge_air_temp"] == "missing" for r in rows)   # none of B's
    assert all(r.status["engine_speed"] == "ok" for r in rows)
    rows = list(J.decode_frames(frames, source_address=0x01))
    assert all(r.status[ch] == "ok" for r in rows for ch in J.CHANNEL_IDS)


def test_a_log_of_two_engines_is_refused_unless_the_source_address_is_given(tmp_path, run_cli):
    path = tmp_path / "two.log"
    write_candump(path, two_engines())
    with pytest.raises(InputError, match=r"two\.log: source addresses 0x00 and 0x01 both send "
                                         r".* two ECUs on one bus, whose signals would mix; "
                                         r"give the source address of the engine to decode "
                                         r"\(--source-address"):
        J.decode_log(path)
    code, out, err = run_cli("j1939", "decode", path, "--out", tmp_path / "s.csv")
    assert code == 2 and err.count("\n") == 1 and "--source-address" in err, err
    assert not (tmp_path / "s.csv").exists()
    code, out, err = run_cli("j1939", "decode", path, "--out", tmp_path / "s.csv",
                             "--source-address", "0x01")
    assert code == 0 and "warning" not in err, err
    assert read_series(tmp_path / "s.csv").channels["charge_air_temp"].size == 3
    code, out, err = run_cli("j1939", "decode", path, "--out", tmp_path / "s.csv",
                             "--source-address", "0xZZ")
    assert code == 2 and "--source-address: expected a J1939 source address, 0..255 or " \
        "0x00..0xFF, got '0xZZ'" in err, err


# -- the live bus -----------------------------------------------------------------------------

def test_iter_bus_on_a_virtual_bus_yields_the_rows_of_decode_frames():
    frames = engine_frames(seconds=4)
    expected = list(J.decode_frames(frames))
    channel = f"fdi-j1939-{uuid.uuid4().hex}"
    ready = threading.Event()
    rows: list = []
    deadline = time.monotonic() + 8.0
    def stop():
        return len(rows) >= len(expected) or time.monotonic() > deadline
    errors: list[BaseException] = []

    def listen():
        try:
            for row in J.iter_bus(f"virtual:{channel}", stop=stop, ready=ready,
                                  idle_flush_s=0.3, poll_s=0.02):
                rows.append(row)
        except BaseException as exc:    # surfaced in the main thread
            errors.append(exc)

    listener = threading.Thread(target=listen, daemon=True)
    listener.start()
    assert ready.wait(5.0), errors
    with can.Bus(interface="virtual", channel=channel, preserve_timestamps=True) as sender:
        for msg in messages(frames):
            sender.send(msg)
    listener.join(10.0)
    assert not listener.is_alive() and not errors, errors
    assert rows_equal(rows, expected), (len(rows), len(expected))


def test_iter_bus_names_the_interface_it_cannot_open():
    with pytest.raises(InputError, match=r"nosuchbus:can0: cannot open CAN interface "
                                         r"'nosuchbus' on channel 'can0'"):
        next(J.iter_bus("nosuchbus:can0"))
    with pytest.raises(InputError, match=r"channel_spec: 'can0' is not 'interface:channel'"):
        next(J.iter_bus("can0"))


# -- bad input --------------------------------------------------------------------------------

def test_a_missing_log_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match=r"missing\.log: no such file"):
        J.decode_log(tmp_path / "missing.log")


def test_an_unknown_suffix_lists_the_formats(tmp_path):
    path = tmp_path / "engine.txt"
    path.write_text("(0.0) can0 0CF00400#FFFFFF00FAFFFFFF\n")
    with pytest.raises(InputError, match=r"engine\.txt: unknown log format '\.txt'; expected "
                                         r"\.log \(candump -l\), \.asc \(Vector ASC\), \.blf"):
        J.decode_log(path)


def test_a_garbage_candump_line_names_the_file_and_line(tmp_path):
    path = tmp_path / "engine.log"
    frames = engine_frames(seconds=1)[:2]
    write_candump(path, frames)
    with open(path, "a", encoding="ascii") as fh:
        fh.write("\n(1670000000.9) can0 0CF00400#FFFFFF00FAFF\nthis is not candump\n")
    with pytest.raises(InputError, match=r"engine\.log:5: 'this is not candump' is not a log "
                                         r"line; expected '\(timestamp\) interface ID#DATA'"):
        J.decode_log(path)


def test_an_empty_log_and_a_log_without_known_pgn_are_input_errors(tmp_path):
    empty = tmp_path / "empty.log"
    empty.write_text("")
    with pytest.raises(InputError, match=r"empty\.log: empty log, no extended CAN frame"):
        J.decode_log(empty)
    other = tmp_path / "other.log"
    write_candump(other, [MARKER, (T0 + 1, 0x18FECA00, bytes(8))])
    with pytest.raises(InputError, match=r"other\.log: none of the 2 frames carries a known "
                                         r"J1939 PGN; expected one of 61444 EEC1"):
        J.decode_log(other)
    ecu = tmp_path / "ecu.log"
    write_candump(ecu, engine_frames(seconds=1))
    with pytest.raises(InputError, match=r"ecu\.log: no frame of a known PGN from source "
                                         r"address 0x03; the log has source address\(es\) 0x00"):
        J.decode_log(ecu, source_address=3)


def test_a_corrupt_blf_is_an_input_error(tmp_path):
    path = tmp_path / "engine.blf"
    path.write_bytes(b"LOGG" + bytes(60))
    with pytest.raises(InputError, match=r"engine\.blf: (not a readable Vector BLF file|cannot "
                                         r"parse the log)"):
        J.decode_log(path)


def test_a_truncated_blf_is_an_input_error(tmp_path):
    import random
    path = tmp_path / "engine.blf"
    writer = can.BLFWriter(str(path))
    rnd = random.Random(1)
    for i in range(5000):                      # enough frames for several compressed blocks
        writer.on_message_received(can.Message(
            timestamp=1.0 + i * 0.01, arbitration_id=0x0CF00400, is_extended_id=True,
            data=bytes(rnd.randrange(256) for _ in range(8))))
    writer.stop()
    whole = path.read_bytes()
    assert len(J.decode_log(path)["time"]) > 0
    cut = tmp_path / "cut.blf"
    cut.write_bytes(whole[:len(whole) // 2])
    with pytest.raises(InputError, match=rf"cut\.blf: truncated: {len(whole) // 2:,} bytes, its "
                                         rf"header says {len(whole):,}"):
        J.decode_log(cut)


def test_bad_arguments_are_input_errors():
    with pytest.raises(InputError, match=r"period_s: 0 is not a positive number of seconds"):
        list(J.decode_frames([], period_s=0))
    with pytest.raises(InputError, match=r"source_address: 300 is not a J1939 source address"):
        list(J.decode_frames([], source_address=300))
    with pytest.raises(InputError, match=r"frames:frame 0: 'junk' is not a \(time s, "
                                         r"arbitration id, data bytes\) tuple"):
        list(J.decode_frames(["junk"]))
    with pytest.raises(InputError, match=r"rows:row 0: engine_speed = 9000 rpm is outside SPN "
                                         r"190's range 0\.\.8031\.88 rpm"):
        J.encode_frames([(0.0, {"engine_speed": 9000.0})])
    with pytest.raises(InputError, match=r"rows:row 0: unknown channel\(s\) oil_pressure"):
        J.encode_frames([(0.0, {"oil_pressure": 3.0})])
    with pytest.raises(InputError, match=r"rows:row 0: fuel_filter_inlet_pressure - "
                                         r"pump_inlet_pressure \(SPN 95\) = -1 bar is outside"):
        J.encode_frames([(0.0, {"pump_inlet_pressure": 4.0,
                                "fuel_filter_inlet_pressure": 3.0})])


# -- monitor --can ------------------------------------------------------------------------------

def _wait_for_listener(channel: str, timeout_s: float = 10.0) -> None:
    """Until the CLI has opened its virtual bus (python-can keeps the open channels here)."""
    from can.interfaces import virtual
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with virtual.channels_lock:
            if virtual.channels.get(channel):
                return
        time.sleep(0.01)
    raise AssertionError(f"monitor --can never opened virtual:{channel}")


def _monitor_bus(frames, args, capsys) -> tuple[int, str]:
    """`monitor --can virtual:...` in a thread, fed ``frames``: (exit status, stderr)."""
    from fdi_expert import cli
    channel = f"fdi-monitor-{uuid.uuid4().hex}"
    codes: list[int] = []
    errors: list[BaseException] = []

    def listen():
        try:
            codes.append(cli.main(["monitor", "--can", f"virtual:{channel}",
                                   *map(str, args)]))
        except BaseException as exc:    # surfaced in the main thread
            errors.append(exc)

    listener = threading.Thread(target=listen, daemon=True)
    capsys.readouterr()
    listener.start()
    _wait_for_listener(channel)
    with can.Bus(interface="virtual", channel=channel, preserve_timestamps=True) as sender:
        for msg in messages(frames):
            sender.send(msg)
    listener.join(120.0)
    assert not listener.is_alive() and not errors, errors
    return codes[0], capsys.readouterr().err


def with_error(frames, pgn: int, byte: int, seconds: range) -> list[tuple[float, int, bytes]]:
    """The frames with the 2-byte parameter at ``byte`` of PGN ``pgn`` sent as the J1939 error
    indicator (0xFE00) during ``seconds`` (from T0)."""
    out = []
    for t, i, d in frames:
        if J.pgn_of(i) == pgn and int(t - T0) in seconds:
            d = d[:byte] + b"\x00\xfe" + d[byte + 2:]
        out.append((t, i, d))
    return out


def test_monitor_on_a_virtual_bus_gives_the_rows_of_monitor_on_the_decoded_log(model, tmp_path,
                                                                               capsys):
    """The paper's bench test (clogged filter, then a leak) sent on python-can's virtual
    bus as J1939 frames, cylinder 3's thermocouple sending the error indicator for 10 s:
    `monitor --can` writes exactly the rows of `j1939 decode` then `monitor` on the same
    frames written to a candump log, the error a sensor problem on both paths (the decoded
    series carries it in an exhaust_temp_cyl3_status column)."""
    from fdi_expert import cli
    from fdi_expert.channels import PAPER_SENSORS
    from fdi_expert.model.simulate import load_scenario, simulate
    from fdi_expert.resources import shipped

    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    n = len(run["time"])                # clog and leak, soft and rough (3800 s)
    frames = []
    for k in range(n):
        row = {ch: float(run[ch][k]) for ch in PAPER_SENSORS}
        frames += J.encode_frames([(T0 + k + 0.25, row)])
    frames.sort(key=lambda f: f[0])
    frames = with_error(frames, 65187, 4, range(600, 610))        # EPT1 bytes 5-6: cylinder 3
    log, decoded = tmp_path / "bench.log", tmp_path / "decoded.csv"
    write_candump(log, frames)
    assert cli.main(["j1939", "decode", str(log), "--out", str(decoded)]) == 0
    series = read_series(decoded)
    assert series.errors["exhaust_temp_cyl3"].sum() == 10 and list(series.errors) == [
        "exhaust_temp_cyl3"]
    assert np.isnan(series.channels["exhaust_temp_cyl3"][series.errors["exhaust_temp_cyl3"]]).all()
    from_log = tmp_path / "from-log.csv"
    capsys.readouterr()
    assert cli.main(["monitor", str(decoded), "--out", str(from_log), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "exhaust_temp_cyl3: 10 row(s) the J1939 'error' indicator" in err, err
    assert cli.main(["monitor", str(decoded), "--out", str(from_log), "--no-progress",
                     "--fail-on", "sensor"]) == 1

    from_bus = tmp_path / "from-bus.csv"
    code, err = _monitor_bus(frames, ["--out", from_bus, "--idle-exit", "1.5"], capsys)
    assert code == 0, err
    assert "exhaust_temp_cyl3: 10 row(s) the J1939 'error' indicator" in err
    bus_text, log_text = from_bus.read_text(), from_log.read_text()
    assert bus_text.count("\n") == n + 1            # a header and one row per second
    assert ",fault," in log_text                    # the faults are seen
    assert bus_text == log_text




def test_monitor_can_keeps_one_source_address_and_says_so_in_one_line(tmp_path, capsys):
    out = tmp_path / "r.csv"
    code, err = _monitor_bus(two_engines(), ["--out", out, "--idle-exit", "1"], capsys)
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if "source addresses" in ln]
    assert len(lines) == 1, err
    assert re.fullmatch(r"fdi-expert: warning: virtual:\S+: source addresses 0x00 and 0x01 both "
                        r"send .* keeping 0x00, the first seen, for every PGN \(choose with "
                        r"--source-address, or source_address=\)", lines[0]), lines[0]
    code, err = _monitor_bus(two_engines(), ["--out", out, "--idle-exit", "1",
                                             "--source-address", "1"], capsys)
    assert code == 0 and "source addresses" not in err, err
    header, *rows = out.read_text().splitlines()
    assert len(rows) == 3


def test_a_silent_bus_is_an_error_and_leaves_no_file(tmp_path, capsys):
    """--idle-exit on a bus where nothing known was heard left a 0-byte --out and exit 0."""
    from fdi_expert import cli
    out, state = tmp_path / "r.csv", tmp_path / "s.json"
    channel = f"fdi-silent-{uuid.uuid4().hex}"
    code = cli.main(["monitor", "--can", f"virtual:{channel}", "--out", str(out), "--state",
                     str(state), "--idle-exit", "0.3"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert f"virtual:{channel}: no row: no frame of a J1939 parameter of the channel table was " \
        "heard in 0.3 s (--idle-exit)" in err, err
    assert not out.exists() and not state.exists()


def test_source_address_is_refused_without_can(tmp_path, capsys):
    from fdi_expert import cli
    assert cli.main(["monitor", "-", "--source-address", "0x00"]) == 2
    assert "--source-address applies to --can only" in capsys.readouterr().err


def test_idle_exit_is_refused_without_can(tmp_path, capsys):
    from fdi_expert import cli
    assert cli.main(["monitor", "-", "--idle-exit", "2"]) == 2
    assert "--idle-exit applies to --can only" in capsys.readouterr().err
