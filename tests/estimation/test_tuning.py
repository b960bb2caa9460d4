"""The filter's default tuning follows the system: its preset, else its topology."""

from __future__ import annotations

import warnings

import pandas as pd

from kitewind.data_formats import load_system
from kitewind.estimation import estimate
from kitewind.estimation.tuning import PRESETS, Tuning, default_tuning


def test_a_preset_gets_its_own_tuning_by_system_or_name():
    for name in PRESETS:
        system = load_system(name)
        assert default_tuning(system) == PRESETS[name]
        assert default_tuning(name) == PRESETS[name]
    assert default_tuning("no-such-system") == Tuning()


def test_a_renamed_system_is_tuned_by_its_topology():
    kitepower = load_system("kitepower-v3")
    # the same kite with the 2025 hardware in a file of its own name
    own = kitepower.replace(name="kitepower-v3-2025", kite_mass=18.0, kcu_mass=23.25)
    tuning = default_tuning(own)
    assert tuning.process_noise == PRESETS["kitepower-v3"].process_noise
    assert tuning.sensor_noise == PRESETS["kitepower-v3"].sensor_noise
    assert "suspended control unit" in tuning.name
    # without a suspended control unit: kitewind's defaults, as the EK30's
    ek30_like = load_system("ek30").replace(name="my-three-line-kite")
    assert default_tuning(ek30_like).process_noise == Tuning().process_noise
    assert default_tuning(ek30_like).sensor_noise == Tuning().sensor_noise


def test_the_estimate_records_the_tuning_a_renamed_system_got(pointmass_flight):
    log = pointmass_flight.log
    short = log.between(log.start, log.start + pd.Timedelta("2min"))
    system = load_system("kitepower-v3").replace(name="my-kitepower")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(short, setup="ground", system=system, rate=20.0, smooth=False)
    tuning = res.summary["tuning"]
    assert "suspended control unit" in tuning["name"]
    assert tuning["process_noise"]["acceleration"] == \
        PRESETS["kitepower-v3"].process_noise["acceleration"]
