"""Cases that random searches against the oracle found the planner wrong on, and hand
cases derived from them: cones cut short, blocked expand paths reported as valid, optima
missed, and ties that rounding decided differently in a rotated frame. Each test failed
before its fix."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
import shapely
from oracle import build_model, check_grip
from oracle_compare import (
    cone_not_maximal,
    cone_problems,
    disagreements,
    index_features,
    strict_model,
)
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon

import planner


def plan(geom: Any, com: tuple[float, float] | None = None, **kw: Any) -> dict[str, Any]:
    return planner.plan(geom, params=planner.PlanParams(**kw), com=com).to_json()


def test_a_cone_reaching_the_friction_arc_end_is_reported_whole() -> None:
    """Found by a long random search: the pencil through F, the vertex binding a perturbed
    optimum, is valid from the line through F and C (below it the line misses edge B->C)
    up to the friction cone's edge at B->C. The arc's end was once lost to rounding when
    the events were unwrapped into the arc, and the cone stopped at its first event."""
    a, b = (0.1340286687606922, 0.6084259475791218), (-0.21498164366725, -0.9733715085041734)
    c = (0.3367933454025147, -8.249057848426372e-17)
    f = (1.1571530322158452, 0.1403127279458584)
    island = [(0.5663043278162796, 0.5264551520558189), (0.834373809125806, 0.1145770980834567),
              f, (1.0377944164736261, 0.7382008947497266)]
    geom = MultiPolygon([Polygon([a, b, c]), Polygon(island)])
    kw = {"mu": 1.0645712022294087, "epsilon": 0.0, "max_opening": 21.93680391565995,
          "corner_angle_deg": 0.0, "mode": "squeeze"}
    com = (1.0451978926593373, 0.16050880039427207)
    doc = plan(geom, com=com, **kw)
    # hand-derived: the line F-C, and the inward normal of B->C reversed, plus atan(mu)
    line_fc = math.degrees(math.atan2(f[1] - c[1], f[0] - c[0]))
    normal_bc = math.degrees(math.atan2(c[0] - b[0], -(c[1] - b[1])))
    arc_end = normal_bc - 180.0 + math.degrees(math.atan(kw["mu"]))
    cones = [cone for pr in doc["pairs"] if set(pr["features"]) == {"r0e0", "r0e1"}
             for cone in pr["cones"] if np.allclose(cone["apex"], f)]
    assert len(cones) == 1
    assert cones[0]["theta_min_deg"] == pytest.approx(line_fc, abs=1e-6)
    assert cones[0]["theta_max_deg"] == pytest.approx(arc_end, abs=1e-6)
    params = planner.PlanParams(**kw)
    model = build_model(geom, com=com, corner_angle_deg=0.0)
    assert not disagreements(model, doc, params)


# Cases a long random search against the oracle once failed on, checked the same way.
FOUND_CASES = {
    # the optimum lies on the line through the apex and a contact piece's end, and that
    # line came twice, one ulp apart; the copy, invalid by rounding, ended the cone there
    "optimum on a doubled event": (
        "MULTIPOLYGON (((84.22177263119062 73.48215639888893, -85.94162610681322 "
        "138.78173127920465, -116.51470157582834 4.210839727852704, -11.925016075766479 "
        "-184.62677554612736, 72.84746472623885 -219.01088299243503, 168.8983161514624 "
        "-68.56108430437314, 114.42354066440416 -2.8025684564353912e-14, 84.22177263119062 "
        "73.48215639888893)), ((416.88267532225984 4.817283619117369, 294.69972592887547 "
        "5.525261188002617, 278.07729517250385 -75.96598079703239, 364.39817729171745 "
        "-101.97794091346462, 416.88267532225984 4.817283619117369)))",
        (-116.51470157582834, -219.01088299243503),
        {"mu": 1.0, "epsilon": 12.845673458547754, "max_opening": 513.8269383419101,
         "corner_angle_deg": 0.0, "mode": "both"},
    ),
    # expand between two corners of a dented hole: the segment lies in the material from
    # end to end and was reported as a valid grip
    "expand segment inside the material": (
        "POLYGON ((233.86066022535277 -76.82419314640053, 197.34365029789535 "
        "38.240001161087356, 10.946635699791749 114.61661935688439, -74.81071312343052 "
        "229.23552498264647, -208.54447672987578 23.39771991798402, -56.956145720634645 "
        "-77.76741621823543, -10.134708408723311 -199.01323663684747, 233.86066022535277 "
        "-76.82419314640053), (12.243786559921004 -78.45797867346029, 76.17466359960144 "
        "4.451747494022333, 34.17450924295325 32.87294977498381, 7.967664089512965 "
        "75.07412600395499, -89.97809595151092 1.9855097432879236, 12.243786559921004 "
        "-78.45797867346029))",
        None,
        {"mu": 0.25, "epsilon": 0.0, "max_opening": 307.8633248021777, "corner_angle_deg": 0.0,
         "mode": "expand"},
    ),
    # expand chords of vanishing width at a triangular hole's sharp corner: the friction
    # and torque optima shared their contacts within 10 tol and were merged into one
    # grip, though the torque optimum had delta 0 and the merged grip 0.27
    "two optima at a sharp corner": (
        "POLYGON ((-61.11232528246389 52.09496366588411, -124.72728495099098 "
        "-19.349696932781125, -170.679229393663 -157.2703222820902, -13.68169518886096 "
        "-156.7561542263764, 74.18286205925718 -11.040968105072157, 1.6820449495356289 "
        "100.91998235804506, -61.11232528246389 52.09496366588411), (39.13494982717766 "
        "22.213862834371852, -21.772430132802146 52.40911646643446, -5.581891509414771 "
        "-60.55854418432065, 39.13494982717766 22.213862834371852))",
        None,
        {"mu": 0.6676469857741967, "epsilon": 17.791829391666283,
         "max_opening": 3558.3658783332567, "corner_angle_deg": 0.0, "mode": "both"},
    ),
    # the cone's apex is a contact piece's end, so the pencil's lines through it have
    # their offset at the valid range's end; computed another way, it fell an ulp
    # outside, and the cone stopped at the optimum
    "apex at a piece's end": (
        "MULTIPOLYGON (((-1.1171789078253718 4.864342461673388, -10.934432099075464 "
        "1.067820220542766, -2.856020719799984 -3.258975824680349, -2.8726674004794237 "
        "-9.365849637566036, 1.8063182300086504 -3.526730527264369, 8.815453971844732 "
        "0.7935518390576818, 5.0942905207877605 9.67404727553577, -1.1171789078253718 "
        "4.864342461673388)), ((17.787223932021057 6.383453994217568, 13.250588057385869 "
        "0.8593309960944637, 21.17693915630675 2.8254200834379306, 17.787223932021057 "
        "6.383453994217568)))",
        None,
        {"mu": 1.3598546393948379, "epsilon": 0.746634539346401,
         "max_opening": 373.3172696732005, "min_opening": 5.599759045098008,
         "corner_angle_deg": 0.0, "mode": "squeeze", "rank_by": "torque"},
    ),
    # the least delta on the max-opening curve lies 0.2 degrees inside the friction arc,
    # within the last of the 64 sampled intervals: the samples showed no interior dip and
    # the minimum was missed (48.55089 reported, 48.55015 exists)
    "opening-curve minimum next to the arc's end": (
        "POLYGON ((-41.34876543607017 198.5699300259865, -44.35698318985084 62.64715997487203, "
        "-128.76171294110344 32.1209494536913, -133.29143162392972 -102.40296931458009, "
        "-34.832782325277456 -106.47078728600836, 164.4194810975214 -143.7119672222826, "
        "179.33769252752856 51.670427186441486, 59.067433883443066 48.81006196203705, "
        "-41.34876543607017 198.5699300259865))",
        (-133.29141298978183, -143.7119672222826),
        {"mu": 1.0319952272503206, "epsilon": 9.271329277974816,
         "max_opening": 231.78323194937042, "corner_angle_deg": 0.0, "mode": "squeeze"},
    ),
    # a hole touching its own outer ring at a corner: the hole's contacts there were
    # given the outer ring's whole wedge, which holds the hole, and lost their grips
    "hole touching the outer ring": (
        "POLYGON ((-47.54809471616708 232.3557158514987, -15.072142074250634 "
        "251.1057158514987, -90.07214207425062 381.0095264191645, 72.30762113533164 "
        "474.7595264191645, 147.30762113533163 344.8557158514987, 212.25952641916453 "
        "382.3557158514987, 231.00952641916453 349.8797632095822, 101.10571585149872 "
        "274.8797632095822, 119.8557158514987 242.4038105676658, 87.37976320958226 "
        "223.6538105676658, 143.62976320958225 126.22595264191644, 46.2019052838329 "
        "69.97595264191645, -47.54809471616708 232.3557158514987), (82.35571585149872 "
        "307.3557158514987, 49.87976320958228 288.6057158514987, 68.62976320958228 "
        "256.1297632095822, 101.10571585149872 274.8797632095822, 82.35571585149872 "
        "307.3557158514987))",
        None,
        {"mu": 0.6, "epsilon": 0.0, "max_opening": 258.3327212348429, "corner_angle_deg": 45.0,
         "mode": "expand"},
    ),
    # a union of triangles, as shapely left it: three outer-ring points and a hole's
    # corner within 4e-15 of (6.5, 0), where the hole touches the outer ring. The points
    # were three edges of 1e-15 with noise for normals; the hole, touching the outer ring
    # only within the slack, was taken for enclosed, out of every squeeze jaw's reach
    "a hole touching its outer ring through float noise": (
        "POLYGON ((2.2513916239357754 3.224875414407907, 3.933742545184697 4.3993110634292725, "
        "3.00001 6, 6.226691085461621 6, 6.5 6, 6.5 1e-15, 6.5 0, 6.499999999999999 "
        "1.4697481299165543e-15, 0.1120507978422656 3.5, 2.2513916239357754 3.224875414407907), "
        "(6.499999999999998 3.333311111259257e-15, 4.167971992791326 3.997773720282641, "
        "2.39296612529865 3.20666857913286, 4 3, 6.499999999999998 3.333311111259257e-15))",
        None,
        {"mu": 0.3, "epsilon": 0.0, "max_opening": 87.63897250045075, "corner_angle_deg": 10.0,
         "mode": "both", "rank_by": "torque"},
    ),
    # the best axis runs up from the spike's tip at (5.0000001, 0) through the reflex
    # corner (5, 7) and on beside the edge x = 5 above it, passing its top vertex 1.3e-8
    # outside. The vertex rule blocked every line within 2 tol of a vertex whose wedge
    # its direction entered, so the valid directions began 1.6e-6 degrees later, at no
    # event the search tries: phi 21.4 degrees reported where 17.29 exists
    "a line passing a vertex just outside it": (
        "POLYGON ((5.0000001192092896 1e-300, 1.6642564563414761 7.148021891256569, "
        "0.8206162423328136 8, 5 7, 5 7.755645353141523, 7.5 6.565172866851316, "
        "5.289246035726991 6.295148231499252, 7.257003908612254 1.5, 2.2750323781869706 "
        "6.531209527266287, 3.5 5, 5.0000001192092896 1e-300))",
        (2.5381286447697393, 2.8678264533681483),
        {"mu": 1.3040001099991472, "epsilon": 0.0, "max_opening": 8.337449677485344,
         "corner_angle_deg": 0.0, "mode": "squeeze", "rank_by": "torque"},
    ),
    # a squeeze grip of the least width across a tip, 3e-8 wide near coordinates of 10:
    # its contacts, as doubles, fix its axis to 3e-7 rad only, which moved its jaw path
    # 2e-8 into a vertex 0.02 away, where tol is 3e-11 (an oracle fault: it now allows
    # for that turn)
    "a grip of the least width at a tip": (
        "MULTIPOLYGON (((9.999119504252228 -4.990038839061728, 9.990094240608794 "
        "-4.998630353737803, 9.99701793614589 -5.005698740805771, 10.004975922676229 "
        "-5.004390103688653, 10.008566211444336 -4.999984793759422, 9.999119504252228 "
        "-4.990038839061728), (10.003344384843643 -4.997984373369563, 9.997234005604291 "
        "-4.999607026356282, 9.99911524258854 -5.003695506367495, 10.004491746101996 "
        "-5.002578047881934, 10.003344384843643 -4.997984373369563)), "
        "((10.000699475752942 -5.000822044160625, 10.000528739107157 "
        "-5.001609935946365, 10.001423283886526 -5.000876180419846, 10.000699475752942 "
        "-5.000822044160625)), ((10.016856928507488 -4.9984816655749365, "
        "10.01508928961077 -5.002098677853543, 10.018412411535435 -5.000939927472992, "
        "10.016856928507488 -4.9984816655749365)))",
        None,
        {"mu": 1.0, "epsilon": 0.0, "max_opening": 0.3235971766353216,
         "corner_angle_deg": 20.0, "mode": "both"},
    ),
    # a slice of a real part file, off its com and simplified: its top and left edges
    # are square to 3e-10 rad past the friction bound at mu = 1,
    # inside the friction test's 1e-9 slack, but the friction arcs of the early verdicts
    # kept a slack of 1e-12, found no arc, and gave "friction" where a grip exists
    "a pair within the friction slack of square": (
        "POLYGON ((0.0343464221060276 1.8827978014945983, 0.0036375393276103 "
        "10.043064079284669, 1.8827978014945983 11.965653638839722, 10.043064079284669 "
        "11.996362524032593, 11.965653638839722 10.11720235824585, 11.996362524032593 "
        "1.9569356036186218, 10.11720235824585 0.0343464221060276, 6.0546875 0, 6 "
        "0.5546875, 5.9453125 -5.463696029013219e-16, 1.9569356036186218 "
        "0.0036375393276103, 0.0343464221060276 1.8827978014945983))",
        (6.000000004758689, 6.0024907321024665),
        {"mu": 1.0, "epsilon": 0.33925693293831494, "max_opening": 6.785138658766299,
         "corner_angle_deg": 0.0, "mode": "squeeze", "rank_by": "torque"},
    ),
    # a slice of a real part file, off its com and simplified, with diamond holes: an
    # expand grip from one corner of a hole to the next runs along the edge between them,
    # leaving each corner exactly along a side of its notch. The two sides, one direction
    # computed along two paths, crossed by an ulp, the pair's arcs came out empty, and
    # the pair had "accessibility" where its mirror image in the other hole had the grip
    "a grip along a hole's edge, from corner to corner": (
        "MULTIPOLYGON (((-2.5 -1.24291015625, -2.5 1.25, -0.7479271748704744 1.25, "
        "-0.7479271748704744 -1.25, -2.5 -1.24291015625), (-2.114000082015991 -1, "
        "-2.246999979019165 -0.8670000433921814, -2.379999876022339 -1, "
        "-2.246999979019165 -1.1330000162124634, -2.114000082015991 -1), "
        "(-2.114000082015991 1, -2.246999979019165 1.1330000162124634, "
        "-2.379999876022339 1, -2.246999979019165 0.8670000433921814, "
        "-2.114000082015991 1), (-0.9889999628067017 -1, -1.121999979019165 "
        "-0.8670000433921814, -1.2549999952316284 -1, -1.121999979019165 "
        "-1.1330000162124634, -0.9889999628067017 -1), (-0.9889999628067017 1, "
        "-1.121999979019165 1.1330000162124634, -1.2549999952316284 1, "
        "-1.121999979019165 0.8670000433921814, -0.9889999628067017 1)), "
        "((-0.3710728540785158 -1.25, -0.3710728540785158 1.25, 2.45375 1.25, 2.45375 "
        "-1.25, -0.3710728540785158 -1.25), (0.136000007390976 -1, 0.003000000026077 "
        "-0.8670000433921814, -0.1299999952316284 -1, 0.003000000026077 "
        "-1.1330000162124634, 0.136000007390976 -1), (0.136000007390976 1, "
        "0.003000000026077 1.1330000162124634, -0.1299999952316284 1, 0.003000000026077 "
        "0.8670000433921814, 0.136000007390976 1), (1.2610000371932983 -1, "
        "1.128000020980835 -0.8670000433921814, 0.9950000643730164 -1, "
        "1.128000020980835 -1.1330000162124634, 1.2610000371932983 -1), "
        "(1.2610000371932983 1, 1.128000020980835 1.1330000162124634, "
        "0.9950000643730164 1, 1.128000020980835 0.8670000433921814, 1.2610000371932983 "
        "1)))",
        (-0.007842846918188272, 6.181753130284449e-05),
        {"mu": 0.0, "epsilon": 0.0, "max_opening": 2.219536494405983, "corner_angle_deg": 20.0,
         "mode": "expand"},
    ),
    # the only accessible grip of a pair runs up the right edge and leaves a chamfer's
    # corner at 45 degrees plus 1.7e-11 rad, past the cone at mu = 1 by less than the
    # angular slack: the planner's arcs are exact and it finds none, which
    # docs/grip-model.md allows (an oracle fault: it asked for that grip)
    "a grip only within the angular slack of a cone": (
        "POLYGON ((10 12.629481384502201, 9.66107572962801 12.96840565486236, "
        "7.197795608198319 12.96840565481937, 5.8984315935008755 11.669041640076568, "
        "7.197795608243676 10.369677625379124, 9.661075729673366 10.369677625422115, 10 "
        "10.70860189576058, 10 0, 0 0, 0 20, 3 20, 3 19, 5.00001 19, 5.00001 20, 10 20, "
        "10 12.629481384502201))",
        None,
        {"mu": 1.0, "epsilon": 0.0, "max_opening": 223.60679774997897,
         "min_opening": 2.5987280294402453, "corner_angle_deg": 0.0, "mode": "squeeze"},
    ),
    # epsilon is half of one chamfer's length and 9.6e-9 more than half of another's:
    # that one has no contact region under the planner's stay-out (disks shrunk by 1e-13
    # of the diagonal), while the oracle, whose slack is 1e-9 of it, took its middle
    # (an oracle fault: a pair whose every grip lies in the oracle's slack band now counts
    # only if the search with the planner's margins finds one)
    "a chamfer 2e-8 shorter than twice epsilon": (
        "POLYGON ((0 3.5969055652618485, 0.003429415053688 10.042008590698241, "
        "1.912406647205353 11.981933212280273, 10.042008590698241 11.996570682525634, "
        "11.981933212280273 10.087593460083008, 11.996570682525634 1.9579911470413207, "
        "10.087593460083008 0.0180665524676442, 1.920642113685608 0.014283268712461, 0 "
        "3.5969055652618485))",
        (1.912406647205353, 11.981933212280273),
        {"mu": 2.3930684459576437, "epsilon": 1.3608362845347115,
         "max_opening": 169.55616173057797, "corner_angle_deg": 0.0, "mode": "squeeze"},
    ),
    # an expand grip from one corner of a square hole (float32 coordinates) to the next:
    # the axis with phi 0 passes within tol of both corners, which are the contacts, so
    # the line through p and q has phi 1.8e-6 degrees (an oracle fault: measures
    # recomputed from p and q now allow for that tilt at vertex contacts)
    "a grip between two vertices, on an axis within tol of both": (
        "POLYGON ((0 25.39999771118164, 0 279.3999938964844, 7.439486503601074 "
        "297.3605041503906, 25.39999771118164 304.8000183105469, 177.8000030517578 "
        "304.8000183105469, 195.76051330566406 297.3605041503906, 203.1999969482422 "
        "279.3999938964844, 203.1999969482422 25.39999771118164, 195.76051330566406 "
        "7.4394941329956055, 177.8000030517578 0, 12.69999885559082 3.402963161468506, "
        "0 25.39999771118164), (45.371234239747565 49.240667139698175, "
        "38.43169995624909 53.2472069875503, 34.425160108396966 46.307680333446356, "
        "41.364690577198175 42.30113759607688, 45.371234239747565 49.240667139698175))",
        (132.49250920577214, 205.0200425116562),
        {"mu": 1.1859847044144674, "epsilon": 3.6632402312962675,
         "max_opening": 3663.2402312962677, "corner_angle_deg": 20.0, "mode": "expand",
         "rank_by": "torque"},
    ),
    # grips of the least width (0.02) on a part drawn at 1e9: contacts rounded to doubles
    # are known to 1e-7 there, so a width read 1e-5 of itself below the least and an axis
    # 1e-5 rad past a cone's edge (an oracle fault: its validity check now allows that)
    "grips of the least width at 1e9": (
        "MULTIPOLYGON (((999992710.2173017 -500003291.81572205, 1000004222.6585176 "
        "-500008456.40016556, 1000009347.3364078 -499996446.5084664, 999992770.2733321 "
        "-499994698.0487236, 999992710.2173017 -500003291.81572205), (999997897.3830149 "
        "-499996828.6280211, 999995462.5566312 -499999283.8458515, 999999485.740835 "
        "-500002936.3952867, 1000002008.4896643 -499999974.6, 999997897.3830149 "
        "-499996828.6280211)), ((999998797.4972533 -499999260.98447645, "
        "999998321.5567055 -499999564.7296869, 999998761.0059736 -500000062.425905, "
        "999998797.4972533 -499999260.98447645)))",
        (999992498.2826887, -500008795.6003905),
        {"mu": 1.0, "epsilon": 1079.451210743281, "max_opening": 6476.7072644596865,
         "corner_angle_deg": 0.0, "mode": "expand"},
    ),
    # an expand grip of the least width, 2e-5 wide, at a part drawn at 1e4: its phi,
    # recomputed from its contacts as doubles, is 1e-6 degrees off (an oracle fault: the
    # measures now allow for the turn that rounding the contacts gives the axis)
    "a narrow grip far from the origin": (
        "MULTIPOLYGON (((9997.7781103194 -4991.36308167415, 9998.473426844575 "
        "-5008.548777042655, 10008.093040572945 -5000, 9997.7781103194 "
        "-4991.36308167415), (9999.706712034298 -4999.200596299954, 9998.344340174692 "
        "-5000.343734088296, 9999.51281691622 -5001.449635089666, 10001.431147271418 "
        "-5000.199151950888, 9999.706712034298 -4999.200596299954)), "
        "((9999.275194180082 -5000.6128967704135, 10000.321528319619 "
        "-5000.342811460607, 10000.120238057221 -4999.654204054095, 9999.275194180082 "
        "-5000.6128967704135)))",
        None,
        {"mu": 1.3891075461789524, "epsilon": 0.10021800130647518,
         "max_opening": 200.43600261295038, "corner_angle_deg": 20.0, "mode": "expand"},
    ),
}


def _against_the_oracle(geom: Any, com: tuple[float, float] | None, **kw: Any
                        ) -> tuple[dict[str, Any], Any, list[str]]:
    """``geom`` planned with ``kw``: the result, the oracle's model and its complaints."""
    params = planner.PlanParams(**kw)
    doc = planner.plan(geom, params=params, com=com).to_json()
    model = build_model(geom, com=com, corner_angle_deg=params.corner_angle_deg)
    return doc, model, disagreements(model, doc, params)


def _from_hex(wkb_hex: str) -> Any:
    """A slice given as hex WKB: exact, as WKT with 16 or 17 digits is not."""
    return shapely.from_wkb(bytes.fromhex(wkb_hex))


def _cone_at(pairs: list[dict[str, Any]], apex: list[float]) -> tuple[dict[str, Any],
                                                                     dict[str, Any]]:
    """The first pair with a cone at ``apex``, and that cone."""
    for pair in pairs:
        for cone in pair["cones"]:
            if cone["apex"] == pytest.approx(apex):
                return pair, cone
    raise AssertionError(f"no cone at {apex}")


@pytest.mark.parametrize("name", sorted(FOUND_CASES))
def test_found_cases_agree_with_the_oracle(name: str) -> None:
    text, com, kw = FOUND_CASES[name]
    *_, problems = _against_the_oracle(shapely.from_wkt(text), com, **kw)
    assert not problems, "\n".join(problems)


def test_an_expand_path_that_starts_into_the_material_is_blocked() -> None:
    """A hole with a dent: the segment between its two sharp corners (50, 0) and (0, 50),
    reflex vertices of the material, runs through the material of the dent from end to
    end. It crosses no edge and passes no other vertex, so only the rule on the contacts'
    own reflex ends can refuse it: the jaw would leave each corner into the material."""
    outer = [(-100.0, -100.0), (100.0, -100.0), (100.0, 100.0), (-100.0, 100.0)]
    hole = [(50.0, 0.0), (10.0, 10.0), (0.0, 50.0), (-50.0, -50.0)]
    geom = Polygon(outer, [hole])
    kw = {"mu": 0.25, "epsilon": 0.0, "max_opening": 300.0, "corner_angle_deg": 0.0,
          "mode": "expand"}
    doc = plan(geom, **kw)
    ids = {tuple(f["start"]): f["id"] for f in doc["features"] if f["kind"] == "reflex"}
    corners = {ids[(50.0, 0.0)], ids[(0.0, 50.0)]}
    (pair,) = [pr for pr in doc["pairs"] if set(pr["features"]) == corners]
    assert pair["grips"] == [] and pair["reason"] == "accessibility"
    # the other corner pairs of the hole see each other through it
    others = [pr for pr in doc["pairs"] if set(pr["features"]) <= set(ids.values())
              and set(pr["features"]) != corners]
    assert others and all(pr["grips"] for pr in others)
    model = build_model(geom, com=None, corner_angle_deg=0.0)
    assert not disagreements(model, doc, planner.PlanParams(**kw))


def test_an_expand_path_across_a_convex_hole_is_clear() -> None:
    """The same corners once the dent is pushed out to (30, 30): the hole is convex and the
    segment between them runs through it."""
    outer = [(-100.0, -100.0), (100.0, -100.0), (100.0, 100.0), (-100.0, 100.0)]
    geom = Polygon(outer, [[(50.0, 0.0), (30.0, 30.0), (0.0, 50.0), (-50.0, -50.0)]])
    kw = {"mu": 0.25, "epsilon": 0.0, "max_opening": 300.0, "corner_angle_deg": 0.0,
          "mode": "expand"}
    doc = plan(geom, **kw)
    ids = {tuple(f["start"]): f["id"] for f in doc["features"] if f["kind"] == "reflex"}
    (pair,) = [pr for pr in doc["pairs"]
               if set(pr["features"]) == {ids[(50.0, 0.0)], ids[(0.0, 50.0)]}]
    grip = next(g for g in pair["grips"] if not g["perturbed"])
    assert {tuple(grip["p"]), tuple(grip["q"])} == {(50.0, 0.0), (0.0, 50.0)}
    model = build_model(geom, com=None, corner_angle_deg=0.0)
    assert not disagreements(model, doc, planner.PlanParams(**kw))


def test_every_cone_of_a_star_is_valid_and_whole() -> None:
    """Cones through a contact piece's end were once lost when the apex's offset missed the
    valid range's end by an ulp: each sampled axis must be a grip, and one step beyond
    either end must not be."""
    from gripwatch.bench.shapes import star

    geom = star(35)
    params = planner.PlanParams(mu=0.5, epsilon=0.5, max_opening=150.0)
    doc = planner.plan(geom, params=params).to_json()
    model = build_model(geom, com=None, corner_angle_deg=params.corner_angle_deg)
    ids, problems = index_features(model, doc)
    cones = [(pr, cone) for pr in doc["pairs"] for cone in pr["cones"]]
    assert len(cones) >= 90
    for pr, cone in cones:
        ia, ib = ids[pr["features"][0]], ids[pr["features"][1]]
        problems += cone_problems(model, cone, ia, ib, params, pr["mode"], str(pr["features"]))
        problems += cone_not_maximal(model, cone, ia, ib, params, pr["mode"], str(pr["features"]))
    assert not problems, "\n".join(problems[:5])


def test_an_expand_path_from_where_two_rings_touch_is_blocked() -> None:
    """An L and a diamond touch at X = (4, 0), a corner of the L's horizontal leg. With the
    com on the segment from X to the L's reflex corner R = (1, 1), that segment would be
    the torque optimum of the pair (diamond edge ending at X, R): delta 0. But it runs
    through the leg from end to end: leaving X it enters the L's wedge there (90 to 180
    degrees, at 161.6 degrees), which only the diamond's contact piece, carrying the L's
    wedge at X, can see."""
    l_shape = Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)])
    diamond = Polygon([(4, 0), (5, -1), (6, 0), (5, 1)])
    geom = MultiPolygon([l_shape, diamond])
    com = (2.5, 0.5)
    kw = {"mu": 1.0, "epsilon": 0.0, "corner_angle_deg": 0.0, "max_opening": 100.0,
          "mode": "expand"}
    doc = plan(geom, com=com, **kw)
    through = [g for pr in doc["pairs"] for g in pr["grips"]
               if {tuple(g["p"]), tuple(g["q"])} == {(4.0, 0.0), (1.0, 1.0)}]
    assert through == []
    model = build_model(geom, com=com, corner_angle_deg=0.0)
    assert not disagreements(model, doc, planner.PlanParams(**kw))


def test_a_stationary_chord_at_the_max_opening_gives_one_grip_in_any_frame() -> None:
    """Two ties that rounding decided differently once the part was rotated.

    A step whose two facing edges meet the vertical chord x = 187.5 of exactly the max
    opening, both ends at reflex corners. Tilting it lengthens the chord, so the opening
    slack (1e-12 of the width) allows a tilt of about 1e-6 rad: in a rotated frame the
    torque optimum found such a tilt, 1e-7 better in delta, and the pair listed two grips
    where the unrotated frame listed one. Within 10 tol of the least delta the friction
    optimum serves both, in every frame.

    And the top edge, (187.5, 337.5) -> (150, 337.5), is exactly 2 epsilon long between two
    corners: its one allowed contact, the middle, was lost to rounding in the rotated
    frame. The stay-out disks now shrink by a margin of the slice's scale."""
    geom = shapely.from_wkt(
        "POLYGON ((375 37.5, 187.5 37.5, 187.5 150, 150 150, 150 187.5, 150 262.5, "
        "150 337.5, 187.5 337.5, 187.5 262.5, 225 262.5, 225 225, 375 225, 375 37.5), "
        "(215.625 178.125, 159.375 178.125, 159.375 159.375, 215.625 159.375, "
        "215.625 178.125))")
    kw = {"mu": 1.0, "epsilon": 18.75, "max_opening": 112.5, "corner_angle_deg": 0.0}
    counts = []
    for angle_rad in (0.0, 0.7371):
        turned = affinity.rotate(geom, angle_rad, origin=(0, 0), use_radians=True)
        doc = plan(turned, **kw)
        counts.append(sorted(len(pr["grips"]) for pr in doc["pairs"]))
        step = [pr for pr in doc["pairs"] if set(pr["features"]) == {"r0e3", "r0e7"}]
        assert len(step) == 1 and len(step[0]["grips"]) == 1
    assert counts[0] == counts[1]


def test_a_chord_square_to_an_edge_at_the_max_opening_is_kept_in_any_frame() -> None:
    """From the edge x = 3 to the reflex corner (6, 7) the horizontal chord is exactly the
    max opening: the cosine equation's ratio is 1, which rounding put an ulp above in a
    rotated frame, and the pair lost its only grip there."""
    geom = shapely.from_wkt("MULTIPOLYGON (((5 0, 5 5, 8 5, 8 0, 5 0)), "
                            "((9 6, 6 6, 4 6, 3 6, 3 8, 6 8, 6 7, 9 7, 9 6)))")
    kw = {"mu": 0.6, "epsilon": 0.0, "max_opening": 3.0, "corner_angle_deg": 20.0}
    for angle_rad in (0.0, 0.7371):
        turned = affinity.rotate(geom, angle_rad, origin=(0, 0), use_radians=True)
        doc = plan(turned, **kw)
        kinds = {f["id"]: f["kind"] for f in doc["features"]}
        pairs = [pr for pr in doc["pairs"] if set(pr["features"]) == {"r1v2", "r1e4"}]
        assert {kinds[x] for x in pairs[0]["features"]} == {"edge", "reflex"}
        assert len(pairs[0]["grips"]) == 1, angle_rad
        assert pairs[0]["grips"][0]["width"] == pytest.approx(3.0, abs=1e-9)


def test_a_square_chord_between_two_edges_at_the_max_opening_is_one_grip_in_any_frame() -> None:
    """The chord x = 2 from (2, 9) to the corner (2, 4) is exactly the max opening and
    square to both edges; in a rotated frame the opening's rounding slack let the torque
    optimum tilt by 1e-7 rad for a delta 2e-7 better, 20 tol, and the pair listed two
    grips. A delta within 1e-6 of the diagonal is the same for any purpose."""
    geom = shapely.from_wkt("POLYGON ((8 5, 8 3, 3 3, 3 4, 2 4, 2 5, 0 5, 0 9, 4 9, 4 7, "
                            "5 7, 5 5, 8 5))")
    kw = {"mu": 1.5, "epsilon": 0.0, "max_opening": 5.0, "min_opening": 1.0,
          "corner_angle_deg": 100.0, "rank_by": "torque"}
    for angle_rad in (0.0, 0.7371):
        turned = affinity.rotate(geom, angle_rad, origin=(0, 0), use_radians=True)
        com = (-6.0 * math.sin(angle_rad), 6.0 * math.cos(angle_rad))  # (0, 6), turned
        doc = plan(turned, com=com, **kw)
        (pair,) = [pr for pr in doc["pairs"] if set(pr["features"]) == {"r0e8", "r0e4"}]
        assert len(pair["grips"]) == 1 and pair["grips"][0]["objective"] == "both", angle_rad


@pytest.mark.parametrize("normal_rad", [0.0, 1.0, -2.5, math.pi])
def test_beta_of_two_normals_pointing_the_same_way_is_plus_180(normal_rad: float) -> None:
    """A signed angle lies in (-180, 180]: the tie at 180 takes the plus sign, in the
    batched friction test and in the one-pair angles alike."""
    from planner.friction import pair_angles
    from planner.geometry import signed_angle

    angles = pair_angles(normal_rad, normal_rad, 1.5, 1.5, 0.7, 0.7)
    assert angles.beta == math.pi
    assert angles.gamma == pytest.approx(math.pi / 2)
    assert signed_angle(np.array([normal_rad + math.pi - normal_rad]))[0] == math.pi


@pytest.mark.parametrize("turn_deg", [0.0, 17.0, 30.0, 61.0, 90.0])
def test_a_chamfer_of_exactly_the_corner_angle_is_a_corner_in_any_frame(turn_deg: float) -> None:
    """Found by a random search on tessellated shapes: a rectangle with 45-degree
    chamfers (a buffer with one segment per quarter) at ``corner_angle_deg = 45``. Each
    chamfer vertex turns 45 degrees exactly; rounding made some of them 44.99999999999999
    and not corners, depending on the frame and on who computed the turn."""
    octagon = Polygon([(-8.0, -5.0), (8.0, -5.0), (10.0, -3.0), (10.0, 3.0), (8.0, 5.0),
                       (-8.0, 5.0), (-10.0, 3.0), (-10.0, -3.0)])
    geom = affinity.rotate(octagon, turn_deg, origin=(0.3, 0.1))
    params = planner.PlanParams(mu=0.25, epsilon=1.0, corner_angle_deg=45.0)
    assert len(planner.plan(geom, params=params).to_json()["corners"]) == 8
    # past the documented 0.05 degrees of slack (a single-precision export's rounding)
    steeper = planner.PlanParams(mu=0.25, epsilon=1.0, corner_angle_deg=45.06)
    assert len(planner.plan(geom, params=steeper).to_json()["corners"]) == 0


def test_an_edge_meant_square_but_off_by_float_noise_still_passes_the_friction_test() -> None:
    """Found by a random search on plates with slots: at ``mu = 1`` (cones of 45 degrees)
    two square edges sit exactly on the friction test's boundary ``|beta| = 90 deg``. The
    top edge here is off square by 1.7e-11 rad, the float noise of an exported part; the
    test's slack was 1e-12 rad, so that noise alone dropped the pair (left, top)."""
    square = Polygon([(0.0, 0.0), (10.0, 0.0), (10.0, 10.0 + 1.7e-10), (0.0, 10.0)])
    doc = plan(square, mu=1.0, epsilon=0.0)
    # every pair of the four edges: the adjacent ones at |beta| = 90, the opposite at 0
    assert doc["counts"]["pairs_total"] == 6
    assert doc["counts"]["pairs_friction_ok"] == 6
    tilted = plan(square, mu=0.999, epsilon=0.0)
    assert tilted["counts"]["pairs_friction_ok"] == 2


_PINCHED = Polygon(
    [(2.2513916239357754, 3.224875414407907), (3.933742545184697, 4.3993110634292725),
     (3.00001, 6.0), (6.226691085461621, 6.0), (6.5, 6.0), (6.5, 0.0),
     (0.1120507978422656, 3.5)],
    [[(6.5, 0.0), (4.167971992791326, 3.997773720282641), (2.39296612529865, 3.20666857913286),
      (4.0, 3.0)]],
)


def test_a_jaw_path_through_the_point_where_a_hole_touches_its_outer_ring_is_clear() -> None:
    """Found by a random search on unions of triangles: the hole touches its outer ring
    at (6.5, 0), a vertex of both. A squeeze ray from the hole through that point to the
    outside only touches the material there; each ring's own corner wedge says it enters
    it, and the blocked-pieces certificate took the crossing of the hole's chain there for
    an entry too. The pair (outer edge r0e5, hole edge r1e2) then had no grip."""
    params = planner.PlanParams(mu=0.3, epsilon=0.0, max_opening=87.6, corner_angle_deg=10.0)
    doc = planner.plan(_PINCHED, params=params).to_json()
    model = build_model(_PINCHED, com=None, corner_angle_deg=params.corner_angle_deg)
    problems = disagreements(model, doc, params)
    assert not problems, "\n".join(problems)
    entry = next(p for p in doc["pairs"] if p["features"] == ["r0e5", "r1e2"])
    (grip,) = entry["grips"]
    # the best axis runs from the outer ring's reflex corner along the hole's edge r1e3
    # into the pinch: q is the hole's corner, and the axis points at (6.5, 0)
    assert grip["p"] == pytest.approx([3.933742545184697, 4.3993110634292725], abs=1e-9)
    assert grip["q"] == pytest.approx([4.167971992791326, 3.997773720282641], abs=1e-9)
    to_pinch = math.degrees(math.atan2(0.0 - 3.997773720282641, 6.5 - 4.167971992791326))
    assert grip["theta_deg"] == pytest.approx(to_pinch, abs=1e-7)
    # and every axis through the pinch from the hole's corner round to the other contact
    # piece's far end is valid: a cone with its apex at the pinch
    assert any(c["apex"] == pytest.approx([6.5, 0.0]) and
               c["theta_max_deg"] - c["theta_min_deg"] > 9.0 for c in entry["cones"])


@pytest.mark.parametrize("start", range(7))
def test_points_closer_than_the_touching_slack_are_one_vertex(start: int) -> None:
    """A square whose corner (10, 10) came out of a boolean operation as three points
    1e-15 apart: they are one vertex, wherever the ring starts, and the square has its
    four edges, four corners and its two opposite pairs."""
    ring = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0 - 1e-15), (10.0, 10.0),
            (10.0 - 1e-15, 10.0 + 1e-15), (0.0, 10.0)]
    ring = ring[start % len(ring):] + ring[:start % len(ring)]
    doc = plan(Polygon(ring), mu=0.2, epsilon=0.5)
    assert [f["kind"] for f in doc["features"]] == ["edge"] * 4
    assert len(doc["corners"]) == 4
    assert doc["counts"]["pairs_total"] == 6 and doc["counts"]["pairs_friction_ok"] == 2


# Found by the random search over real part slices with exact parameters: a shared part
# file's screw thread, sliced off its com along its axis into two zigzag islands. In expand
# mode the planner reported grips between two consecutive roots of the thread (reflex
# corners 0.5 apart, the max opening), whose open segment runs through the tooth between
# them, inside the material. The axis passed within tol of both roots but farther than the
# own-corner wedge rule's band from them, so that rule, which sees the path leave each root
# into the material, did not apply, and no edge is crossed. The rule's band is now the
# touching slack: a line within tol of a contact's corner is a line through it.
THREAD_WKB = (
    "0106000000020000000103000000010000000C00000053515BFE436901C00000000000000000C17CED56"
    "E050E0BF0000000000000000EC722F5971E6ECBFE85B95B3E696CCBF9C7F6B71FD01DBBF000000000040"
    "DEBFEC722F5971E6ECBFA19E47AAB925E7BF9C7F6B71FD01DBBF000000000020EFBFEC722F5971E6ECBF"
    "50CF23D5DC92F3BF9C7F6B71FD01DBBF000000000090F7BFEC722F5971E6ECBF50CF23D5DC92FBBF9C7F"
    "6B71FD01DBBF000000000090FFBF53515BFE436901C000000000000000C053515BFE436901C000000000"
    "000000000103000000010000000C00000053515BFE43690140000000000000000053515BFE4369014000"
    "000000000000C0C2E9B4ABDF50E03F00000000000000C0EC722F5971E6EC3FB030DC4A226DFCBF9C7F6B"
    "71FD01DB3F000000000070F8BFEC722F5971E6EC3FB030DC4A226DF4BF9C7F6B71FD01DB3F0000000000"
    "70F0BFEC722F5971E6EC3FADF07C9044DAE8BF9C7F6B71FD01DB3F0000000000E0E0BFEC722F5971E6EC"
    "3F0C52350689B4D1BF9C7F6B71FD01DB3F0000000000009CBF53515BFE436901400000000000000000"
)


def test_an_expand_path_through_a_tooth_between_two_roots_is_blocked() -> None:
    *_, problems = _against_the_oracle(
        _from_hex(THREAD_WKB), (0.16261171056009882, -0.38067721878717253), mu=0.8884062549003476,
        epsilon=0.2261303256397811, max_opening=0.4999999951271449,
        corner_angle_deg=117.52215443700703, mode="expand", rank_by="torque")
    assert not problems, "\n".join(problems)


def test_a_squeeze_between_two_crests_just_wider_than_the_opening_is_refused() -> None:
    """Found by a random search over thread profiles: two crests 0.5 apart, squeezed on
    their outer flanks (which part downward, 0.25 across for 0.2 down), with the max
    opening 5e-9 below 0.5. Every axis that meets both flanks is at least 0.5 wide, so no
    grip exists; but the line just above the crests, within the touching slack of both,
    was taken as meeting them at a width 2.5 x 2e-9 narrower, and the grip was then
    reported at the crests themselves, 0.5 wide. The opening bounds now keep only a
    rounding slack: the touching slack is the pieces', not the opening's."""
    ring = [(3.7, 56.0), (3.45, 55.0), (3.2, 54.8), (2.95, 55.0), (2.7, 54.8), (2.45, 55.0),
            (2.2, 54.8), (2.2, 56.0), (2.45, 56.2), (2.7, 56.0), (2.95, 56.2), (3.2, 56.0),
            (3.45, 56.2)]
    kw = {"mu": 2.0, "epsilon": 0.25, "max_opening": 0.499999995, "corner_angle_deg": 120.0,
          "mode": "squeeze", "rank_by": "torque"}
    doc = plan(Polygon(ring), com=(2.2, 55.69991960771601), **kw)
    assert doc["grips"], "other pairs (a crest and the flat end, say) still grip"
    for grip in doc["grips"]:  # up to rounding, far below the 5e-9 at stake
        assert grip["width"] <= kw["max_opening"] + 1e-11, grip
    ids = {(tuple(f["start"]), tuple(f["end"])): f["id"] for f in doc["features"]
           if f["kind"] == "edge"}
    outer_flanks = {ids[((3.7, 56.0), (3.45, 56.2))], ids[((2.95, 56.2), (2.7, 56.0))]}
    (pair,) = [p for p in doc["pairs"] if set(p["features"]) == outer_flanks]
    assert pair["grips"] == []
    # and at an opening of 0.5 itself the pair grips at the crests
    wide = plan(Polygon(ring), com=(2.2, 55.69991960771601), **{**kw, "max_opening": 0.5})
    (pair,) = [p for p in wide["pairs"] if set(p["features"]) == outer_flanks]
    (grip,) = pair["grips"]
    ends = sorted([grip["p"], grip["q"]])
    assert np.allclose(ends, [[2.95, 56.2], [3.45, 56.2]], atol=1e-9, rtol=0.0)


def test_a_stay_out_disk_cuts_a_long_edge_where_it_meets_it() -> None:
    """Found by a random search over thin walls: an L of 0.01 mm sheet, 200 long, with
    epsilon equal to the wall. The disk of the outer corner cut the 200 long edge 4e-11
    short of the inner corner's height, as the textbook quadratic's b*b - 4ac cancels
    there, so that with mu = 0 the axis square to the edge through the inner corner missed
    the piece, and the one chosen within the touching slack was reported turned off the
    zero friction cone. The cut is exact to rounding now, and the grip is square."""
    from planner.stayout import _removed_intervals

    start, direction = np.array([[-0.005, 200.0]]), np.array([[0.0, -200.005]])
    lo, hi = _removed_intervals(start, direction, np.array([[-0.005, -0.005]]), 0.01)
    assert 200.0 - lo[0, 0] * 200.005 == pytest.approx(0.005, abs=1e-14)
    assert hi[0, 0] == pytest.approx(1.0 + 0.01 / 200.005, abs=1e-15)

    ring = [(0.005, 0.005), (100.0, 0.005), (100.0, -0.005), (-0.005, -0.005), (-0.005, 200.0),
            (0.005, 200.0)]
    kw = {"mu": 0.0, "epsilon": 0.01, "max_opening": 50.0, "corner_angle_deg": 45.0,
          "mode": "squeeze", "rank_by": "torque"}
    doc, _, problems = _against_the_oracle(Polygon(ring), None, **kw)
    assert not problems, "\n".join(problems)
    ids = {tuple(f["start"]): f["id"] for f in doc["features"]}
    outer_edge, inner_corner = ids[(-0.005, 200.0)], ids[(0.005, 0.005)]
    (pair,) = [p for p in doc["pairs"] if p["features"] == [outer_edge, inner_corner]]
    (grip,) = pair["grips"]
    # square to the edge through the corner, to the rounding of offsets of some 67 mm
    assert grip["q"] == [0.005, 0.005]
    assert grip["p"] == pytest.approx([-0.005, 0.005], abs=1e-13)


# Found by the random search over thin walls: a V of 0.01 sheet 1e4 from the origin, with
# the max opening exactly the wall. Only the axes square to a leg are then valid, to the
# opening's rounding slack, and the planner reports their cone through the V's far tip as
# one axis. The oracle held axes 0.001 deg beyond valid, as it widens the opening bounds
# by the contacts' rounding to doubles (4e-12 there, against the 1e-14 a tilt of 0.001 deg
# adds to this width). Its check that a cone goes on now asks for validity beyond that.
THIN_V_WKB = (
    "0103000000010000000A000000AB77786D9985C3C0E883AE3AFB1234409646212C9985C3C047E4945EE7"
    "12344042891A667F85C3C0CF2A74478355AC3F100C39120083C3C0C53980FE4107BB3FB352ED0E0083C3"
    "C051380D52EE77B83F1FA678AA8085C3C047471909AD29A73F89098F619A85C3C073F7710CB70434406D"
    "FCF3D30588C3C0836CE7BD2BFE1340B617D80B0788C3C02F8A9DA84F011440AB77786D9985C3C0E883AE"
    "3AFB123440"
)


def test_a_cone_at_an_exact_opening_far_from_the_origin_is_whole() -> None:
    geom, com = _from_hex(THIN_V_WKB), (-9994.260695123608, 11.58768258552055)
    kw = {"mu": 0.3, "epsilon": 0.005, "corner_angle_deg": 0.0, "mode": "squeeze",
          "rank_by": "torque"}
    doc, model, problems = _against_the_oracle(geom, com, max_opening=0.01, **kw)
    assert not problems, "\n".join(problems)
    # and a plainly short cone is still caught: the same cone, at a wider opening, cut to
    # its first half
    apex = [-10000.045530794387, 4.99821373677253]
    pair, _ = _cone_at(doc["pairs"], apex)
    ids, _ = index_features(model, doc)
    wide = planner.PlanParams(max_opening=0.0101, **kw)
    wide_doc = planner.plan(geom, params=wide, com=com).to_json()
    _, cone = _cone_at([p for p in wide_doc["pairs"] if p["features"] == pair["features"]], apex)
    assert cone["theta_max_deg"] - cone["theta_min_deg"] > 0.01
    half = {**cone, "theta_max_deg": 0.5 * (cone["theta_min_deg"] + cone["theta_max_deg"])}
    ia, ib = (ids[f] for f in pair["features"])
    assert cone_not_maximal(model, half, ia, ib, wide, "squeeze", "here")


@pytest.mark.parametrize("away", [1e4, -3.7e4])
def test_corners_exactly_epsilon_apart_far_from_the_origin_are_allowed(away: float) -> None:
    """Found by the random search over thin walls: a 16-sided tube whose wall equals
    epsilon, so that each inner (reflex) corner lies exactly epsilon from an outer corner.
    1e4 from the origin the coordinates' rounding put some 1.5e-12 inside that distance,
    more than the disks' margin of 1e-13 of the part's size, and expand grips from those
    corners were lost. The margin is now at least the coordinates' rounding: the pairs'
    verdicts do not depend on where the part is."""
    n, r = 16, 5.0
    outer = [(r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n))
             for i in range(n)]
    tube = affinity.rotate(Polygon(outer, [[(0.8 * x, 0.8 * y) for x, y in outer]]), 0.3,
                           origin=(0, 0), use_radians=True)
    kw = {"mu": 0.6, "epsilon": 1.0, "max_opening": 100.0, "corner_angle_deg": 0.0,
          "mode": "expand"}
    here = plan(tube, **kw)
    there = plan(affinity.translate(tube, away, 0.0), **kw)
    assert [f["id"] for f in here["features"]] == [f["id"] for f in there["features"]]
    verdicts = [(p["features"], p["reason"], len(p["grips"])) for p in here["pairs"]]
    assert [(p["features"], p["reason"], len(p["grips"])) for p in there["pairs"]] == verdicts
    inner = {f["id"] for f in here["features"] if f["kind"] == "reflex"}
    assert len(inner) == n
    assert sum(1 for p in here["pairs"] if p["grips"] and inner & set(p["features"])) == 152


# Found by the random search over thin walls: a sheet of 0.1 bent into a V with arms of
# 2000 and 1118. A cone of squeeze axes on the long arm, through the short arm's far end
# 1100 away, ends where the axis runs along that end's cap; 0.001 deg on, the jaw path
# passes the cap's other corner 1.7e-6 inside the material, within the oracle's tol
# (2.2e-6) but past the planner's margin. The oracle's check that a cone goes on now asks
# the oracle with the planner's margins too.
BENT_SHEET_WKB = (
    "01030000000100000007000000B4EA20DAA9AD424055C32F6940407F40CDA26FCB2D148EC067BA2069A4"
    "3F8F40335D9034D2138EC09945DF965B408F404C15DF2556D24240AB3CD096BF3F7F40797C0995F3A99E"
    "C07DF20E07EDD5A8BF8783F66A0CAA9EC07DF20E07EDD5A83FB4EA20DAA9AD424055C32F6940407F40"
)


def test_a_cone_ending_along_a_far_cap_is_whole() -> None:
    kw = {"mu": 1.0, "epsilon": 0.025, "max_opening": 0.2, "corner_angle_deg": 45.0,
          "mode": "both", "rank_by": "torque"}
    doc, model, problems = _against_the_oracle(_from_hex(BENT_SHEET_WKB), None, **kw)
    assert not problems, "\n".join(problems)
    # a cone cut to half is still short for the strict oracle too
    pair, cone = _cone_at(doc["pairs"], [-962.522360679775, 999.95527864045])
    half = {**cone, "theta_min_deg": 0.5 * (cone["theta_min_deg"] + cone["theta_max_deg"])}
    ids, _ = index_features(model, doc)
    ia, ib = (ids[f] for f in pair["features"])
    strict = strict_model(model)
    assert cone_not_maximal(model, half, ia, ib, planner.PlanParams(**kw), pair["mode"], "here",
                            strict=lambda: strict)


def test_a_cone_ending_along_a_cap_far_from_the_origin_is_whole() -> None:
    """Found by the random search over thin walls: a Z section of 0.01 sheet at x = -1e4.
    The cones of squeeze axes on the top flange through the two corners of the bottom
    flange's end cap end at the vertical, along the cap. The oracle held the axis 0.001 deg
    beyond valid (an oracle fault): it took the axis from the contacts rounded to doubles,
    which 0.01 apart at 1e4 fix it only to 1e-9 rad, and let the jaw path into the material
    by what that turn sweeps across the slice (4e-7), while the step puts the path 1.7e-7
    into the cap. A cone check now gives the oracle the exact axis."""
    geom = shapely.from_wkt(
        "POLYGON ((-10000.005 0.005, -10000.005 99.995, -10200 99.995, -10200 100.005, "
        "-9999.995 100.005, -9999.995 -0.005, -10100 -0.005, -10100 0.005, "
        "-10000.005 0.005))")
    kw = {"mu": 0.3, "epsilon": 0.0025, "max_opening": 1000.0, "corner_angle_deg": 0.0,
          "mode": "both", "rank_by": "torque"}
    doc, model, problems = _against_the_oracle(geom, None, **kw)
    assert not problems, "\n".join(problems)
    # by hand: through the cap's top corner, the cone ends at the vertical, and the axis
    # 0.001 deg on runs its lower jaw 0.01 * tan(0.001 deg) = 1.7e-7 into the cap
    pair, cone = _cone_at(doc["pairs"], [-10100.0, 0.005])
    assert cone["theta_max_deg"] == pytest.approx(-90.0, abs=1e-6)
    ids, _ = index_features(model, doc)
    ia, ib = (ids[f] for f in pair["features"])
    psi = math.radians(cone["theta_max_deg"] + 1e-3)
    d = np.array([math.cos(psi), math.sin(psi)])
    p, q = (np.array([-10100.0 + (y - 0.005) * d[0] / d[1], y]) for y in (100.005, 99.995))
    strict = strict_model(model)
    assert check_grip(strict, (p, q), model.features[ia], model.features[ib],
                      planner.PlanParams(**kw), "squeeze", opening_slack=0.0,
                      direction=d) == "accessibility"


# Found by the random search over thin walls: an L of wall 1.0 at x = -1e4, squeezed at a
# max opening of exactly 1.0. Its long arm's faces are 1 + 3.8e-13 apart at the arm's end
# and 1 + 1.56e-12 at the corner, so only axes in the outer half of the arm are within the
# planner's opening slack (1e-12 of the bound): its best delta is 22.5, not 0.
THIN_L_WKB = (
    "010300000001000000070000005A4F1FAA4D88C3C01D1D8049343DD73F1284A5B56C94C3C0E872869C5637"
    "5840B8A11D91F093C3C0929FE477EE465840A6B0E055B287C3C01D1D8049343DD7BFE60C39AD6EB8C3C0C4"
    "23084B6BD938C03FC9EFDC8DB8C3C03270433B22E137C05A4F1FAA4D88C3C01D1D8049343DD73F"
)


def _distance_from_line(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> Fraction:
    """Signed distance of a point from the line start -> end (left positive), exact but
    for the rounding of the line's length."""
    sx, sy = Fraction(float(start[0])), Fraction(float(start[1]))
    wx, wy = Fraction(float(end[0])) - sx, Fraction(float(end[1])) - sy
    dx, dy = Fraction(float(point[0])) - sx, Fraction(float(point[1])) - sy
    return (wx * dy - wy * dx) / Fraction(math.sqrt(float(wx * wx + wy * wy)))


def test_an_exact_opening_far_from_the_origin_is_judged_by_the_planners_slack() -> None:
    """The oracle, which finds contacts in absolute coordinates (4.5e-12 of rounding at
    1e4), took the axis through the com as within the bound and held the planner's delta
    of 22.5 short of its 0 (an oracle fault). Its complaints now stand only when the
    search with the bounds pulled in by its rounding makes them too."""
    geom = _from_hex(THIN_L_WKB)
    kw = {"mu": 0.6, "epsilon": 1.0, "max_opening": 1.0, "min_opening": 0.5,
          "corner_angle_deg": 20.0, "mode": "squeeze", "rank_by": "torque"}
    doc, model, problems = _against_the_oracle(geom, None, **kw)
    assert not problems, "\n".join(problems)
    # by hand: the faces' distances at the arm's two ends, the point of the arm where the
    # width reaches the bound plus the planner's slack, and that square axis's distance
    # from the com. The width changes by only 1.2e-14 per unit along the arm, so rounding
    # of 1e-14 in a width moves that point by about 1: the distances and the point are
    # worked out in rational arithmetic (float dot products at 1e4 are off by some 2e-15,
    # differently with each numpy build)
    v = np.asarray(geom.exterior.coords)
    u = (v[2] - v[3]) / np.linalg.norm(v[2] - v[3])
    far_end, corner = (_distance_from_line(v[k], v[3], v[2]) for k in (1, 0))
    assert 3e-13 < far_end - 1 < 5e-13 and 1.5e-12 < corner - 1 < 1.6e-12
    along = float((Fraction(1.0 + 1e-12) - far_end) / (corner - far_end))
    at = v[1] + along * (v[0] - v[1])
    want = abs((np.asarray(geom.centroid.coords[0]) - at) @ u)
    assert want == pytest.approx(22.47, abs=0.01)
    pair = next(p for p in doc["pairs"]
                if {tuple(np.round(f["start"], 6)) for f in doc["features"]
                    if f["id"] in p["features"]} == {tuple(np.round(v[3], 6)),
                                                     tuple(np.round(v[1], 6))})
    assert min(g["delta"] for g in pair["grips"]) == pytest.approx(want, abs=1.0)
    assert all(g["width"] <= 1.0 + 1e-12 for g in pair["grips"])
    # where the bound leaves room beyond the oracle's rounding, the axis through the com is
    # valid, and an optimum made worse is still caught, by the narrowed search too
    wide = {**kw, "max_opening": 1.0 + 5e-11}
    doc, model, problems = _against_the_oracle(geom, None, **wide)
    assert not problems, "\n".join(problems)
    pair = next(p for p in doc["pairs"] if p["features"] == pair["features"])
    assert min(g["delta"] for g in pair["grips"]) < 1e-9
    for g in pair["grips"]:
        g["delta"] += 5.0
    assert any("best delta" in line for line in disagreements(model, doc,
                                                              planner.PlanParams(**wide)))
