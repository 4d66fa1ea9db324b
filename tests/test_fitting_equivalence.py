"""Equivalence across the old keyword paths (issue 14): fit_bluntness and fit_modulus on
synthetic curves and three tungsten tests, with several option combinations, against
numbers recorded from the implementation at e3aa36e (before the option objects).

Recorded with the cases below run on a ``git archive`` of e3aa36e in the old spelling
(``model="td"|"no-td"`` for ``tangential``); every number is a literal here, none comes
from the code under test. Each case runs three ways: the keywords (issue 12's names among
them), one ``CurveOptions`` passed as ``options=``, and the deprecated ``model=``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from nanoindent_ase.fitting import CurveOptions, fit_bluntness, fit_modulus
from nanoindent_ase.indentation import load_curve

#: Reduced modulus (GPa) of LiF-paper against the paper's indenter, and the tungsten inputs.
LIF_PAPER_ER = 107.62631643383928
W = dict(reduced_modulus_GPa=309.1, poisson=0.28)
#: Tolerances (relative) against the recording. The option-object rework alone reproduces
#: every number to 1e-9 (checked on a snapshot of the commit that introduced it); these
#: leave room for a faster engine stopping the same least squares elsewhere within its
#: tolerance: fitted values moved <= 3e-9 and errors <= 4e-7 under the P0 speed-up in
#: progress. A degenerate joint fit of d and E* has a flat valley (only E* sqrt(d) is
#: determined): there d moved 6e-7 and the E* error 6 %.
VALUE, ERROR = 1e-8, 1e-6
#: Errors from a profile interval (half-width / 1.96): recorded from a search that kept the
#: first point with sqrt(rise / threshold) within 2 % of 1, so they hold to 2 %; the search
#: now interpolates its last step (test_fitting_uncertainty.py checks it against a tightly
#: converged one).
PROFILE_ERROR = 0.02
PROFILE_KEYS = ("d_err_nm", "global_d_err_nm", "reduced_modulus_err_GPa")
DEGENERATE_VALUE, DEGENERATE_ERROR = 1e-5, 0.1
#: The free Hertz exponent is a quality statistic (compared with 1.5 +- 0.15) from a
#: least squares stopped at scipy's default tolerance; with its analytic Jacobian it stops
#: 5e-8 from where the finite-difference one did (Test 7).
EXPONENT = 1e-6


def synthetic_bluntness():
    """A TD curve of d = 20 nm, h0 = 3 nm, 0.2 % noise (seed 11)."""
    rng = np.random.default_rng(11)
    h = np.linspace(0.05, 18.0, 300)
    P = load_curve("LiF-paper", bluntness_nm=20.0, depth_nm=h, indenter="paper").load_mN
    pre = np.linspace(-4, 0, 20)[:-1]
    depth = np.concatenate([pre, h]) + 3.0
    load = np.concatenate([np.zeros(pre.size), P])
    return depth, load + 0.002 * P.max() * rng.standard_normal(load.size)


def synthetic_modulus():
    """A KCl-paper TD curve of d = 31.5 nm, h0 = 1.5 nm, 0.1 % noise (seed 12)."""
    rng = np.random.default_rng(12)
    h = np.linspace(0.1, 25, 250)
    c = load_curve("KCl-paper", bluntness_nm=31.5, depth_nm=h, indenter="paper")
    return h + 1.5, c.load_mN + 0.001 * c.load_mN.max() * rng.standard_normal(h.size)


# (name, curve, "b" fit_bluntness | "m" fit_modulus, keywords)
CASES = [
    ("syn-default", "syn-b", "b", dict(material="LiF-paper", indenter="paper")),
    ("syn-no-td-pointwise", "syn-b", "b", dict(material="LiF-paper", indenter="paper",
                                               tangential=False, method="pointwise")),
    ("syn-fixed-h0-window", "syn-b", "b", dict(material="LiF-paper", indenter="paper",
                                               contact_nm=3.0, min_depth_nm=1.0,
                                               max_depth_nm=15.0)),
    ("syn-joint-modulus", "syn-b", "b", dict(reduced_modulus_GPa=LIF_PAPER_ER, poisson=0.2,
                                             fit_modulus=True, d_guess_nm=15.0)),
    ("syn-h0-fitted-from-guess", "syn-b", "b", dict(material="LiF-paper", indenter="paper",
                                                    contact_nm=2.5, fit_contact=True,
                                                    max_depth_nm=12.0)),
    ("syn-modulus", "syn-m", "m", dict(bluntness_nm=31.5, material="KCl-paper",
                                       indenter="paper")),
    ("syn-modulus-no-td-h0", "syn-m", "m", dict(bluntness_nm=31.5, poisson=0.29,
                                                contact_nm=1.5, tangential=False)),
    ("syn-modulus-window", "syn-m", "m", dict(bluntness_nm=31.5, poisson=0.29,
                                              min_depth_nm=2.0, max_depth_nm=20.0,
                                              modulus_guess_GPa=20.0)),
]
for _test in ("Test 3", "Test 7", "Test 12"):
    CASES += [
        (f"{_test}-default", _test, "b", dict(W)),
        (f"{_test}-no-td-drift-on", _test, "b", dict(W, tangential=False, drift=True)),
        (f"{_test}-issue12-keywords", _test, "b", dict(W, surface_depth_nm=12.0,
                                                       max_load_mN=0.5, drift=False)),
        (f"{_test}-window-pop-in", _test, "b", dict(
            W, start_depth_nm=1.0, end_fraction_before_pop_in=0.9, pop_in_noise_factor=8.0,
            pop_in_min_jump_nm=0.5, surface_method="threshold")),
        (f"{_test}-pointwise-h0", _test, "b", dict(W, method="pointwise", contact_nm=None,
                                                   step_nm=2.0, drift=False)),
        (f"{_test}-modulus", _test, "m", dict(bluntness_nm=8.5, poisson=0.28, max_load_mN=0.8)),
    ]
CASES += [("Test 7-surface-index-joint", "Test 7", "b",
           dict(W, surface_index=None, fit_modulus=True, max_h_over_d=6.0, drift="auto"))]


REFERENCES = {
    'syn-default': {'d_nm': 19.990587638315642, 'd_err_nm': 0.02789296239146595, 'global_d_nm':
            19.990587638315642, 'global_d_err_nm': 0.02789296239146595, 'pointwise_d_nm':
            19.998191233822833, 'contact_nm': 2.997120387117919, 'contact_err_nm':
            0.005563421714661576, 'reduced_modulus_GPa': 107.62631643383928,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0004133011085892261,
            'max_h_over_d': 0.9005678041387962, 'limit_displacement_nm': 2.5, 'hertz_exponent':
            1.5180288523023437, 'hertz_radius_nm': 397.75645960519205, 'points': 294, 'flags': ()},
    'syn-no-td-pointwise': {'d_nm': 21.580686765387025, 'd_err_nm': 0.047404755350481796,
            'global_d_nm': 21.59879094045429, 'global_d_err_nm': 0.3081654335250166,
            'pointwise_d_nm': 21.580686765387025, 'contact_nm': 3.0755221621524407,
            'contact_err_nm': 0.007376214651905901, 'reduced_modulus_GPa': 107.62631643383928,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.00044482815224346033,
            'max_h_over_d': 0.8305795840842465, 'limit_displacement_nm': 5.0, 'hertz_exponent':
            1.5180288523023437, 'hertz_radius_nm': 397.75645960519205, 'points': 294, 'flags': ()},
    'syn-fixed-h0-window': {'d_nm': 20.010913766828054, 'd_err_nm': 0.01280717877388033,
            'global_d_nm': 20.010913766828054, 'global_d_err_nm': 0.01280717877388033,
            'pointwise_d_nm': 20.03334241208024, 'contact_nm': 3.0, 'contact_err_nm': None,
            'reduced_modulus_GPa': 107.62631643383928, 'reduced_modulus_err_GPa': None,
            'rms_residual_mN': 0.00040541314437359075, 'max_h_over_d': 0.749507390515067,
            'limit_displacement_nm': 2.5, 'hertz_exponent': 1.5205166688903236, 'hertz_radius_nm':
            389.1917398159581, 'points': 234, 'flags': ()},
    'syn-joint-modulus': {'d_nm': 18.86175070422617, 'd_err_nm': 8.978981690825755, 'global_d_nm':
            18.86175070422617, 'global_d_err_nm': 8.978981690825755, 'pointwise_d_nm':
            18.86539832168733, 'contact_nm': 2.994706928371132, 'contact_err_nm':
            0.012773468052571096, 'reduced_modulus_GPa': 110.67020861220887,
            'reduced_modulus_err_GPa': 14.927490562855454, 'rms_residual_mN':
            0.00041327098406277726, 'max_h_over_d': 0.9545928876896139, 'limit_displacement_nm':
            2.5, 'hertz_exponent': 1.5180288523023437, 'hertz_radius_nm': 397.75645960519205,
            'points': 294, 'flags': ('degenerate',)},
    'syn-h0-fitted-from-guess': {'d_nm': 19.968503604210525, 'd_err_nm': 0.06435918439203937,
            'global_d_nm': 19.968503604210525, 'global_d_err_nm': 0.06435918439203937,
            'pointwise_d_nm': 19.98312889237549, 'contact_nm': 2.9944218048074287,
            'contact_err_nm': 0.008477733083686052, 'reduced_modulus_GPa': 107.62631643383928,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.000395702927802579,
            'max_h_over_d': 0.574000582989398, 'limit_displacement_nm': 2.5, 'hertz_exponent':
            1.5101897282405479, 'hertz_radius_nm': 391.07165389562437, 'points': 188, 'flags': ()},
    'syn-modulus': {'reduced_modulus_GPa': 25.722198285276537, 'reduced_modulus_err_GPa':
            0.00968639343722993, 'contact_nm': 1.499668174975675, 'contact_err_nm':
            0.0044284036648159246, 'rms_residual_mN': 9.993340340449767e-05, 'max_h_over_d':
            0.79366132777855, 'hertz_exponent': 1.5128231848231453, 'hertz_radius_nm':
            614.0936948135137, 'points': 245, 'flags': ()},
    'syn-modulus-no-td-h0': {'reduced_modulus_GPa': 26.29700786230303, 'reduced_modulus_err_GPa':
            0.022507799699287345, 'contact_nm': 1.5, 'contact_err_nm': None, 'rms_residual_mN':
            0.00016530587760385605, 'max_h_over_d': 0.7936507936507936, 'hertz_exponent':
            1.513250218948838, 'hertz_radius_nm': 580.0939718561833, 'points': 250, 'flags': ()},
    'syn-modulus-window': {'reduced_modulus_GPa': 25.718511425482912, 'reduced_modulus_err_GPa':
            0.01545015383934314, 'contact_nm': 1.4987418392739988, 'contact_err_nm':
            0.0058399543354824375, 'rms_residual_mN': 0.0001014080875897898, 'max_h_over_d':
            0.650833592404, 'hertz_exponent': 1.512609845724447, 'hertz_radius_nm':
            611.3288204481884, 'points': 180, 'flags': ()},
    'Test 3-default': {'d_nm': 8.876253790928564, 'd_err_nm': 0.10519533208991791, 'global_d_nm':
            8.876253790928564, 'global_d_err_nm': 0.10519533208991791, 'pointwise_d_nm':
            8.843240202757288, 'contact_nm': 1.4104940736739435, 'contact_err_nm':
            0.03884451798294061, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0022333700919042235,
            'max_h_over_d': 3.708259738087637, 'limit_displacement_nm': 7.5, 'hertz_exponent':
            1.5183625678936763, 'hertz_radius_nm': 187.0109489044441, 'points': 992, 'flags': ()},
    'Test 3-no-td-drift-on': {'d_nm': 10.704972667802684, 'd_err_nm': 0.18873616864599502,
            'global_d_nm': 10.704972667802684, 'global_d_err_nm': 0.18873616864599502,
            'pointwise_d_nm': 10.692107309169797, 'contact_nm': 1.7929543586092234,
            'contact_err_nm': 0.04524113576172181, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0024197778801360926,
            'max_h_over_d': 2.9940693280642208, 'limit_displacement_nm': 7.5, 'hertz_exponent':
            1.5307770560649911, 'hertz_radius_nm': 197.13936897290847, 'points': 992, 'flags': ()},
    'Test 3-issue12-keywords': {'d_nm': 8.944817357497337, 'd_err_nm': 0.0681032604846202,
            'global_d_nm': 8.944817357497337, 'global_d_err_nm': 0.0681032604846202,
            'pointwise_d_nm': 8.954598451337265, 'contact_nm': 1.4626841079987007,
            'contact_err_nm': 0.039315474821550504, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0016475569549406115,
            'max_h_over_d': 2.2575832058660916, 'limit_displacement_nm': 12.5, 'hertz_exponent':
            1.4215938004298458, 'hertz_radius_nm': 184.98518371542417, 'points': 296, 'flags': ()},
    'Test 3-window-pop-in': {'d_nm': 8.896196757449552, 'd_err_nm': 0.08118816315793381,
            'global_d_nm': 8.896196757449552, 'global_d_err_nm': 0.08118816315793381,
            'pointwise_d_nm': 8.881916849911292, 'contact_nm': 1.4233599134202786,
            'contact_err_nm': 0.03781229441599744, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.002138003761228211,
            'max_h_over_d': 3.5676194308654265, 'limit_displacement_nm': 5.0, 'hertz_exponent':
            1.520848736715587, 'hertz_radius_nm': 186.9388856202422, 'points': 934, 'flags': ()},
    'Test 3-pointwise-h0': {'d_nm': 8.860979746685297, 'd_err_nm': 0.019984301238181727,
            'global_d_nm': 8.876253790928564, 'global_d_err_nm': 0.10519533208991791,
            'pointwise_d_nm': 8.860979746685297, 'contact_nm': 1.4104940736739435,
            'contact_err_nm': 0.03884451798294061, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0022333700919042235,
            'max_h_over_d': 3.7146518216860973, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.5183625678936763, 'hertz_radius_nm': 187.0109489044441, 'points': 992, 'flags': ()},
    'Test 3-modulus': {'reduced_modulus_GPa': 317.6554575650731, 'reduced_modulus_err_GPa':
            0.5650932792521697, 'contact_nm': 1.4834966171439727, 'contact_err_nm':
            0.02407972761185492, 'rms_residual_mN': 0.0018344462787650239, 'max_h_over_d':
            3.2251024853786383, 'hertz_exponent': 1.5487906089394665, 'hertz_radius_nm':
            177.41414974986353, 'points': 757, 'flags': ()},
    'Test 7-default': {'d_nm': 8.857589085606321, 'd_err_nm': 0.3513841042679818, 'global_d_nm':
            8.857589085606321, 'global_d_err_nm': 0.3513841042679818, 'pointwise_d_nm':
            8.83265787821221, 'contact_nm': 1.3183505844182433, 'contact_err_nm':
            0.06700275514379808, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0026951840962716076,
            'max_h_over_d': 3.5367000460387894, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.5860882493595674, 'hertz_radius_nm': 186.089711431888, 'points': 927, 'flags': ()},
    'Test 7-no-td-drift-on': {'d_nm': 10.277905429423067, 'd_err_nm': 0.6198081154319343,
            'global_d_nm': 10.277905429423067, 'global_d_err_nm': 0.6198081154319343,
            'pointwise_d_nm': 10.251859989538598, 'contact_nm': 1.612629991213679,
            'contact_err_nm': 0.10551951796787176, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0035809706842411903,
            'max_h_over_d': 3.004775231917294, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.5907477354129405, 'hertz_radius_nm': 189.27463432917432, 'points': 927, 'flags': ()},
    'Test 7-issue12-keywords': {'d_nm': 8.775516384490697, 'd_err_nm': 0.15251428688649804,
            'global_d_nm': 8.775516384490697, 'global_d_err_nm': 0.15251428688649804,
            'pointwise_d_nm': 8.799790161669018, 'contact_nm': 1.3024185335090805,
            'contact_err_nm': 0.09051053566206901, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.001865654966437849,
            'max_h_over_d': 2.3108224532115584, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.3831329860717803, 'hertz_radius_nm': 181.81171938592826, 'points': 292, 'flags': ()},
    'Test 7-window-pop-in': {'d_nm': 8.834269173280601, 'd_err_nm': 0.34445048956991386,
            'global_d_nm': 8.834269173280601, 'global_d_err_nm': 0.34445048956991386,
            'pointwise_d_nm': 8.809251489185025, 'contact_nm': 1.303882837703192, 'contact_err_nm':
            0.06850191033656779, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.002694988958904424,
            'max_h_over_d': 3.4376629021943765, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.58860385551508, 'hertz_radius_nm': 185.20337532742766, 'points': 870, 'flags': ()},
    'Test 7-pointwise-h0': {'d_nm': 8.82757201757168, 'd_err_nm': 0.021247225160450366,
            'global_d_nm': 8.857589085606321, 'global_d_err_nm': 0.3513841042679818,
            'pointwise_d_nm': 8.82757201757168, 'contact_nm': 1.3183505844182433, 'contact_err_nm':
            0.06700275514379808, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0026951840962716076,
            'max_h_over_d': 3.548726157600241, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.5860882493595674, 'hertz_radius_nm': 186.089711431888, 'points': 927, 'flags': ()},
    'Test 7-modulus': {'reduced_modulus_GPa': 313.4538538417571, 'reduced_modulus_err_GPa':
            1.6414756569697166, 'contact_nm': 1.2561987181642438, 'contact_err_nm':
            0.07198243534543466, 'rms_residual_mN': 0.002608379266249212, 'max_h_over_d':
            3.241735735825724, 'hertz_exponent': 1.5957373956040397, 'hertz_radius_nm':
            177.51517151047062, 'points': 759, 'flags': ()},
    'Test 12-default': {'d_nm': 8.588216549514199, 'd_err_nm': 0.1747040756764323, 'global_d_nm':
            8.588216549514199, 'global_d_err_nm': 0.1747040756764323, 'pointwise_d_nm':
            8.596414003457927, 'contact_nm': 1.498470969139664, 'contact_err_nm':
            0.04302985246785018, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.002395667461773668,
            'max_h_over_d': 3.802434786936836, 'limit_displacement_nm': 7.5, 'hertz_exponent':
            1.5595840801681702, 'hertz_radius_nm': 181.33075013647667, 'points': 974, 'flags': ()},
    'Test 12-no-td-drift-on': {'d_nm': 10.201070406949713, 'd_err_nm': 0.47977062682978455,
            'global_d_nm': 10.201070406949713, 'global_d_err_nm': 0.47977062682978455,
            'pointwise_d_nm': 10.215299081686876, 'contact_nm': 1.8507336662977911,
            'contact_err_nm': 0.08701281590864998, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0032400206192836427,
            'max_h_over_d': 3.135084125307831, 'limit_displacement_nm': 7.5, 'hertz_exponent':
            1.5687896845369675, 'hertz_radius_nm': 187.8596650223599, 'points': 974, 'flags': ()},
    'Test 12-issue12-keywords': {'d_nm': 8.259660000346168, 'd_err_nm': 0.1255865352471702,
            'global_d_nm': 8.259660000346168, 'global_d_err_nm': 0.1255865352471702,
            'pointwise_d_nm': 8.27092412742662, 'contact_nm': 1.3193701905836657, 'contact_err_nm':
            0.04873847856769662, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0015806881331079964,
            'max_h_over_d': 2.4993685558567584, 'limit_displacement_nm': 12.5, 'hertz_exponent':
            1.4464166268667449, 'hertz_radius_nm': 171.88579740921082, 'points': 298, 'flags': ()},
    'Test 12-window-pop-in': {'d_nm': 8.584522773755262, 'd_err_nm': 0.24103049573991245,
            'global_d_nm': 8.584522773755262, 'global_d_err_nm': 0.24103049573991245,
            'pointwise_d_nm': 8.591210095116194,
            # The minimum: trf at xtol = ftol = gtol = 1e-15 (its default 1e-10 stopped
            # 1.8e-8 nm short, at 1.4959985756037286; Gauss-Newton lands within 1e-11).
            'contact_nm': 1.495998593623055,
            'contact_err_nm': 0.04576450129997221, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.0024196262156181356,
            'max_h_over_d': 3.6811118838174655, 'limit_displacement_nm': 7.5, 'hertz_exponent':
            1.5628501752977717, 'hertz_radius_nm': 180.81146341251113, 'points': 915, 'flags': ()},
    'Test 12-pointwise-h0': {'d_nm': 8.565736290075398, 'd_err_nm': 0.01511444961510883,
            'global_d_nm': 8.588216549514199, 'global_d_err_nm': 0.1747040756764323,
            'pointwise_d_nm': 8.565736290075398, 'contact_nm': 1.498470969139664, 'contact_err_nm':
            0.04302985246785018, 'reduced_modulus_GPa': 309.10000000000014,
            'reduced_modulus_err_GPa': None, 'rms_residual_mN': 0.002395667461773668,
            'max_h_over_d': 3.812414048218613, 'limit_displacement_nm': 8.0, 'hertz_exponent':
            1.5595840801681702, 'hertz_radius_nm': 181.33075013647667, 'points': 974, 'flags': ()},
    'Test 12-modulus': {'reduced_modulus_GPa': 310.24574609686175, 'reduced_modulus_err_GPa':
            1.3310712437838628, 'contact_nm': 1.4845854865700663, 'contact_err_nm':
            0.05927861091927937, 'rms_residual_mN': 0.0024565834471812, 'max_h_over_d':
            3.262908288036839, 'hertz_exponent': 1.5801132967690448, 'hertz_radius_nm':
            177.59013590464573, 'points': 759, 'flags': ()},
    'Test 7-surface-index-joint': {'d_nm': 5.175367932759884, 'd_err_nm': 1.4722070191573873,
            'global_d_nm': 5.175367932759884, 'global_d_err_nm': 1.4722070191573873,
            'pointwise_d_nm': 5.1610941897118225, 'contact_nm': 1.23224797934482, 'contact_err_nm':
            0.05339126266927841, 'reduced_modulus_GPa': 395.82697900027534,
            'reduced_modulus_err_GPa': 6.898156996515787, 'rms_residual_mN': 0.0024903772557162067,
            'max_h_over_d': 6.069662822055323, 'limit_displacement_nm': 10.0, 'hertz_exponent':
            1.5860882493595674, 'hertz_radius_nm': 186.089711431888, 'points': 927, 'flags':
            # The window reaches h/d = 6.07 past the P0 model's max_h_over_d = 6: recorded
            # with the warning only; since the "beyond model" flag it is also flagged.
            ('degenerate', 'beyond model')},
}


@pytest.fixture(scope="module")
def curves(tungsten_curves):
    by_name = {c.name: c for c in tungsten_curves}
    return {"syn-b": synthetic_bluntness(), "syn-m": synthetic_modulus(),
            **{t: by_name[t] for t in ("Test 3", "Test 7", "Test 12")}}


def _numbers(fit) -> dict:
    """The recorded quantities of a fit (those its reference holds)."""
    return {"hertz_radius_nm": fit.hertz.radius_nm, "points": int(fit.depth_nm.size),
            "flags": tuple(fit.flags)}


def _call(kind, curve, keywords, path):
    """The fit of one case by `path`: "keywords", "options" (a CurveOptions holding the
    preparation and window keywords) or "model" (the deprecated spelling)."""
    keywords = dict(keywords)
    if path == "options":
        names = CurveOptions.field_names()
        options = CurveOptions(**{k: keywords.pop(k) for k in names if k in keywords})
        keywords["options"] = options
    elif path == "model":
        keywords["model"] = "td" if keywords.pop("tangential", True) else "no-td"
    material = keywords.pop("material", None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if kind == "b":
            return fit_bluntness(curve, material, **keywords)
        return fit_modulus(curve, keywords.pop("bluntness_nm"), material, **keywords)


def _check(fit, reference):
    degenerate = "degenerate" in reference["flags"]
    for key, expected in reference.items():
        got = _numbers(fit)[key] if key in ("hertz_radius_nm", "points", "flags") \
            else getattr(fit, key)
        if expected is None or isinstance(expected, (int, tuple)):
            assert got == expected, key
            continue
        if "_err_" in key:
            rel = DEGENERATE_ERROR if degenerate else (
                PROFILE_ERROR if key in PROFILE_KEYS else ERROR)
        elif key == "hertz_exponent":
            rel = EXPONENT
        else:
            rel = DEGENERATE_VALUE if degenerate else VALUE
        assert got == pytest.approx(expected, rel=rel), key


def test_every_case_has_a_reference():
    assert [c[0] for c in CASES] == list(REFERENCES)


@pytest.mark.parametrize("name, curve, kind, keywords", CASES, ids=[c[0] for c in CASES])
def test_keywords_and_options_reproduce_the_recorded_fits(curves, name, curve, kind, keywords):
    by_keywords = _call(kind, curves[curve], keywords, "keywords")
    by_options = _call(kind, curves[curve], keywords, "options")
    assert by_keywords.tangential is keywords.get("tangential", True)
    _check(by_keywords, REFERENCES[name])
    # The two paths are one computation: identical to the last bit.
    assert by_options.summary() == by_keywords.summary()
    assert np.array_equal(by_options.residuals_mN, by_keywords.residuals_mN)


@pytest.mark.parametrize("name", ["syn-no-td-pointwise", "syn-modulus-no-td-h0",
                                  "Test 3-issue12-keywords"])
def test_the_deprecated_model_keyword_reproduces_them_too(curves, name):
    _, curve, kind, keywords = next(c for c in CASES if c[0] == name)
    by_model = _call(kind, curves[curve], keywords, "model")
    _check(by_model, REFERENCES[name])
    assert by_model.summary() == _call(kind, curves[curve], keywords, "keywords").summary()
