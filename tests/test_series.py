"""CSV bad inputs of interfaces.md §6: clear errors or documented degraded results."""

from __future__ import annotations

import re

import numpy as np
import pytest

from fdi_expert.errors import InputError
from fdi_expert.io.series import read_series


def csv(tmp_path, text, name="s.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_reads_channels_and_time(tmp_path):
    s = read_series(csv(tmp_path, "time,engine_speed,rack_position\n0,1500,70\n1,1501,\n"))
    assert s.time.tolist() == [0.0, 1.0]
    assert np.isnan(s.channels["rack_position"][1])


def test_iso_time(tmp_path):
    s = read_series(csv(tmp_path, "time,engine_speed\n2026-01-01T00:00:00Z,1\n2026-01-01T00:00:02Z,2\n"))
    assert s.time.tolist() == [0.0, 2.0]


@pytest.mark.parametrize(("text", "match"), [
    ("", r"empty file"),
    ("time;engine_speed\n0;1500\n", r"uses ';' as separator"),
    ("time,engine_speed\n0,fast\n", r"s\.csv:2: column engine_speed: 'fast' is not a number"),
    ("time,engine_speed\n", r"no data rows"),
    ("time,engine_speed,engine_speed\n0,1,2\n", r"duplicate column"),
], ids=["empty", "semicolon", "not-a-number", "header-only", "duplicate-column"])
def test_bad_csv(tmp_path, text, match):
    with pytest.raises(InputError, match=match):
        read_series(csv(tmp_path, text))


def test_missing_time_column_degrades_with_warning(tmp_path):
    s = read_series(csv(tmp_path, "engine_speed,rack_position\n1500,70\n1500,71\n"))
    assert s.time.tolist() == [0.0, 1.0]
    assert any("no 'time' column" in w for w in s.warnings)


def test_unknown_columns_ignored_and_reported(tmp_path):
    s = read_series(csv(tmp_path, "time,engine_speed,oil_temp\n0,1500,80\n"))
    assert "oil_temp" not in s.channels
    assert any("oil_temp" in w for w in s.warnings)


def test_non_monotonic_time(tmp_path):
    p = csv(tmp_path, "time,engine_speed\n0,1\n2,1\n1,1\n")
    assert not read_series(p).time_monotonic
    with pytest.raises(InputError, match=r"\.csv:4: time 1 does not increase"):
        read_series(p, require_monotonic=True)


def test_nan_cells_are_unmeasured_and_infinity_is_an_error_naming_the_line(tmp_path):
    s = read_series(csv(tmp_path, "time,engine_speed\n0,NaN\n1,\n2,1e308\n"))
    assert np.isnan(s.channels["engine_speed"][:2]).all()
    assert s.channels["engine_speed"][2] == 1e308
    for cell, shown in (("inf", "inf"), ("-inf", "-inf"), ("1e309", "inf"), ("-Infinity", "-inf")):
        p = csv(tmp_path, f"time,engine_speed\n0,1500\n1,1500\n2,{cell}\n")
        with pytest.raises(InputError, match=rf"s\.csv:4: column engine_speed: {shown} is not a "
                                             r"measurement \(an infinite value"):
            read_series(p)
    from fdi_expert.io.parquet import read_parquet_series, write_parquet
    write_parquet(tmp_path / "s.parquet", {"time": np.arange(3.0),
                                           "engine_speed": np.array([1500.0, np.nan, -np.inf])})
    with pytest.raises(InputError, match=r"s\.parquet:3: column engine_speed: -inf is not a "
                                         r"measurement"):
        read_parquet_series(tmp_path / "s.parquet")


def test_a_status_column_is_the_sources_error_mask(tmp_path):
    """What 'fdi-expert j1939 decode' writes for a J1939 error indicator: a <channel>_status
    column, 'error' on those rows (the value is then not a measurement, whatever the cell)."""
    s = read_series(csv(tmp_path, "time,rack_position,rack_position_status\n0,70,\n"
                                  "1,,error\n2,101.6,error\n3,71,\n"))
    assert s.errors["rack_position"].tolist() == [False, True, True, False]
    assert np.isnan(s.channels["rack_position"][1:3]).all()
    assert not s.warnings                                # a status column is not unknown
    with pytest.raises(InputError, match=r"s\.csv:3: column rack_position_status: 'broken' is "
                                         r"not a status; expected 'error' \(the source reported "
                                         r"an error\) or an empty cell"):
        read_series(csv(tmp_path, "time,rack_position,rack_position_status\n0,70,\n"
                                  "1,70,broken\n"))


def test_a_status_column_survives_parquet(tmp_path):
    from fdi_expert.io.parquet import read_parquet_series, write_series
    p = tmp_path / "s.parquet"
    write_series(p, {"time": np.arange(3.0), "rack_position": np.array([70.0, np.nan, 71.0]),
                     "rack_position_status": np.array(["", "error", ""], dtype=object)})
    s = read_parquet_series(p)
    assert s.errors["rack_position"].tolist() == [False, True, False] and not s.warnings


def test_a_pandas_index_column_is_named_in_the_warning(tmp_path):
    """A CSV written by DataFrame.to_csv() starts with a blank-named index column: the warning
    used to name it with nothing."""
    s = read_series(csv(tmp_path, ",time,engine_speed\n0,0,1500\n1,1,1500\n"))
    assert s.warnings == (f"{tmp_path / 's.csv'}: ignored column(s) not in the channel table: "
                          "column 1 (no name: a pandas index?) (known: engine_speed, "
                          "rack_position, engine_power, fuel_filter_inlet_pressure, "
                          "pump_inlet_pressure, exhaust_temp_cyl1..6, "
                          "turbine_inlet_temp_flywheel, turbine_inlet_temp_gear, "
                          "charge_air_pressure, charge_air_temp)",)


def test_a_row_with_too_few_fields_is_refused_as_on_a_pipe(tmp_path):
    """pandas fills a short row as not measured: a file took it while a pipe refused it."""
    from fdi_expert.io.series import LineParser
    text = "time,engine_speed,rack_position\n0,1500,70\n\n1,1500\n2,1500,70\n"
    with pytest.raises(InputError) as from_file:
        read_series(csv(tmp_path, text))
    parser = LineParser(text.splitlines()[0], source=str(tmp_path / "s.csv"))
    with pytest.raises(InputError) as from_pipe:
        parser.parse(text.splitlines()[1:])
    assert str(from_file.value) == str(from_pipe.value) == (
        f"{tmp_path / 's.csv'}:4: 2 field(s); expected 3 (time,engine_speed,rack_position)")
    ok = read_series(csv(tmp_path, 'time,engine_speed,rack_position\n0,1500,\n"1",1500,70\n'))
    assert ok.time.tolist() == [0.0, 1.0] and np.isnan(ok.channels["rack_position"][0])



def _short_row_by_lines(text: str, want: int) -> tuple[int, int] | None:
    """The reference for the file reader's short-row check: each line on its own, (file line,
    fields) of the first non-blank line with fewer than ``want`` fields."""
    import csv as csvmod
    for i, raw in enumerate(text.encode("utf-8").split(b"\n")[1:], start=2):   # as readline
        if not raw.strip():
            continue
        got = (len(next(csvmod.reader([raw.decode("utf-8")]))) if b'"' in raw
               else raw.count(b",") + 1)
        if got < want:
            return i, got
    return None


@pytest.mark.parametrize("seed", range(6))
def test_the_short_row_found_over_the_chunks_bytes_is_the_one_line_by_line(tmp_path, seed):
    """The short-row check counts the commas of a whole chunk at once; the line it names, and
    the fields it counts, are those of a check line by line, for any chunk length, with blank
    lines, quoted commas, CRLF and whitespace-only lines."""
    from fdi_expert.io.series import _check_header, _FieldCounts
    rng = np.random.default_rng(seed)
    lines = []
    for _ in range(int(rng.integers(20, 60))):
        k = rng.random()
        if k < 0.08:
            lines.append(str(rng.choice(["", " ", "\t", " \r"])))
        elif k < 0.15:
            lines.append('"1",1500,"70"')
        elif k < 0.2:
            lines.append('1,"1,500"')                       # two fields: a comma inside quotes
        else:
            lines.append(f"{len(lines)},1500,70")
    if seed % 2:                                           # a short row somewhere, or none
        lines[int(rng.integers(0, len(lines)))] = "7,1500"
    end = "\r\n" if seed % 3 == 0 else "\n"
    text = end.join(["time,engine_speed,rack_position", *lines]) + end
    p = tmp_path / "s.csv"
    p.write_bytes(text.encode("utf-8"))
    want = _short_row_by_lines(text, 3)
    header = _check_header(text.split(end)[0], str(p))
    n = len(lines)
    for chunk in (1, 3, 7, 64):
        with _FieldCounts(p, header) as counts:
            if want is None:
                for _ in range(0, n + 2, chunk):      # beyond the end: no line, no error
                    counts.check(chunk)
                continue
            with pytest.raises(InputError) as err:
                for _ in range(0, n + 2, chunk):
                    counts.check(chunk)
        assert str(err.value) == (f"{p}:{want[0]}: {want[1]} field(s); expected 3 "
                                  "(time,engine_speed,rack_position)")


def test_text_columns_are_written_as_their_text(tmp_path):
    """The writer's text columns: None an empty cell, anything not a string its str, a comma,
    quote or newline quoted (read back the same)."""
    import pandas as pd

    from fdi_expert.io.series import write_csv
    p = tmp_path / "o.csv"
    write_csv(p, {"time": np.array([0.0, 1.0, 2.0]),
                  "a": np.array(["x", None, "y"], dtype=object),
                  "b": np.array([1, "q", None], dtype=object),
                  "c": np.array(['say "hi", then', "two\nlines", ""], dtype=object)})
    assert p.read_text().startswith('time,a,b,c\n0,"x","1","say ""hi"", then"\n')
    back = pd.read_csv(p, keep_default_na=False, dtype=str)
    assert back["a"].tolist() == ["x", "", "y"]
    assert back["b"].tolist() == ["1", "q", ""]
    assert back["c"].tolist() == ['say "hi", then', "two\nlines", ""]
    plain = tmp_path / "plain.csv"
    write_csv(plain, {"time": np.array([0.0]), "a": np.array(["x"], dtype=object)})
    assert plain.read_text() == "time,a\n0,x\n"


@pytest.mark.parametrize("chunk_rows", [2, 3, 1000])
def test_rows_repeating_the_one_before_are_dropped_across_chunks_in_one_warning(tmp_path,
                                                                              chunk_rows):
    """``drop_repeats`` (what identify reads with): a row equal to the one before it (time,
    readings, empty cells and error flags alike) is dropped, across the chunks of the reader
    too, and one warning counts them with the line of the first; a row at the same time with
    another reading stays, and is then a time that does not increase."""
    from fdi_expert.io.series import CsvReader, concat_series, repeats_warning
    p = tmp_path / "s.csv"
    p.write_text("time,engine_speed,rack_position,engine_power_status\n"
                 "0,1500,70,\n1,1501,,\n1,1501,,\n2,1502,71,\n3,1503,71,error\n3,1503,71,error\n"
                 "3,1503,71,error\n4,1504,72,\n4,1504,72,\n5,1505,72,\n", encoding="utf-8")
    reader = CsvReader(p, chunk_rows=chunk_rows, require_monotonic=True)
    reader.converter.drop_repeats = True
    s = repeats_warning(concat_series(list(reader), reader.source), reader.converter)
    assert s.time.tolist() == [0, 1, 2, 3, 4, 5]
    assert np.isnan(s.channels["rack_position"][1]) and s.errors["engine_power"].tolist() == [
        False, False, False, True, False, False]
    (w,) = [w for w in s.warnings if "repeating" in w]
    assert w.startswith(f"{p}:4: 4 row(s) repeating an earlier row (the same time and "
                        "readings"), w
    assert read_series(p, require_monotonic=True, drop_repeats=True).time.tolist() == [
        0, 1, 2, 3, 4, 5]
    p.write_text("time,engine_speed\n0,1500\n1,1501\n1,1502\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"s\.csv:4: time 1 does not increase"):
        read_series(p, require_monotonic=True, drop_repeats=True)


@pytest.mark.parametrize("chunk_rows", [3, 7, 1000])
def test_a_repeated_block_of_rows_is_dropped_and_a_changed_row_in_it_is_refused(tmp_path,
                                                                                chunk_rows):
    """Two exports pasted one after the other with rows in common (an overlap of several rows,
    empty cells and error flags among them): the repeated block is dropped, within a chunk or
    across chunks, with one warning on its first line; the rows are those of the file without
    the overlap. A row of the block that differs from the row first read at its time is a time
    that does not increase, on its own line."""
    from fdi_expert.io.series import CsvReader, concat_series, repeats_warning
    head = "time,engine_speed,rack_position,engine_power_status\n"
    rows = [f"{t},{1500 + t},{'' if t == 3 else 70 + t % 3},{'error' if t == 4 else ''}\n"
            for t in range(12)]
    p = tmp_path / "s.csv"
    p.write_text(head + "".join(rows[:9] + rows[2:9] + rows[9:]), encoding="utf-8")
    reader = CsvReader(p, chunk_rows=chunk_rows, require_monotonic=True)
    reader.converter.drop_repeats = True
    s = repeats_warning(concat_series(list(reader), reader.source), reader.converter)
    assert s.time.tolist() == list(range(12))
    assert np.isnan(s.channels["rack_position"][3]) and s.errors["engine_power"][4]
    (w,) = [w for w in s.warnings if "repeating" in w]
    assert w.startswith(f"{p}:11: 7 row(s) repeating an earlier row"), w   # line 11: time 2
    changed = rows[:9] + rows[2:5] + ["5,1599,71,\n"] + rows[6:9] + rows[9:]
    p.write_text(head + "".join(changed), encoding="utf-8")
    with pytest.raises(InputError, match=r"s\.csv:14: time 5 does not increase"):
        read_series(p, require_monotonic=True, drop_repeats=True)


@pytest.mark.parametrize("chunk_rows", [2, 3, 1000])
def test_rows_without_a_time_that_repeat_an_earlier_row_are_dropped(tmp_path, chunk_rows):
    """Without a time column (a logbook's independent samples), a row whose readings all equal
    an earlier row's is the same sample written twice (a logbook pasted twice): dropped, within
    a chunk and across the reader's chunks (a file of more than one chunk was refused as
    'malformed' on pandas 3, review helper-31), with one warning that says so; rows that
    differ in one reading stay."""
    from fdi_expert.io.series import CsvReader, concat_series, repeats_warning
    p = tmp_path / "log.csv"
    body = "".join(f"{1400 + 10 * i},{60 + i},{150 + i}\n" for i in range(5))
    p.write_text("engine_speed,rack_position,engine_power\n" + body + body
                 + "1400,60,151\n", encoding="utf-8")
    reader = CsvReader(p, chunk_rows=chunk_rows)
    reader.converter.drop_repeats = True
    s = repeats_warning(concat_series(list(reader), reader.source), reader.converter)
    assert s.channels["engine_speed"].tolist() == [1400, 1410, 1420, 1430, 1440, 1400]
    (w,) = [w for w in s.warnings if "repeating" in w]
    assert w.startswith(f"{p}:7: 5 row(s) repeating an earlier row's readings exactly (no time "
                        "column"), w
    assert read_series(p, drop_repeats=True).channels["engine_speed"].size == 6


@pytest.mark.parametrize("cell", ["garbage", "01/03/2026 00:08:20"])
def test_a_bad_cell_in_an_iso_time_column_is_named_on_its_own_line(tmp_path, cell):
    """Not the first row's good ISO time: the cell that is not one, on its line."""
    rows = [f"2026-03-01T00:{k // 60:02d}:{k % 60:02d}+00:00,1500" for k in range(6)]
    rows[3] = f"{cell},1500"
    p = csv(tmp_path, "time,engine_speed\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=rf"\.csv:5: column time: '{re.escape(cell)}' is "
                                         "neither seconds nor an ISO 8601 time"):
        read_series(p)


@pytest.mark.parametrize("chunk_rows", [1, 2, 3, 1000])
@pytest.mark.parametrize("first", ["seconds", "iso"])
def test_seconds_and_iso_times_in_one_column_are_mixed_formats_named_at_the_first_change(
        tmp_path, chunk_rows, first):
    """A column that changes from seconds to ISO 8601 times (or back) part-way is refused as
    mixed formats on the line of the first cell in the other format, naming the line of the
    first format, whether the change falls inside a chunk of the reader or between two; not
    "neither seconds nor ISO" on the first line, and never read on from a new origin."""
    from fdi_expert.io.series import CsvReader, concat_series
    sec = [f"{k}" for k in range(6)]
    iso = [f"2026-03-01T00:00:{k:02d}Z" for k in range(6)]
    a, b = (sec, iso) if first == "seconds" else (iso, sec)
    cells = a[:4] + b[4:]
    p = csv(tmp_path, "time,engine_speed\n" + "".join(f"{c},1500\n" for c in cells))
    name = {"seconds": "seconds", "iso": "an ISO 8601 time"}
    other = "iso" if first == "seconds" else "seconds"
    want = (rf"\.csv:6: column time: mixed formats: '{re.escape(cells[4])}' is {name[other]}, "
            rf"line 2 has {name[first]} \('{re.escape(cells[0])}'\); expected one format")
    with pytest.raises(InputError, match=want):
        reader = CsvReader(p, chunk_rows=chunk_rows, require_monotonic=True)
        concat_series(list(reader), reader.source)
    with pytest.raises(InputError, match=want):
        read_series(p)


def test_a_bad_cell_in_a_seconds_time_column_is_named_on_its_own_line(tmp_path):
    p = csv(tmp_path, "time,engine_speed\n0,1500\n1,1500\nx,1500\n3,1500\n")
    with pytest.raises(InputError, match=r"\.csv:4: column time: 'x' is neither seconds"):
        read_series(p)


def test_a_tab_separated_file_and_headers_with_units_or_capitals_are_named(tmp_path):
    """A tab-separated file is an error that says so; a header whose names carry a unit or
    capitals ('engine_speed [rpm]', 'ENGINE_POWER') names the channel each looks like: an
    error when no column is the channel table's, else in the ignored-columns warning."""
    p = csv(tmp_path, "time\tengine_speed\n0\t1500\n")
    with pytest.raises(InputError, match=r"s\.csv:1: the header uses a tab as separator"):
        read_series(p)
    p = csv(tmp_path, "time,ENGINE_SPEED,Rack Position (%)\n0,1500,70\n")
    with pytest.raises(InputError, match=r"s\.csv:1: no column of the channel table; "
                       r"'ENGINE_SPEED' looks like engine_speed, 'Rack Position \(%\)' looks "
                       r"like rack_position \(name the columns"):
        read_series(p)
    p = csv(tmp_path, "time,engine_speed [rpm],rack_position\n0,1500,70\n")
    (w,) = [w for w in read_series(p).warnings if "ignored" in w]
    assert "'engine_speed [rpm]' looks like engine_speed" in w, w


def test_time_errors_quote_the_time_as_written(tmp_path):
    """A clock set back at the end of summer time: the ISO times as the file wrote them, not
    seconds from the first row; Unix milliseconds get the hint they are milliseconds."""
    p = csv(tmp_path, "time,engine_speed\n2026-10-25T02:59:59,1500\n2026-10-25T02:00:00,1500\n")
    with pytest.raises(InputError, match=r"s\.csv:3: time 2026-10-25T02:00:00 does not increase "
                                         r"\(previous 2026-10-25T02:59:59\)"):
        read_series(p, require_monotonic=True)
    p = csv(tmp_path, "time,engine_speed\n1770000000000,1500\n1770000001000,1500\n")
    with pytest.raises(InputError, match=r"s\.csv:2: time 1\.77e\+12: beyond \+-1e\+11 s; "
                                         r"expected seconds \(milliseconds since 1970\?"):
        read_series(p, require_monotonic=True)


def test_the_truth_column_simulate_writes_is_not_warned_of_as_an_ignored_column(tmp_path):
    """``fdi-expert simulate --truth`` adds ``true_fault``; the readers (CSV and Parquet) leave
    it out without the "ignored column(s) not in the channel table" warning another unknown
    column gets."""
    from fdi_expert.io.parquet import write_parquet
    p = csv(tmp_path, "time,engine_speed,true_fault,oil\n0,1500,none,1\n1,1500,F3,1\n")
    (w,) = [w for w in read_series(p).warnings if "ignored column" in w]
    assert "oil" in w and "true_fault" not in w
    q = tmp_path / "s.parquet"
    write_parquet(q, {"time": np.array([0.0, 1.0]), "engine_speed": np.array([1500.0, 1500.0]),
                      "true_fault": np.array(["none", "F3"], dtype=object)})
    assert not [w for w in read_series(q).warnings if "ignored column" in w]


@pytest.mark.parametrize("chunk_rows", [7, 1000])
def test_whole_seconds_of_four_digits_are_seconds_not_years(tmp_path, chunk_rows):
    """pandas reads a four-digit number as an ISO 8601 year: whole seconds from 995 s with a
    typo on one line are a bad cell on that line, not "mixed formats" at 1000 s; seconds of
    four digits with one ISO cell among them are mixed formats, not years."""
    from fdi_expert.io.series import CsvReader, concat_series
    rows = [f"{995 + k},1500" for k in range(20)]
    rows[14] = "1009x,1500"
    p = csv(tmp_path, "time,engine_speed\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"\.csv:16: column time: '1009x' is neither seconds"):
        reader = CsvReader(p, chunk_rows=chunk_rows, require_monotonic=True)
        concat_series(list(reader), reader.source)
    rows = [f"{1000 + k},1500" for k in range(20)]
    rows[12] = "2026-03-01T00:00:12Z,1500"
    p = csv(tmp_path, "time,engine_speed\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"\.csv:14: column time: mixed formats: "
                                         r"'2026-03-01T00:00:12Z' is an ISO 8601 time, line 2 "
                                         r"has seconds \('1000'\)"):
        reader = CsvReader(p, chunk_rows=chunk_rows, require_monotonic=True)
        concat_series(list(reader), reader.source)


@pytest.mark.parametrize("values", [
    ["a", None, "b"], [None, None], ["x", 1.5, None], ["x", float("nan")], [b"by", "s"], [],
    ["fault", "normal", "fault"]])
def test_text_columns_are_written_as_str_gives_them(tmp_path, values):
    """The writers' text columns (CSV: None as an empty cell; Parquet: None as a null), at once
    for str and None, element by element otherwise: the same as their definition, and a
    Parquet file (dictionary-encoded text only) reads back with the same values."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fdi_expert.io.parquet import ParquetAppender
    from fdi_expert.io.series import text_array
    a = np.array(values, dtype=object)
    assert text_array(a, nulls=True).to_pylist() == [
        None if v is None else str(v) for v in values]
    assert text_array(a, nulls=False).to_pylist() == [
        "" if v is None else str(v) for v in values]
    assert text_array(np.array(["u", "v"]), nulls=True).type == pa.string()
    p = tmp_path / "r.parquet"
    w = ParquetAppender(p)
    cols = {"time": np.arange(float(len(values))), "note": a,
            "p_F1": np.linspace(0.0, 1.0, len(values))}
    w.write(cols)
    w.write(cols)
    w.close()
    back = pq.read_table(p)
    assert back.column("note").to_pylist() == 2 * [None if v is None else str(v) for v in values]
    assert back.column("p_F1").to_pylist() == 2 * cols["p_F1"].tolist()


@pytest.mark.parametrize(("rows", "where"), [
    # 'n/a' in engine_power at line 4, '---' in rack_position (a column to its left) at line 6:
    # a file named line 6 (the first bad cell of the leftmost bad column), a pipe line 4
    ({4: ("70", "n/a"), 6: ("---", "190")}, r":4: column engine_power: 'n/a' is not a number"),
    # on one line, the leftmost column
    ({5: ("---", "n/a")}, r":5: column rack_position: '---' is not a number"),
    # a time going back at line 3 comes before a bad number at line 6
    ({3: ("70", "191", "0"), 6: ("---", "190")}, r":3: time 0 does not increase"),
    # an infinite value counts as a bad cell too
    ({5: ("70", "inf"), 7: ("---", "190")}, r":5: column engine_power: inf "),
    # an infinite value above a text cell of its own column: the cell found first is named
    # (its column's own error named the text cell below it: review helper-34)
    ({3: ("70", "inf"), 5: ("xx", "190"), 7: ("70", "abc")}, r":3: column engine_power: inf "),
], ids=["lines", "columns", "time-first", "inf", "inf-above-text"])
def test_the_first_bad_cell_in_file_order_is_named_from_a_file_and_a_pipe(
        tmp_path, run_cli, rows, where):
    """Docs promise the same errors from a file as from a pipe; a file named the first bad
    cell of the first bad column (trial 32, E). Now both name the first bad cell in file
    order: the lowest line, then the leftmost column."""
    lines = ["time,engine_speed,rack_position,engine_power"]
    for n in range(2, 40):
        rack, power, *t = rows.get(n, ("70", "190"))
        lines.append(f"{t[0] if t else n - 2},1500,{rack},{power}")
    src = csv(tmp_path, "\n".join(lines) + "\n", name="order.csv")
    with pytest.raises(InputError, match=r"order\.csv" + where):
        read_series(src, require_monotonic=True)           # as the monitor reads it
    code, _, err = run_cli("monitor", src, "--out", tmp_path / "r.csv", "--no-progress")
    assert code == 2 and re.search(r"order\.csv" + where, err), err
    assert not (tmp_path / "r.csv").exists()
    code, _, err = run_cli("monitor", "-", "--no-progress", input=src.read_text())
    assert code == 2 and re.search(r"<stdin>" + where, err), err
    code, _, err = run_cli("identify", src, "--out", tmp_path / "m.yaml")
    assert code == 2 and re.search(r"order\.csv" + where, err), err
