"""Every real instrument file of ../shared/data is read, with segments, cycles and info.

Reference values are the files' own (counts of tests, header numbers, protocol
parameters written in the exports), held here; the files are never edited.
"""

from __future__ import annotations

import functools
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

    return curves


def _check_segments(curve):
    segments = curve.segments
    assert segments, curve.source
    assert segments[0].start == 0 and segments[-1].stop == len(curve), curve.source
    for before, after in zip(segments, segments[1:]):
        assert before.stop == after.start, (curve.source, before, after)
    kinds = [s.kind for s in segments]
    assert "loading" in kinds, curve.source
    # the loading segment starts at contact: its load at the start is small
    loading = curve.loading_segment()
    assert loading.load_mN[0] < 0.05 * curve.load_mN.max(), curve.source


@pytest.mark.parametrize("name", sorted(EXPECTED_TESTS))
def test_every_file_is_read_with_segments(read, name):
    curves = read(name)
    assert len(curves) == EXPECTED_TESTS[name]
    for curve in curves:
        _check_segments(curve)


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
        # Required Inputs: "Number Of Times To Load" = 5, peak hold 5 s
        assert len(curve.cycles) == 5, curve.source
        assert all(cycle.hold is not None for cycle in curve.cycles)
        peaks = [curve.load_mN[c.loading.slice].max() for c in curve.cycles]
        assert peaks == sorted(peaks)  # the cycles go to ever higher loads
        assert curve.info.frame_stiffness_mN_per_nm == pytest.approx(3.6)  # 3.6e6 N/m


def test_hysitron_header_segments_and_area_function(read):
    (curve,) = read("hysitron/Exp-50mN_0000.hld")
    file_kinds = [s.kind for s in curve.segments if s.source == "file"]
    assert file_kinds == ["hold", "hold", "loading", "unloading"]  # demands 0,0,100->5e4,->0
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
        # the tip starts under a preload (about 2 mN) and lifts off to near zero load
        assert curve.load_mN[0] > 1.0
        assert curve.depth_nm[liftoff.stop - 1] < curve.depth_nm[0] - 100
        assert np.median(curve.load_mN[approach.slice]) < 0.005 * curve.load_mN.max()
        assert len(curve.cycles) == 1


def test_fischerscope_cycles_and_results(read):
    curves = read("fischerscope/FS1.txt")
    first = curves[0]
    assert first.name == "Block 1 Value 1"
    # "F = ESP n 300.000mN", "R = 10% 8 Cycles"; hmax 1.535 µm in the block's results
    assert first.load_mN.max() == pytest.approx(300.0, rel=1e-3)
    assert first.depth_nm.max() == pytest.approx(1535.0, rel=0.01)
    assert all(len(curve.cycles) == 8 for curve in curves)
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
    # Tests 10, 11 and 14 mark the surface at row 0, well before the load rises:
    # reported and overridden, the loading starts 15-40 nm in.
    for number in (10, 11, 14):
        curve = tungsten_curves[number - 1]
        assert any("before the contact" in note for note in curve.notes), curve.name
        start = curve.loading_segment().depth_nm[0]
        assert 15.0 < start < 40.0, (curve.name, start)
        assert curve.segments[0].kind == "approach"
    assert not tungsten_curves[0].notes
