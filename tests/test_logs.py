"""The log reader: format, units, missing samples, timing, located one-line errors."""

import os
import threading

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen.errors import DataError
from rfsea_gen.logs import MAX_LOG_BYTES, Log, log_for, parse_log, read_log

from harness import DERIVE

UNITS = {"tau_m": "N*m", "theta_m": "rad", "x_s": "m"}
NEEDED = ("tau_m", "theta_m", "x_s")


def text(rows, header="t,tau_m,theta_m,x_s", units=None):
    lines = [header] + ([units] if units is not None else []) + rows
    return "\n".join(lines) + "\n"


def samples(n=5, ts=1e-3, extra=""):
    return [f"{k * ts!r},{0.01 * k},{0.001 * k},{1e-5 * k}{extra}" for k in range(n)]


def error(body, **kw):
    with pytest.raises(DataError) as info:
        parse_log(body, "log.csv", **kw)
    message = str(info.value)
    assert "\n" not in message
    return info.value


def test_a_log_with_units_extra_columns_and_missing_samples():
    rows = samples(4, extra=",1.5")
    rows[1] = "0.001,,nan,1e-5,"               # empty and "nan": missing samples
    log = parse_log(text(rows, "t,tau_m,theta_m,x_s,F_load", "s,N*m,rad,m,N"), "log.csv",
                    needed=NEEDED, sample_time=1e-3, units=UNITS)
    assert isinstance(log, Log) and len(log) == 4
    assert list(log.columns) == ["tau_m", "theta_m", "x_s", "F_load"]
    assert log.units == {"t": "s", "tau_m": "N*m", "theta_m": "rad", "x_s": "m", "F_load": "N"}
    np.testing.assert_array_equal(log.t, [0, 0.001, 0.002, 0.003])
    assert np.isnan(log.column("tau_m")[1]) and np.isnan(log.column("theta_m")[1])
    assert np.isnan(log.column("F_load")[1]) and log.column("F_load")[0] == 1.5
    assert log.column("t") is log.t
    assert log.sample_time == pytest.approx(1e-3) and log.jitter < 1e-9
    with pytest.raises(DataError, match=r"no column G \(the log has t, tau_m, theta_m, "
                                        r"x_s, F_load\)"):
        log.column("G")


def test_no_unit_row_means_none_given_and_a_bom_is_ignored():
    log = parse_log("\ufeff" + text(samples()), needed=NEEDED, units=UNITS)
    assert log.units == dict.fromkeys(["t", *NEEDED], "")
    assert len(log) == 5


def test_unit_row_detection_keeps_a_data_row_with_one_bad_cell_a_data_row():
    err = error(text(["0,0.1,abc,0", "0.001,0.1,0,0"]))
    assert err.key == "row 2, column theta_m" and "not a number: 'abc'" in err.message
    # "1" is the dimensionless unit, and an empty unit cell gives no unit
    log = parse_log(text(samples(), units="s,,1,m"), units=UNITS)
    assert log.units["tau_m"] == "" and log.units["theta_m"] == "1"


@pytest.mark.parametrize("unit", ["kg*m^2/s^2", "J", "N*m"])
def test_a_unit_of_the_topologys_dimension_is_accepted_without_scaling(unit):
    log = parse_log(text(samples(), units=f"s,{unit},rad,m"), units=UNITS)
    assert log.units["tau_m"] == unit
    assert log.column("tau_m")[1] == 0.01          # SI already: no scale applied


@pytest.mark.parametrize("units, factors", [
    ("s,N*m,rad,mm", {"x_s": 1e-3}),
    ("s,mN*m,deg,m", {"tau_m": 1e-3, "theta_m": np.pi / 180}),
    ("ms,N*m,rad,um", {"t": 1e-3, "x_s": 1e-6}),
])
def test_a_column_in_a_scaled_unit_is_converted_to_si(units, factors):
    si = parse_log(text(samples()), units=UNITS)
    log = parse_log(text(samples(), units=units), units=UNITS)
    assert log.factors == pytest.approx(factors)
    for name in ("t", *NEEDED):
        np.testing.assert_allclose(log.column(name), si.column(name) * factors.get(name, 1.0),
                                   rtol=1e-15)
    assert log.units == dict(zip(["t", *NEEDED], units.split(",")))


@pytest.mark.parametrize("units, key, words", [
    ("s,N*m,rad,mmm", "row 2, column x_s", "unit 'mmm' is not accepted"),
    ("s,N*m,degC,m", "row 2, column theta_m", "unit 'degC' is not accepted"),
    ("s,N,rad,m", "row 2, column tau_m", "unit 'N' has dimension N, the topology's tau_m "
                                         "is in N*m"),
    ("s,N*m,rad,mN", "row 2, column x_s", "unit 'mN' has dimension N, the "
                                          "topology's x_s is in m"),
    ("m,N*m,rad,m", "row 2, column t", "unit 'm' has dimension m, the topology's t is in s"),
])
def test_a_unit_of_another_dimension_or_unknown_is_refused(units, key, words):
    err = error(text(samples(), units=units), units=UNITS)
    assert err.key == key and words in err.message


def test_units_of_columns_the_topology_does_not_know_are_kept_unchecked():
    log = parse_log(text(samples(extra=",1"), "t,tau_m,theta_m,x_s,F_load", "s,N*m,rad,m,kN"),
                    units=UNITS)
    assert log.units["F_load"] == "kN"


@pytest.mark.parametrize("rows, key, words", [
    (["0,1,2,3", "0.001,1,x,3"], "row 3, column theta_m", "not a number: 'x'"),
    (["0,1,2,3", "0.001,1,inf,3"], "row 3, column theta_m", "not finite: 'inf'"),
    (["0,1,2,3", ",1,2,3"], "row 3, column t", "not a number: ''"),      # t is never missing
    (["0,1,2,3", "nan,1,2,3"], "row 3, column t", "not finite: 'nan'"),
    (["0,1,2,3", "0.001,1,2"], "row 3", "has 3 fields, the header 4"),
    (["0,1,2,3", "0.001,1,2,3", "0.001,1,2,3"], "row 4, column t",
     "times must increase strictly (got 0.001 after 0.001)"),
    (["0,1,2,3", "0.001,1,2,3", "0.0005,1,2,3"], "row 4, column t", "got 0.0005 after 0.001"),
    (["0,1,2,3"], "file", "needs at least two samples, has 1"),
    ([], "file", "no data rows after the header"),
])
def test_bad_rows_are_located_at_their_row_and_column(rows, key, words):
    err = error(text(rows))
    assert err.key == key and words in err.message


def test_the_row_number_counts_the_unit_row_and_blank_lines():
    err = error(text(["0,1,2,3", "", "0.001,1,?,3"], units="s,N*m,rad,m"))
    assert err.key == "row 5, column theta_m"


@pytest.mark.parametrize("body, key, words", [
    ("", "header", "the file is empty"),
    ("tau_m,theta_m,x_s\n0,0,0\n", "header", "missing column t (the log has tau_m, "
                                              "theta_m, x_s)"),
    ("t,tau_m,theta_m\n0,0,0\n", "header", "missing column x_s (the log has t, tau_m, "
                                           "theta_m)"),
    ("t,x_s,x_s\n", "column 'x_s'", "appears twice"),
    ("t,,x_s\n", "header", "column 2 has no name"),
])
def test_bad_headers_are_refused(body, key, words):
    err = error(body, needed=NEEDED)
    assert err.key == key and words in err.message


def test_csv_syntax_errors_are_located_at_their_row():
    err = error(text(["0,0,0,0", "0.001,0,0," + "1" * 200_000]))
    assert err.key == "row 3" and "CSV syntax error: field larger than field limit" in str(err)


def test_a_sample_time_off_by_more_than_one_percent_is_refused_stating_both():
    parse_log(text(samples(ts=1.009e-3)), sample_time=1e-3)
    err = error(text(samples(ts=2e-3)), sample_time=1e-3)
    assert err.key == "column t"
    assert "0.002 s" in err.message and "0.001 s" in err.message


def test_the_sample_time_is_the_median_step_and_jitter_the_worst_step():
    t = [0.0, 0.001, 0.002, 0.0032, 0.004, 0.005]
    log = parse_log(text([f"{v},0,0,0" for v in t]))
    assert log.sample_time == pytest.approx(1e-3)
    assert log.jitter == pytest.approx(0.2)


def test_log_for_needs_the_topologys_inputs_and_measurements_at_its_sample_time(tmp_path):
    act = rfsea_gen.load(DERIVE / "fsea.toml")
    path = tmp_path / "log.csv"
    path.write_text(text(samples(extra=",2"), "t,tau_m,theta_m,x_s,F_ext", "s,N*m,rad,m,N"))
    log = log_for(act, path)
    assert log.path == str(path) and list(log.columns)[:3] == list(NEEDED)
    path.write_text(text(samples(), "t,tau_m,theta_m"))
    with pytest.raises(DataError, match="missing column x_s"):
        log_for(act, path)
    path.write_text(text(samples(extra=",2"), "t,tau_m,theta_m,x_s,F_ext", "s,N*m,rad,m,m"))
    with pytest.raises(DataError, match="row 2, column F_ext: unit 'm' has dimension m"):
        log_for(act, path)               # a reference named after an input: checked too
    path.write_text(text(samples(ts=5e-4)))
    with pytest.raises(DataError, match="0.0005 s but the topology's is 0.001 s"):
        log_for(act, path)


def test_files_that_cannot_be_read_are_refused(tmp_path):
    with pytest.raises(DataError, match="cannot read"):
        read_log(tmp_path / "missing.csv")
    with pytest.raises(DataError, match="not a regular file"):
        read_log(tmp_path)
    bad = tmp_path / "latin1.csv"
    bad.write_bytes(text(samples()).encode() + b"\xe9\n")
    with pytest.raises(DataError, match="not UTF-8"):
        read_log(bad)
    big = tmp_path / "big.csv"
    with open(big, "wb") as f:
        f.truncate(MAX_LOG_BYTES + 1)
    with pytest.raises(DataError, match=f"larger than {MAX_LOG_BYTES} bytes"):
        read_log(big)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "log.csv"
    os.mkfifo(fifo)
    outcome = {}

    def attempt():
        try:
            read_log(fifo)
        except DataError as err:
            outcome["error"] = err

    reader = threading.Thread(target=attempt, daemon=True)
    reader.start()
    reader.join(5)
    if reader.is_alive():  # unblock the thread before failing
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("read_log blocked on a FIFO")
    assert "not a regular file" in str(outcome["error"])
