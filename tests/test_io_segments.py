"""Segments detected from the data: a burst's transient load drop is no unloading.

The curves are made here from the physics of an indentation: Hertz loading
(P proportional to h^1.5) up to a pop-in, a burst (the tip sinks in while the load
drops for a few samples, and a displacement controller may pull the tip back), plastic
loading to the peak, a hold, and an elastic unloading in which the depth recovers with
the load. A real unloading is a sustained decrease of the load with the depth
recovering; the references are the rows where each piece was put.
"""

from __future__ import annotations

import numpy as np
import pytest

from nanoindent_ase.io import MeasuredCurve, Segment

APPROACH, ELASTIC, PLASTIC, HOLD, UNLOAD = 40, 300, 600, 100, 300
PEAK_MN = 3.0


def burst_curve(*, drop=0.3, sink_nm=20.0, pull_back_nm=0.0, burst_rows=3, seed=0,
                noise_nm=0.3, noise_mN=0.002, partial_unload=False, unload_rows=UNLOAD):
    """Approach, Hertz loading to 30 nm, a burst, plastic loading, hold, unloading.

    Returns the curve and the row range of the burst (and of the partial unloading
    when `partial_unload` puts a real unload-reload cycle into the plastic loading).
    """
    rng = np.random.default_rng(seed)
    k = 0.5 / 40**1.5  # 0.5 mN at 40 nm
    depth = [np.linspace(-20.0, 0.0, APPROACH)]
    load = [np.zeros(APPROACH)]
    h = np.linspace(0.0, 30.0, ELASTIC + 1)[1:]
    depth.append(h)
    load.append(k * h**1.5)
    before = load[-1][-1]
    fraction = np.linspace(0.0, 1.0, burst_rows + 1)[1:]
    burst_depth = 30.0 + sink_nm * fraction
    burst_depth[-1] -= pull_back_nm
    depth.append(burst_depth)
    load.append(before * (1.0 - drop * fraction))
    start_rows = APPROACH + ELASTIC
    burst = (start_rows, start_rows + burst_rows)
    low, h_low = load[-1][-1], burst_depth[-1]
    x = np.linspace(0.0, 1.0, PLASTIC + 1)[1:]
    plastic_depth = h_low + 80.0 * x
    plastic_load = low + (PEAK_MN - low) * x**1.3
    cycle = None
    if partial_unload:  # halfway: unload by half elastically, reload along the same curve
        half = PLASTIC // 2
        top_h, top_p = plastic_depth[half - 1], plastic_load[half - 1]
        u = np.concatenate([np.linspace(1.0, 0.5, 60), np.linspace(0.5, 1.0, 60)])
        cycle_depth = top_h - 10.0 * (1.0 - u ** (1 / 1.5))
        plastic_depth = np.concatenate([plastic_depth[:half], cycle_depth, plastic_depth[half:]])
        plastic_load = np.concatenate([plastic_load[:half], top_p * u, plastic_load[half:]])
        first = burst[1] + half
        cycle = (first, first + 60)
    depth.append(plastic_depth)
    load.append(plastic_load)
    depth.append(plastic_depth[-1] + np.linspace(0.0, 2.0, HOLD))
    load.append(np.full(HOLD, PEAK_MN))
    u = np.linspace(1.0, 0.1, unload_rows)
    depth.append(depth[-1][-1] - 25.0 * (1.0 - u ** (1 / 1.5)))
    load.append(PEAK_MN * u)
    depth_nm = np.concatenate(depth)
    load_mN = np.concatenate(load)
    depth_nm = depth_nm + rng.normal(0.0, noise_nm, depth_nm.size)
    load_mN = load_mN + rng.normal(0.0, noise_mN, load_mN.size)
    curve = MeasuredCurve(depth_nm, load_mN, np.arange(depth_nm.size) * 0.1, name="burst")
    return curve, burst, cycle


def _segment_at(curve, row) -> Segment:
    return next(s for s in curve.segments if s.start <= row < s.stop)


BURSTS = {
    # load control: the feedback lets the load dip while the tip sinks in
    "load-control dip": dict(drop=0.05, sink_nm=20.0),
    "displacement control, large drop": dict(drop=0.6, sink_nm=20.0),
    "pulled back part of the way": dict(drop=0.5, sink_nm=20.0, pull_back_nm=15.0),
    "pulled back all the way": dict(drop=0.5, sink_nm=20.0, pull_back_nm=20.0),
    "pulled back beyond the start": dict(drop=0.5, sink_nm=20.0, pull_back_nm=25.0,
                                         burst_rows=6),
    "one-sample burst": dict(drop=0.5, burst_rows=1),
    "slow controller": dict(drop=0.5, pull_back_nm=10.0, burst_rows=10),
    "small burst, noisy depth": dict(drop=0.3, sink_nm=3.0, pull_back_nm=3.0, noise_nm=1.0),
}


@pytest.mark.parametrize("name", sorted(BURSTS))
@pytest.mark.parametrize("seed", range(6))
def test_a_burst_load_drop_stays_in_the_loading(name, seed):
    curve, (first, stop), _ = burst_curve(seed=seed, **BURSTS[name])
    kinds = [s.kind for s in curve.segments]
    assert kinds == ["approach", "loading", "hold", "unloading"], (name, curve.segments)
    for row in range(first - 1, stop + 1):
        assert _segment_at(curve, row).kind == "loading", (name, row)
    assert len(curve.cycles) == 1
    unloading = curve.cycles[0].unloading
    # the unloading found is the one that was put in: after the hold, to the end
    assert abs(unloading.start - (len(curve) - UNLOAD)) <= 15, unloading
    assert unloading.stop == len(curve)


@pytest.mark.parametrize("seed", range(6))
def test_a_real_partial_unloading_is_a_cycle(seed):
    # the same curve with an unload-reload cycle in the plastic loading: the burst
    # stays in the loading and the partial unloading is found where it was put
    curve, (first, _), (unload_start, unload_stop) = burst_curve(
        seed=seed, drop=0.5, pull_back_nm=10.0, partial_unload=True)
    kinds = [s.kind for s in curve.segments]
    assert kinds == ["approach", "loading", "unloading", "reloading", "hold", "unloading"]
    assert _segment_at(curve, first).kind == "loading"
    partial = curve.cycles[0].unloading
    assert abs(partial.start - unload_start) <= 10 and abs(partial.stop - unload_stop) <= 10
    assert len(curve.cycles) == 2


def test_a_fast_real_unloading_is_still_an_unloading():
    # 12 samples of unloading after a loading of 900: short, but the depth recovers
    curve, _, _ = burst_curve(unload_rows=12)
    assert [s.kind for s in curve.segments][-1] == "unloading"
    assert len(curve.cycles) == 1


@pytest.mark.parametrize("seed", range(12))
def test_the_foot_of_a_hertz_curve_is_no_hold(seed):
    # a slow stretch of a ramp changes about as fast as the ramp beside it: no hold
    curve, _, _ = burst_curve(seed=seed, drop=0.3)
    holds = curve.segments_of("hold")
    assert len(holds) == 1
    assert curve.load_mN[holds[0].slice].min() > 0.9 * PEAK_MN


def test_a_file_drift_hold_with_an_unlabelled_final_unloading():
    # Agilent labels the thermal-drift hold, not the unloading after it: the hold
    # segment of the file ends where the data show the final unloading begin
    load = np.concatenate([np.linspace(0, 10, 300), np.full(30, 10.0), np.linspace(10, 1, 100),
                           np.full(60, 1.0), np.linspace(1, 0, 12)])
    depth = 100 * np.clip(load, 0, None) ** (2 / 3)
    depth[330:] = depth[329] - 60 * (1 - (load[330:] / 10) ** (1 / 1.5))
    rng = np.random.default_rng(3)
    file_segments = [Segment("loading", 0, 300, "file", "Load Segment Type"),
                     Segment("hold", 300, 330, "file", "Hold Segment Type"),
                     Segment("unloading", 330, 430, "file", "Unload Segment Type"),
                     Segment("drift", 430, 502, "file", "Thermal Drift Hold Segment")]
    curve = MeasuredCurve(depth + rng.normal(0, 0.1, depth.size),
                          load + rng.normal(0, 0.002, load.size), file_segments=file_segments)
    kinds = [(s.kind, s.source) for s in curve.segments]
    assert kinds == [("loading", "file"), ("hold", "file"), ("unloading", "file"),
                     ("drift", "file"), ("unloading", "detected")]
    drift, final = curve.segments[-2:]
    assert abs(drift.stop - 490) <= 3 and final.stop == 502
    assert len(curve.cycles) == 1  # the final unloading out of the drift hold is no cycle
