"""Theorem conditions: each flips from holds to fails when its parameter crosses its bound."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sandbox.core.analysis.conditions import base as cond
from sandbox.core.analysis.conditions.base import (
    CONDITIONS,
    ConditionInputs,
    Outcome,
    applicable_conditions,
    check_conditions,
    check_registry,
    close_pairs,
    register,
    safety_degree,
    shape_gap,
)
from sandbox.core.analysis.conditions.declared import params_gains
from sandbox.core.controllers import CONTROLLERS as CONTROLLERS_BY_KIND
from sandbox.core.controllers.formation.params import FormationParams
from sandbox.core.geometry import Box, Circle, Rectangle, Sphere

SWITCHING = {
    "k1": 1.0,
    "k2": 100.0,
    "D": 1.5,
    "xi": 3.16,
    "ka": 6.0,
    "gamma": 1.0,
    "sigma": 0.01,
    "delta": 1.5,
    "epsilon": 0.3,
}


def make(
    controller="switching",
    gains=None,
    model=None,
    shapes=(),
    bounds=((0.0, 0.0), (1.0, 1.0)),
    goal=(0.5, 0.5),
    start=(0.2, 0.2),
    model_kind="double_integrator",
    **kw,
):
    m = {"radius": 0.0, "max_speed": 2.0, "max_accel": None}
    m.update(model or {})
    return ConditionInputs(
        controller=controller,
        gains=dict(SWITCHING if gains is None else gains),
        model_kind=model_kind,
        model=m,
        shapes=tuple(shapes),
        bounds=tuple(np.array(b, float) for b in bounds),
        goal=np.array(goal, float),
        start=np.array(start, float),
        **kw,
    )


def holds(cid, inputs):
    (res,) = check_conditions(inputs, [cid])
    assert res.id == cid and res.detail
    return res.holds


def test_lemma_231_1_flips_at_the_acceleration_bound():
    lhs = (6.0 + 3.16) * 2.0  # (ka + ξ)·v̄ = 18.32
    assert holds("lemma-2.3.1-1", make(model={"max_accel": lhs + 0.01}))
    assert not holds("lemma-2.3.1-1", make(model={"max_accel": lhs - 0.01}))
    assert holds("lemma-2.3.1-1", make())  # no bound: ā = ∞
    assert not holds("lemma-2.3.1-1", make(model={"max_speed": None, "max_accel": 100.0}))


def test_lemma_231_2_flips_with_the_acceleration_bound():
    fa = 2.0 * math.sqrt(0.5)  # 2k1·max‖corner − qg‖ in the unit square
    rhs_flip = 3.16 * 2.0 + fa  # ā − ξv̄ = Fa  (Fr = 0: no obstacle)
    res = check_conditions(make(), ["lemma-2.3.1-2"])[0]
    assert res.values["Fa"] == pytest.approx(fa)
    assert res.values["Fr"] == 0.0 and res.holds  # ā = ∞: rhs = ξv̄ = 6.32 > 1.41
    assert holds("lemma-2.3.1-2", make(model={"max_accel": rhs_flip + 1e-6}))
    assert not holds("lemma-2.3.1-2", make(model={"max_accel": rhs_flip - 1e-6}))
    # ξv̄ bound: shrink v̄ until ξv̄ < Fa.
    assert holds("lemma-2.3.1-2", make(model={"max_speed": fa / 3.16 + 1e-6}))
    assert not holds("lemma-2.3.1-2", make(model={"max_speed": fa / 3.16 - 1e-6}))


def test_fr_is_the_gradient_at_the_closest_reachable_clearance():
    inputs = make(
        shapes=[Circle((5.0, 5.0), 1.0)], bounds=((0, 0), (10, 10)), goal=(9, 9), start=(3.0, 3.0)
    )
    res = check_conditions(inputs, ["lemma-2.3.1-2"])[0]
    d_min, fr = res.values["d_min"], res.values["Fr"]
    v0 = inputs.field.potential(np.array([[3.0, 3.0]]))[0]
    # Independent check: the barrier at d_min equals V(t0), Fr = |dPr/dd| there.
    assert 100.0 * (math.log(1.5 / d_min) - (1.5 - d_min) / 1.5) == pytest.approx(v0, rel=1e-9)
    assert fr == pytest.approx(100.0 * (1 / d_min - 1 / 1.5), rel=1e-9)
    assert not res.holds


def test_remark_232_3_flips_with_the_barrier_cap():
    inputs = make()
    rhs = 1.0 * 0.5 + 0.5 * 2.0**2  # P̄a = k1·max‖corner − qg‖² = 0.5; ½v̄² = 2
    assert holds("remark-2.3.2-3", inputs)  # log barrier: P̄r = ∞
    assert holds("remark-2.3.2-3", make(pr_cap=rhs + 1e-9))
    assert not holds("remark-2.3.2-3", make(pr_cap=rhs - 1e-9))


def test_delta_bound_flips_and_matches_the_controller():
    from sandbox.core.controllers.switching.controller import SwitchingParams, delta_bound

    params = SwitchingParams()
    bound = delta_bound(params, 2.0)
    g, ka, xi = 1.0, 6.0, 3.16
    lam = np.linalg.eigvalsh([[1, g], [g, ka + g * xi]])
    assert bound == pytest.approx(math.sqrt(lam[0] / lam[1]) * min(0.3, 2.0))
    for delta, expect in ((bound * 0.99, True), (bound * 1.01, False)):
        p = params.model_copy(update={"delta": delta})
        gains = {**SWITCHING, "delta": delta}
        assert holds("eq-2.3.4", make(gains=gains, params=p)) is expect
        assert holds("eq-2.3.4", make(gains=gains)) is expect  # gains only: same bound
    assert not holds("eq-2.3.4", make())  # the default δ = 1.5 is above the bound


def test_sensor_range_flips_at_d_plus_r():
    # Ch. 2's numbers: R = 0.5, D = 1.5, Rs = 2: repulsion switches on exactly at Rs.
    assert holds("sensor-range", make(model={"radius": 0.5, "sensor_range": 2.0}))
    assert holds("sensor-range", make(model={"radius": 0.5, "sensor_range": 2.0 + 1e-6}))
    assert not holds("sensor-range", make(model={"radius": 0.5, "sensor_range": 2.0 - 1e-6}))
    # The radius counts: Rs is a centre distance, D a clearance.
    assert not holds("sensor-range", make(model={"radius": 0.6, "sensor_range": 2.0}))
    res = check_conditions(
        make(gains={**SWITCHING, "D": 3.0}, model={"radius": 0.5, "sensor_range": 2.0}),
        ["sensor-range"],
    )[0]
    assert not res.holds and res.values["reach"] == pytest.approx(3.5)
    pfm = {"k1": 1, "k2": 100, "D": 1.5, "xi": 3.16}
    for rs, expect in ((2.0, True), (1.9, False)):
        inputs = make(controller="pfm", gains=pfm, model={"radius": 0.5, "sensor_range": rs})
        assert holds("sensor-range", inputs) is expect
    # No sensor bound given: Rs = ∞.
    assert holds("sensor-range", make(model={"radius": 0.5}))
    # Not a condition of the other chapters' laws.
    tracking = make(controller="tracking", gains={"ka": 1, "kr": 1, "D": 1, "xi": 2})
    assert "sensor-range" not in {c.id for c in applicable_conditions(tracking)}


def test_lemma_232_flips_with_the_passage_width():
    # Two walls leave a gap of width 2 (y in (4, 6)) as the only way through: τ = 1.
    walls = [Rectangle((10.0, 2.0), (2.0, 4.0)), Rectangle((10.0, 8.0), (2.0, 4.0))]
    base = dict(shapes=walls, bounds=((0, 0), (20, 10)), goal=(18, 5), start=(2, 5))
    tau = safety_degree(make(gains={**SWITCHING, "D": 0.25}, **base).field, np.array([2.0, 5.0]))
    assert tau == pytest.approx(1.0, abs=0.07)
    assert holds("lemma-2.3.2", make(gains={**SWITCHING, "D": 0.4}, **base))
    assert not holds("lemma-2.3.2", make(gains={**SWITCHING, "D": 0.6}, **base))
    # The robot radius eats clearance: R = 0.3 leaves τ ≈ 0.7.
    assert not holds(
        "lemma-2.3.2", make(gains={**SWITCHING, "D": 0.4}, model={"radius": 0.3}, **base)
    )
    # A closed wall: the goal is not reachable, τ = 0.
    closed = [Rectangle((10.0, 5.0), (2.0, 10.0))]
    assert safety_degree(make(**{**base, "shapes": closed}).field, np.array([2.0, 5.0])) == 0.0


def test_remark_221_flips_with_gap_and_shape():
    def two(gap, second=None):
        shapes = [Circle((0.0, 0.0), 1.0), second or Circle((2.0 + gap, 0.0), 1.0)]
        return make(
            controller="pfm",
            shapes=shapes,
            bounds=((-5, -5), (10, 5)),
            goal=(8, 4),
            start=(-4, -4),
            model={"radius": 0.5},
        )

    need = 2 * (1.5 + 0.5)
    assert holds("remark-2.2.1", two(need + 1e-6))
    assert not holds("remark-2.2.1", two(need - 1e-6))
    assert not holds("remark-2.2.1", two(need + 1, Rectangle((8.0, 0.0), (1.0, 1.0))))


def test_lemma_6_3_critical_damping():
    ka = 100.0
    f = "formation"
    assert holds("lemma-6.3", make(controller=f, gains={"ka": ka, "xi": 20.0}))
    assert not holds("lemma-6.3", make(controller=f, gains={"ka": ka, "xi": 20.0 * 1.02}))
    assert not holds("lemma-6.3", make(controller=f, gains={"ka": ka, "xi": 20.0 * 0.98}))
    # A Ch. 6 lemma is no condition of the Ch. 2 switching law, whose ka is a stage-B gain.
    assert "lemma-6.3" not in {
        c.id for c in applicable_conditions(make(gains={"ka": ka, "xi": 3.16}))
    }
    # Applies only where the gains exist.
    assert "lemma-6.3" not in {
        c.id for c in applicable_conditions(make(controller="pfm", gains={"k1": 1, "xi": 3}))
    }


def dd(**kw):
    m = {
        "radius": 1.0,
        "max_speed": 2.0,
        "max_turn_rate": 6.0,
        "wheel_radius": 0.6,
        "axle_length": 1.821,
        "max_wheel_speed": 50 / 3,
    }
    m.update(kw)
    return make(controller="polar", gains={}, model=m, model_kind="differential_drive")


def test_differential_drive_feasibility():
    d, w = 1.821, 6.0
    assert holds("eq-5.3.25-1", dd(max_speed=d * w / 2 + 1e-9))
    assert not holds("eq-5.3.25-1", dd(max_speed=d * w / 2 - 1e-9))
    need = (2 * 2.0 + d * w) / (2 * 0.6)
    assert holds("eq-5.3.25-2", dd(max_wheel_speed=need + 1e-9))
    assert not holds("eq-5.3.25-2", dd(max_wheel_speed=need - 1e-9))
    ids = {c.id for c in applicable_conditions(dd())}
    assert {"eq-5.3.25-1", "eq-5.3.25-2"} <= ids
    assert "eq-5.3.25-1" not in {c.id for c in applicable_conditions(make())}


def polar(gains, vbar=0.2, wbar=6.0, vg=0.0, vo=0.0):
    return make(
        controller="polar",
        gains=gains,
        model={"max_speed": vbar, "max_turn_rate": wbar},
        model_kind="unicycle",
        target_speed=vg,
        obstacle_speed=vo,
    )


def test_chapter_5_bounds():
    # Assumption 10: v̄r > 2vg and > 2voi.
    assert holds("assumption-10", polar({}, vg=0.0999, vo=0.05))
    assert not holds("assumption-10", polar({}, vg=0.1001))
    assert not holds("assumption-10", polar({}, vo=0.1001))
    # Theorem 5.3.1: D > (v̄ + vg)/ω̄ = 0.3/6 = 0.05.
    assert holds("theorem-5.3.1", polar({"D": 0.0501}, vg=0.1))
    assert not holds("theorem-5.3.1", polar({"D": 0.0499}, vg=0.1))
    # (5.3.5): k ≤ (ω̄ − (v̄ + vg)/D)/π; the thesis's k = 3π with D = 0.1 violates it.
    kmax = (6.0 - 0.3 / 0.1) / math.pi
    assert holds("eq-5.3.5", polar({"k": kmax - 1e-9, "D": 0.1}, vg=0.1))
    assert not holds("eq-5.3.5", polar({"k": kmax + 1e-9, "D": 0.1}, vg=0.1))
    assert not holds("eq-5.3.5", polar({"k": 3 * math.pi, "D": 0.1}, vg=0.09))
    # (5.3.22)'s example pair satisfies (5.3.20); it makes (5.3.21) an equality
    # (koπ = ω̄/2 and the second term is ω̄/2 too), so the strict "<" just fails.
    ko = 6.0 / (2 * math.pi)
    s = 0.2 + 0.1
    do = (2 + 2 * math.pi * math.log(3)) * s / 6.0
    assert holds("eq-5.3.20", polar({"ko": ko, "Do": do}, vo=0.1))
    res = check_conditions(polar({"ko": ko, "Do": do}, vo=0.1), ["eq-5.3.21"])[0]
    assert res.values["lhs"] == pytest.approx(6.0, rel=1e-12)
    do_min = math.log(3) / ko * s
    assert holds("eq-5.3.20", polar({"ko": ko, "Do": do_min + 1e-9}, vo=0.1))
    assert not holds("eq-5.3.20", polar({"ko": ko, "Do": do_min - 1e-9}, vo=0.1))
    # (5.3.21) fails when the turn-rate bound drops below its left side.
    lhs = ko * math.pi + s / (do - do_min)
    assert holds("eq-5.3.21", polar({"ko": ko, "Do": do}, vo=0.1, wbar=lhs + 1e-6))
    assert not holds(
        "eq-5.3.21",
        make(
            controller="polar",
            gains={"ko": ko, "Do": do},
            model={"max_speed": 0.2, "max_turn_rate": lhs - 1e-6},
            model_kind="unicycle",
            obstacle_speed=0.1,
        ),
    )


def test_obstacle_separation_assumptions():
    def pair(gap, controller, gains):
        return make(
            controller=controller,
            gains=gains,
            shapes=[Circle((0, 0), 1.0), Circle((2 + gap, 0), 1.0)],
            bounds=((-5, -5), (10, 5)),
            model={"radius": 0.1},
        )

    need6 = 3.0 + 0.2  # r + 2R, r = 3 m by default
    assert holds("assumption-6", pair(need6 + 1e-6, "time_varying", {}))
    assert not holds("assumption-6", pair(need6 - 1e-6, "time_varying", {}))
    assert not holds("assumption-6", pair(2.0, "time_varying", {"r": 2.5}))
    assert holds("assumption-6", pair(2.7, "time_varying", {"r": 2.5}))
    need7 = 2 * (1.0 + 0.1)
    assert holds("assumption-7", pair(need7 + 1e-6, "tracking", {"D": 1.0}))
    assert not holds("assumption-7", pair(need7 - 1e-6, "tracking", {"D": 1.0}))


def test_shape_gaps():
    assert shape_gap(Circle((0, 0), 1), Circle((5, 0), 2)) == pytest.approx(2.0)
    assert shape_gap(Sphere((0, 0, 0), 1), Sphere((0, 4, 0), 1)) == pytest.approx(2.0)
    assert shape_gap(Box((0, 0, 0), (2, 2, 2)), Box((4, 4, 0), (2, 2, 2))) == pytest.approx(
        math.sqrt(8.0)
    )
    assert shape_gap(Sphere((5, 0, 0), 1), Box((0, 0, 0), (2, 2, 2))) == pytest.approx(3.0)
    assert shape_gap(Rectangle((0, 0), (2, 2)), Rectangle((5, 0), (2, 2))) == pytest.approx(3.0)
    assert shape_gap(Rectangle((0, 0), (2, 2)), Circle((4, 0), 1)) == pytest.approx(2.0, abs=1e-3)


def _brute_pairs(shapes, need):
    gaps = [
        (i, j, shape_gap(shapes[i], shapes[j]))
        for i in range(len(shapes))
        for j in range(i + 1, len(shapes))
    ]
    return [p for p in gaps if p[2] <= need], min(g for _, _, g in gaps)


@pytest.mark.parametrize("dim", [2, 3])
def test_close_pairs_are_every_pairs_answer(dim):
    """The box-pruned search finds the pairs and the smallest gap that all pairs give."""
    rng = np.random.default_rng(dim)
    shapes = []
    for k in range(120):
        c = rng.uniform(0.0, 40.0, dim)
        if dim == 2:
            kind = k % 2
            shapes.append(Circle(tuple(c), 0.5) if kind else Rectangle(tuple(c), (1.0, 0.6)))
        else:
            shapes.append(Sphere(tuple(c), 0.5) if k % 2 else Box(tuple(c), (1.0, 0.6, 0.8)))
    for need in (0.0, 0.7, 2.5):
        got, worst = close_pairs(tuple(shapes), need)
        want, want_worst = _brute_pairs(shapes, need)
        assert [(i, j) for i, j, _ in got] == [(i, j) for i, j, _ in want]
        np.testing.assert_allclose([g for *_, g in got], [g for *_, g in want], rtol=0, atol=0)
        assert worst == want_worst
    # Far apart: no pair within ``need``, the smallest gap is still found (by widening).
    far = (Circle((0.0, 0.0), 1.0), Circle((100.0, 0.0), 1.0), Circle((0.0, 30.0), 1.0))
    assert close_pairs(far, 1.0) == ([], pytest.approx(28.0))
    assert close_pairs(far[:1], 1.0) == ([], math.inf)


def test_close_pairs_visit_neighbours_not_every_pair(monkeypatch):
    """2,500 circles on a grid: exact gaps for about 4 neighbours each, not 3.1e6 pairs."""
    from sandbox.core.analysis import gaps

    calls = []
    real = gaps.shape_gap
    monkeypatch.setattr(gaps, "shape_gap", lambda a, b: calls.append(1) or real(a, b))
    shapes = tuple(Circle((2.6 * i, 2.6 * j), 0.3) for i in range(50) for j in range(50))
    close, worst = close_pairs(shapes, 2.5)
    assert worst == pytest.approx(2.0)
    assert len(close) == 2 * 50 * 49  # the horizontal and vertical neighbours
    assert len(calls) < 6 * len(shapes)


def test_registry_selects_by_controller_model_and_gains(monkeypatch):
    ids_switch = {c.id for c in applicable_conditions(make())}
    assert {
        "lemma-2.3.1-1",
        "lemma-2.3.1-2",
        "remark-2.3.2-3",
        "eq-2.3.4",
        "lemma-2.3.2",
        "remark-2.2.1",
    } <= ids_switch
    ids_pfm = {
        c.id
        for c in applicable_conditions(
            make(controller="pfm", gains={"k1": 1, "k2": 100, "D": 1.5, "xi": 3.16})
        )
    }
    assert ids_pfm == {"lemma-2.3.1-2", "remark-2.3.2-3", "remark-2.2.1", "sensor-range"}
    assert "sensor-range" in ids_switch

    @register("test-only", "x > 1", "tests", reads=("x",))
    def _x(inputs):
        return Outcome(inputs.gain("x") > 1, "x")

    # A condition applies where the controller's spec declares it.
    pfm_spec = CONTROLLERS_BY_KIND["pfm"]
    declared = replace(pfm_spec, conditions=(*pfm_spec.conditions, "test-only"))
    monkeypatch.setitem(CONTROLLERS_BY_KIND, "pfm", declared)

    try:
        with pytest.raises(ValueError):
            register("test-only", "dup", "tests")(_x)
        assert "test-only" in {
            c.id for c in applicable_conditions(make(controller="pfm", gains={"x": 2}))
        }
        assert "test-only" not in {
            c.id for c in applicable_conditions(make(controller="pfm", gains={}))
        }
        assert (
            check_conditions(make(controller="pfm", gains={"x": 0.5}), ["test-only"])[0].holds
            is False
        )
    finally:
        del CONDITIONS["test-only"]


def test_json_entries_have_the_contract_fields():
    for r in check_conditions(make()):
        j = r.to_json()
        assert set(j) >= {"id", "statement", "holds", "detail"}
        assert isinstance(j["holds"], bool)
        for v in j["values"].values():
            assert v is None or math.isfinite(v)
    assert math.inf == cond.INF


def test_conditions_are_declared_by_the_controllers_specs():
    declared = {cid for spec in CONTROLLERS_BY_KIND.values() for cid in spec.conditions}
    assert declared <= set(CONDITIONS), declared - set(CONDITIONS)
    # Every condition is some controller's hypothesis or one of a robot model alone.
    orphans = {c.id for c in CONDITIONS.values() if not c.any_controller} - declared
    assert orphans == set()
    assert {c.id for c in CONDITIONS.values() if c.any_controller} == {"eq-5.3.25-1", "eq-5.3.25-2"}


# ------------------------------------------------ declared reads (no condition vanishes)


def _never(inputs):
    return Outcome(False, "test")


def _listing(monkeypatch, kind, cid):
    """Controller ``kind``'s spec, in the registry, also listing condition ``cid``."""
    spec = CONTROLLERS_BY_KIND[kind]
    monkeypatch.setitem(
        CONTROLLERS_BY_KIND, kind, replace(spec, conditions=(*spec.conditions, cid))
    )


def test_a_gain_missing_from_a_listing_controller_fails_registration(monkeypatch):
    _listing(monkeypatch, "tracking", "test-renamed")
    with pytest.raises(ValueError) as info:
        register("test-renamed", "zeta < 1", "tests", reads=("ka", "zeta"))(_never)
    message = str(info.value)
    assert "'test-renamed'" in message and "controller 'tracking'" in message
    assert "no gain 'zeta';" in message  # ka is a tracking gain: only ζ is missing
    assert "test-renamed" not in CONDITIONS


def test_a_condition_need_not_apply_to_every_controller():
    # Nobody lists it: no controller's params are asked for its gains.
    register("test-unlisted", "zz > 0", "tests", reads=("zz",))(_never)
    try:
        assert "test-unlisted" in CONDITIONS
        assert "test-unlisted" not in {c.id for c in applicable_conditions(make())}
    finally:
        del CONDITIONS["test-unlisted"]
    # eq-2.3.4 reads δ, which the switching law has and pfm has not: pfm does not list it.
    assert "delta" not in params_gains(CONTROLLERS_BY_KIND["pfm"].params)
    assert "eq-2.3.4" in CONTROLLERS_BY_KIND["switching"].conditions
    assert "eq-2.3.4" not in CONTROLLERS_BY_KIND["pfm"].conditions


def test_a_model_condition_is_checked_against_every_controller(monkeypatch):
    with pytest.raises(ValueError, match=r"controller 'pfm' .* no gain 'wheel_gain'"):
        register("test-any", "x", "tests", reads=("wheel_gain",), any_controller=True)(_never)
    with pytest.raises(ValueError, match=r"unknown robot model kinds \['hovercraft'\]"):
        register("test-any", "x", "tests", models=("hovercraft",), any_controller=True)(_never)
    assert "test-any" not in CONDITIONS


def test_reading_the_field_of_a_controller_without_one_fails_registration(monkeypatch):
    _listing(monkeypatch, "polar", "test-field")  # polar's field is indicative only
    with pytest.raises(ValueError, match=r"field of controller 'polar'.*orientation only"):
        register("test-field", "D ≤ 0.5τ", "tests", uses_field=True)(_never)
    pfm = CONTROLLERS_BY_KIND["pfm"]
    monkeypatch.setitem(CONTROLLERS_BY_KIND, "pfm", replace(pfm, field=lambda p: None))
    _listing(monkeypatch, "pfm", "test-field")
    with pytest.raises(ValueError, match=r"field of controller 'pfm'.*declares no field"):
        register("test-field", "D ≤ 0.5τ", "tests", uses_field=True)(_never)


def test_a_listed_condition_nobody_registered_fails_the_registry_check(monkeypatch):
    check_registry()
    _listing(monkeypatch, "time_varying", "lemma-3.9.9")
    with pytest.raises(ValueError, match=r"'time_varying' declares conditions \['lemma-3\.9\.9'\]"):
        check_registry()


def test_a_derived_gain_is_read_from_the_parameter_object():
    """The formation law's ξ = 2ζ√ka is a property, not a field (Lemma 3 of Ch. 6)."""
    params = FormationParams(ka=4.0, zeta=1.0)
    assert {"xi", "ka", "zeta"} <= params_gains(FormationParams)
    assert not {"model_extra", "model_fields_set"} & params_gains(FormationParams)
    inputs = make(controller="formation", gains={"ka": 4.0}, params=params)
    assert inputs.has_gain("xi") and inputs.gain("xi") == pytest.approx(4.0)
    assert holds("lemma-6.3", inputs)
    assert not make(controller="formation", gains={"ka": 4.0}).has_gain("xi")


class _Recording(dict):
    """Gains that remember which ones a condition asked for."""

    def __init__(self, *args):
        super().__init__(*args)
        self.asked = set()

    def get(self, key, default=None):
        self.asked.add(key)
        return super().get(key, default)

    def __contains__(self, key):
        self.asked.add(key)
        return super().__contains__(key)


_MODEL = {
    "radius": 0.3,
    "sensor_range": 3.0,
    "max_speed": 2.0,
    "max_accel": 10.0,
    "max_turn_rate": 6.0,
    "wheel_radius": 0.6,
    "axle_length": 1.821,
    "max_wheel_speed": 50 / 3,
}


def _declared_pairs():
    anyone = [c.id for c in CONDITIONS.values() if c.any_controller]
    return [
        (kind, cid)
        for kind, spec in sorted(CONTROLLERS_BY_KIND.items())
        for cid in (*spec.conditions, *anyone)
    ]


@pytest.mark.parametrize(("kind", "cid"), _declared_pairs())
def test_a_condition_reads_only_what_it_declares(kind, cid):
    """Each condition, on a controller that lists it, asks for no gain outside ``reads``
    and touches ``inputs.field`` only when it says ``uses_field``."""
    condition = CONDITIONS[cid]
    params = CONTROLLERS_BY_KIND[kind].params()
    gains = _Recording({k: v for k, v in params.model_dump().items() if isinstance(v, int | float)})
    inputs = make(
        controller=kind,
        gains=None,
        model=_MODEL,
        model_kind="differential_drive" if condition.models else "double_integrator",
        shapes=(Circle((3.0, 3.0), 1.0), Circle((7.0, 6.0), 1.5)),
        bounds=((0.0, 0.0), (10.0, 10.0)),
        goal=(9.0, 9.0),
        start=(1.0, 1.0),
    )
    inputs = replace(inputs, gains=gains, params=params)  # derived gains: properties
    assert condition.applies(inputs)
    gains.asked.clear()
    (result,) = check_conditions(inputs, [cid])
    assert result.detail
    assert gains.asked <= set(condition.reads), gains.asked - set(condition.reads)
    assert ("field" in vars(inputs)) <= condition.uses_field
