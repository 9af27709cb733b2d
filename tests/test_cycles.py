import pytest

from evopt import InputError, load_cycle_file, load_shipped, shipped_cycles

# samples and distances: evopt/data/cycles/README.md (trapezoid rule of the published traces)
SHIPPED = {
    "wltc_class3b": (1801, 23.266), "wltc_class3a": (1801, 23.194), "wltc_class2": (1801, 22.649),
    "wltc_class1": (1023, 8.098), "nedc": (1180, 11.013), "udds": (1370, 11.990), "hwfet": (766, 16.507),
}
# the GTR No. 15 checksums (sum of km/h values), same README
CHECKSUM_KMH = {"wltc_class3b": 83758.6, "wltc_class3a": 83496.9, "wltc_class2": 81536.9, "wltc_class1": 29151.2}


def test_all_shipped():
    assert sorted(SHIPPED) == shipped_cycles()


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_cycle(name):
    c = load_shipped(name)
    samples, distance = SHIPPED[name]
    assert c.n_samples == samples
    assert c.distance_km == pytest.approx(distance, abs=6e-4)
    assert c.source  # the source line is kept
    if name in CHECKSUM_KMH:
        assert (c.speed_ms * 3.6).sum() == pytest.approx(CHECKSUM_KMH[name], abs=0.05)


def test_user_csv_with_grade(tmp_path):
    f = tmp_path / "hill.csv"
    f.write_text("# my hill\ntime_s,speed_kmh,grade\n0,0,0.0\n1,36,0.05\n2,36,0.05\n")
    c = load_cycle_file(f)
    assert c.speed_ms[1] == pytest.approx(10.0, rel=1e-12)
    assert c.grade.tolist() == [0.0, 0.05, 0.05]
    assert c.distance_km == pytest.approx((5 + 10) / 1000, rel=1e-12)  # trapezoid by hand


def test_repeated_cycle_distance():
    c = load_shipped("udds")
    assert c.repeated(3).distance_km == pytest.approx(3 * c.distance_km, rel=1e-12)


BAD = {
    "missing_column": ("time_s,speed\n0,0\n1,1\n", "speed_kmh"),
    "misnamed_column": ("time,speed_kmh\n0,0\n1,1\n", "time_s"),
    "one_sample": ("time_s,speed_kmh\n0,0\n", "at least 2 samples"),
    "nan": ("time_s,speed_kmh\n0,0\n1,nan\n", "must be finite"),
    "negative_speed": ("time_s,speed_kmh\n0,0\n1,-3\n", "negative speed"),
    "time_not_increasing": ("time_s,speed_kmh\n0,0\n1,1\n1,2\n", "strictly increase"),
    "unparseable": ("time_s,speed_kmh\n0,0\n1,fast\n", "not a number"),
    "empty": ("", "empty"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_cycle_rejected(tmp_path, case):
    text, expected = BAD[case]
    f = tmp_path / f"{case}.csv"
    f.write_text(text)
    with pytest.raises(InputError) as err:
        load_cycle_file(f)
    assert expected in str(err.value)
    assert str(f) in str(err.value)
    assert "\n" not in str(err.value)


def test_speed_in_mps_equals_speed_in_kmh(tmp_path):
    from evopt import load_cycle

    (tmp_path / "kmh.csv").write_text("time_s,speed_kmh\n0,0\n1,36\n2,72\n3,0\n")
    (tmp_path / "mps.csv").write_text("time_s,speed_mps\n0,0\n1,10\n2,20\n3,0\n")
    a, b = load_cycle(tmp_path / "kmh.csv"), load_cycle(tmp_path / "mps.csv")
    assert b.speed_ms.tolist() == [0.0, 10.0, 20.0, 0.0]
    assert a.speed_ms == pytest.approx(b.speed_ms, rel=1e-15)
    assert b.distance_km == pytest.approx(0.03, rel=1e-12)  # trapezoid: 5 + 15 + 10 m


def test_elevation_gives_the_grade_of_each_interval(tmp_path):
    from evopt import load_cycle

    # intervals of 5, 10 and 10 m (trapezoid) rising 0.5, 1 and -1 m: slopes 0.1, 0.1, -0.1;
    # each sample takes the slope of the interval that ends there, the first the first interval's
    (tmp_path / "hill.csv").write_text("time_s,speed_mps,elevation_m\n0,0,100\n1,10,100.5\n2,10,101.5\n3,10,100.5\n")
    c = load_cycle(tmp_path / "hill.csv")
    assert c.grade.tolist() == pytest.approx([0.1, 0.1, 0.1, -0.1], rel=1e-12)


def test_load_cycle_by_name_and_a_unit_it_does_not_read(tmp_path):
    from evopt import InputError, load_cycle

    assert load_cycle("udds").n_samples == 1370  # evopt/data/cycles/README.md
    with pytest.raises(InputError, match="did you mean 'udds'"):
        load_cycle("udd")
    (tmp_path / "mph.csv").write_text("time_s,speed_mph\n0,0\n1,10\n")
    with pytest.raises(InputError, match=r"speed_mph: a speed in a unit evopt does not read: give speed_kmh \(km/h\) or speed_mps"):
        load_cycle(tmp_path / "mph.csv")
