"""Every real instrument file of ../shared/data is read, with segments, cycles and info.

Reference values are the files' own (counts of tests, header numbers, protocol
parameters written in the exports), held here; the files are never edited.
"""

from __future__ import annotations

import functools
import re
import warnings

import numpy as np
import pytest

from nanoindent_ase.io import read_curves

# file -> number of tests it holds (sheets "Test N", blocks, zip members)
EXPECTED_TESTS = {
    "agilent/Example.xls": 2,
    "agilent/FQ.xls": 10,
    "agilent/FS_Calibration.xls": 16,
    "agilent/NiAl_GM3.xls": 20,
    "agilent/Popin.xls": 12,
    "fischerscope/FS1.txt": 10,
    "hysitron/Exp-50mN_0000.hld": 1,
    "hysitron/RobinSteel0000LC.txt": 1,
    "hysitron/experiment_c.hld": 1,
    "hysitron/experiment_d.hld": 1,
    "hysitron/experiment_e.hld": 1,
    "micromaterials/multipleIndentations.zip": 39,
    "triboscan/grain1_6um_indent01_HL_QS_LC.txt": 1,
    "triboscan/grain2_6um_indent01_HL_QS_LC.txt": 1,
    "triboscan/grain3_6um_indent02_HL_QS_LC.txt": 1,
}


@pytest.fixture(scope="module")
def read(shared_data):
    @functools.lru_cache(maxsize=None)
    def curves(name: str):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no test of a real file may be skipped
            return tuple(read_curves(shared_data / "instruments" / name))

    curves.shared = shared_data
    return curves


PRE_CONTACT = ("approach", "liftoff")


def _depth_noise(depth):
    """Point-to-point scatter of the depth (second differences, MAD), in nm."""
    second = np.diff(depth, 2)
    return 1.4826 * np.median(np.abs(second - np.median(second))) / np.sqrt(6.0)


def check_segment_physics(curve):
    """What every segmented test must satisfy, whatever the instrument.

    The segments cover the rows in order; the tip is off the surface (approach, lift-off)
    only before the first loading, which starts at contact; a (re)loading raises the load
    to its end and the depth with it, never with the depth recovering as in an unloading;
    a hold keeps the load; an unloading is a sustained fall of the load with the depth
    recovering; a reloading comes only after an unloading; each cycle is loading, hold,
    unloading in that order, the unloading starting from the cycle's peak load.
    """
    where = curve.source
    segments, load, depth = curve.segments, curve.load_mN, curve.depth_nm
    peak = float(load.max())
    kinds = [s.kind for s in segments]
    assert segments[0].start == 0 and segments[-1].stop == len(curve), where
    for before, after in zip(segments, segments[1:]):
        assert before.stop == after.start, (where, before, after)
    assert "loading" in kinds, where
    first = kinds.index("loading")
    # surface before loading: nothing but approach or lift-off before contact, none after
    assert all(kind in PRE_CONTACT for kind in kinds[:first]), (where, kinds)
    assert not any(kind in PRE_CONTACT for kind in kinds[first:]), (where, kinds)
    # loading before unloading
    if "reloading" in kinds:
        assert "unloading" in kinds[: kinds.index("reloading")], (where, kinds)
    contact = segments[first].start
    level = float(np.median(load[: max(contact, 3)]))
    # the loading starts at contact: its load is at the level before contact
    assert load[contact] - level < 0.05 * peak, where
    noise = 3.0 * _depth_noise(depth) + 1e-9
    for segment in segments:
        part, h = load[segment.slice], depth[segment.slice]
        label = (where, segment)
        if segment.kind == "approach":
            assert abs(np.median(part) - level) < 0.02 * peak, label
        elif segment.kind == "liftoff":  # from under a preload to off the surface
            assert part[-1] <= part[0] and h[-1] < h[0], label
        elif segment.kind in ("loading", "reloading"):
            assert part[-1] - part[0] > 0.5 * (part.max() - part[0]), label
            assert part[-1] > part.max() - 0.05 * peak, label  # ends at its highest load
            assert h[-1] > h[0], label
            # no unloading hidden inside: the depth never falls back as it does on
            # unloading (a tenth of the segment's depth span, beyond the noise)
            recovered = np.max(np.maximum.accumulate(h) - h)
            assert recovered < 0.1 * (h.max() - h[0]) + 2 * noise, (label, recovered)
        elif segment.kind == "unloading":
            assert len(segment) >= 5, label  # sustained, not a transient drop
            assert part[0] - part[-1] > 0.2 * part[0], label
            assert h[-1] < h[0] - noise, label  # the depth recovers with the load
        elif segment.kind in ("hold", "drift"):
            assert np.ptp(part) < 0.1 * peak, label
            if segment.kind == "drift":  # the thermal-drift hold is at a low load
                assert np.median(part) < 0.5 * peak, label
    for cycle in curve.cycles:
        assert cycle.loading.stop <= cycle.unloading.start, (where, cycle)
        if cycle.hold is not None:
            assert cycle.loading.stop <= cycle.hold.start < cycle.unloading.start
        cycle_peak = load[cycle.loading.start: cycle.unloading.stop].max()
        assert load[cycle.unloading.start] > 0.9 * cycle_peak, (where, cycle)


def _check_segments(curve):
    check_segment_physics(curve)
    loading = curve.loading_segment()
    assert loading.load_mN[0] < 0.05 * curve.load_mN.max(), curve.source


@pytest.mark.parametrize("name", sorted(EXPECTED_TESTS))
def test_every_file_is_read_with_segments(read, name):
    curves = read(name)
    assert len(curves) == EXPECTED_TESTS[name]
    for curve in curves:
        _check_segments(curve)


def test_every_tungsten_test_is_segmented(tungsten_curves):
    assert len(tungsten_curves) == 14
    for curve in tungsten_curves:
        _check_segments(curve)


@pytest.mark.parametrize("name", ["hysitron/experiment_c.hld", "hysitron/experiment_d.hld",
                                  "tungsten"])
def test_a_pop_in_load_drop_stays_in_the_loading(read, tungsten_curves, name):
    curves = tungsten_curves if name == "tungsten" else read(name)
    for curve in curves:
        load, depth = curve.load_mN, curve.depth_nm
        peak = int(np.argmax(load))
        loaded = int(np.argmax(load > 0.05 * load[peak]))  # in contact, whatever segments say
        # the largest depth jump under load (the burst where there is one)
        burst = loaded + int(np.argmax(np.diff(depth[loaded: peak + 1]))) + 1
        bottom = burst + int(np.argmin(load[burst: burst + 20]))  # where the load drop ends
        loading = curve.segments_of("loading")[0]
        assert loading.start < burst - 1 and bottom < loading.stop, (curve.source, loading)
        assert len(curve.cycles) == 1, curve.source
        unloading = curve.cycles[0].unloading
        # the unloading starts from the peak load, after the burst
        assert unloading.start > bottom and load[unloading.start] > 0.9 * load[peak]


def test_agilent_segment_channel_and_info(read):
    first = read("agilent/Example.xls")[0]
    kinds = [(s.kind, s.source) for s in first.segments]
    # Load / Hold / Unload From Peak / Thermal Drift Hold from the file's Segment column
    assert [k for k, src in kinds if src == "file"] == ["loading", "hold", "unloading", "drift"]
    assert first.channels["segment"][0] == "Load Segment Type"
    assert first.channels["segment"][-1] == "Thermal Drift Hold Segment"
    # CSM: 210.27 N/m in the file's first data row = 2.1027e-4 mN/nm; 1.8e308 = no value
    assert first.channels["harmonic_stiffness_mN_per_nm"][0] == pytest.approx(2.102656e-4)
    assert np.isnan(first.channels["hardness_GPa"][0])
    info = first.info
    assert info.sample_poisson == 0.18 and info.drift_correction is True
    assert info.area_coefficients_nm[:3] == pytest.approx((27.3136, 152.6988585, -494.1823171))
    assert info.depth_relative_to_surface
    assert len(first.cycles) == 1 and first.cycles[0].hold is not None


def test_agilent_multi_cycle_tests(read):
    for curve in read("agilent/FQ.xls"):
        # the protocol the file states: the number of loadings, the peak hold time and
        # the maximum load
        protocol = curve.metadata["Required Inputs"]
        assert len(curve.cycles) == int(protocol["Number Of Times To Load"]), curve.source
        assert all(cycle.hold is not None for cycle in curve.cycles)
        for cycle in curve.cycles:
            held = curve.time_s[cycle.hold.stop - 1] - curve.time_s[cycle.hold.start]
            assert held == pytest.approx(protocol["Peak Hold Time [s]"], rel=0.15)
        peaks = [curve.load_mN[c.loading.slice].max() for c in curve.cycles]
        assert peaks == sorted(peaks)  # the cycles go to ever higher loads
        assert peaks[-1] == pytest.approx(protocol["Maximum Load [mN]"], rel=0.01)
        frame = curve.metadata["Inputs Editable Post Test"]["Frame Stiffness Correction [N/m]"]
        assert curve.info.frame_stiffness_mN_per_nm == pytest.approx(frame * 1e-6)


def test_hysitron_header_segments_and_area_function(read):
    (curve,) = read("hysitron/Exp-50mN_0000.hld")
    # demands 0 -> 0, 0 -> 0, 100 -> 5e4, 5e4 -> 0 uN: the zero-demand segments before the
    # loading lift the tip off the surface and bring it back (the depth says which)
    file_kinds = [s.kind for s in curve.segments if s.source == "file"]
    assert file_kinds == ["liftoff", "approach", "loading", "unloading"]
    liftoff, approach = curve.segments[:2]
    assert curve.depth_nm[liftoff.stop - 1] < curve.depth_nm[liftoff.start]
    assert curve.depth_nm[approach.stop - 1] > curve.depth_nm[approach.start]
    assert curve.info.area_coefficients_nm[:2] == (24.5, -329697.0)
    assert curve.info.drift_rate_nm_per_s == pytest.approx(0.03648)
    (other,) = read("hysitron/experiment_c.hld")
    assert other.info.area_coefficients_nm == (24.5, 7749.44, 229988.0, -2178690.0,
                                               2499690.0, 0.0)


def test_hysitron_approach_before_contact(read):
    for name in ("hysitron/experiment_c.hld", "hysitron/experiment_d.hld",
                 "hysitron/experiment_e.hld"):
        (curve,) = read(name)
        before = [s for s in curve.segments if s.kind in ("approach", "liftoff")]
        assert before, name
        load = curve.load_mN[before[0].start: before[-1].stop]
        assert np.median(np.abs(load)) < 0.01 * curve.load_mN.max(), name
        # one load-hold-unload cycle: the load drop at a pop-in is no unloading
        assert len(curve.cycles) == 1, (name, curve.segments)


def test_triboscan_liftoff_and_reapproach(read):
    for name in [n for n in EXPECTED_TESTS if n.startswith("triboscan")]:
        (curve,) = read(name)
        kinds = [s.kind for s in curve.segments]
        assert kinds[:3] == ["liftoff", "approach", "loading"], name
        liftoff, approach = curve.segments[0], curve.segments[1]
        # the tip starts under a preload, well above the noise, and lifts off (its depth
        # falls) to the zero-load level it re-approaches at
        level = np.median(curve.load_mN[approach.slice])
        noise = np.std(np.diff(curve.load_mN[approach.slice])) / np.sqrt(2)
        assert curve.load_mN[0] - level > 10 * noise
        assert curve.depth_nm[liftoff.stop - 1] < curve.depth_nm[0] - 10 * _depth_noise(
            curve.depth_nm)
        assert abs(level) < 0.005 * curve.load_mN.max()
        assert len(curve.cycles) == 1


def test_fischerscope_cycles_and_results(read):
    curves = read("fischerscope/FS1.txt")
    first = curves[0]
    assert first.name == "Block 1 Value 1"
    # the block's protocol ("F = ESP n 300.000mN/...", "R = 10% 8 Cycles") and results
    # (hmax in µm), read from the file and compared with the curves
    for curve in curves:
        parameters, results = curve.metadata["parameters"], curve.metadata["results"]
        target_mN = float(re.search(r"([\d.]+)\s*mN", parameters["F"]).group(1))
        cycles = int(re.search(r"(\d+)\s*Cycles", parameters["R"]).group(1))
        assert curve.load_mN.max() == pytest.approx(target_mN, rel=1e-3), curve.source
        assert curve.depth_nm.max() == pytest.approx(1e3 * results["hmax [µm]"], rel=0.01)
        assert len(curve.cycles) == cycles, curve.source
        # "R = 10%": each cycle unloads to that fraction of its peak load
        fraction = float(re.search(r"([\d.]+)\s*%", parameters["R"]).group(1)) / 100
        for cycle in curve.cycles:
            load = curve.load_mN[cycle.unloading.slice]
            assert load[-1] / load[0] == pytest.approx(fraction, abs=0.03), (curve.source, cycle)
    assert first.info.instrument_modulus_GPa == 83.7
    assert first.info.instrument_hardness_GPa == pytest.approx(8.5536)  # 8553.6 N/mm²
    assert first.metadata["parameters"]["R"] == "10% 8 Cycles"


def test_micromaterials_one_curve_per_member(read):
    curves = read("micromaterials/multipleIndentations.zip")
    assert curves[0].source == "multipleIndentations.zip#1000nmXX 1 6958 -4555.txt"
    for curve in curves:
        assert len(curve.cycles) == 1, curve.source
        assert curve.cycles[0].hold is not None, curve.source
    # the members are named by target depth: deeper targets, deeper curves
    by_target = {}
    for curve in curves:
        by_target.setdefault(int(curve.name.split("nm")[0]), []).append(curve.depth_nm.max())
    targets = sorted(by_target)
    means = [np.mean(by_target[t]) for t in targets]
    assert means == sorted(means)


def test_tungsten_info_and_surface_override(tungsten_curves):
    for curve in tungsten_curves:
        assert curve.info.drift_correction is False  # Post-Test Inputs: Drift Correction 0
        assert curve.info.sample_poisson == 0.3
        assert len(curve.cycles) == 1
        hold = curve.cycles[0].hold
        assert hold.source == "file" and hold.start == curve.markers["End Of Loading Index"] + 1
    first = tungsten_curves[0]
    assert first.info.instrument_modulus_GPa == 744.21  # Results E-IT of Test 1
    # Every test marks the surface at row 0; where the load rises only after the tip
    # has moved on (Tests 10, 11 and 14 by 20-30 nm), the marker is reported and
    # overridden: the rows before contact are an approach at the zero-load level, the
    # tip advancing through them, and the loading starts where the load rises.
    overridden = [curve.name for curve in tungsten_curves if curve.segments[0].kind ==
                  "approach"]
    assert {"Test 10", "Test 11", "Test 14"} <= set(overridden)
    for curve in tungsten_curves:
        noted = any("before the contact" in note for note in curve.notes)
        assert noted == (curve.name in overridden), curve.name
        if not noted:
            continue
        approach, loading = curve.segments[:2]
        load, depth = curve.load_mN, curve.depth_nm
        assert np.ptp(load[approach.slice]) < 0.01 * load.max(), curve.name
        assert depth[loading.start] > depth[approach.start] + 1.0, curve.name
        rise = load[loading.start + (len(loading) // 10)] - load[loading.start]
        assert rise > 10 * np.ptp(load[approach.slice]), curve.name
    assert not tungsten_curves[0].notes


@pytest.mark.parametrize("name", ["agilent/Example.xls", "agilent/Popin.xls"])
def test_xls_sheets_read_column_wise_as_row_by_row(read, name, monkeypatch):
    # the column-wise .xls path against the row-by-row path it replaced (kept as
    # workbook.sheet_curve): the same curves to the last bit
    from nanoindent_ase.io.formats import xls

    fast = read(name)
    original = xls.read_kla_workbook
    monkeypatch.setattr(xls, "read_kla_workbook",
                        lambda *args, curve_of=None, **kwargs: original(*args, **kwargs))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        slow = read_curves(read.shared / "instruments" / name)
    assert [c.source for c in fast] == [c.source for c in slow]
    for one, other in zip(fast, slow):
        for field in ("depth_nm", "load_mN", "time_s"):
            assert np.array_equal(getattr(one, field), getattr(other, field))
        assert one.markers == other.markers and one.segments == other.segments
        assert one.metadata == other.metadata and one.info == other.info
        assert one.channels.keys() == other.channels.keys()
        for key, values in one.channels.items():
            assert np.array_equal(values, other.channels[key],
                                  equal_nan=values.dtype.kind == "f"), key
