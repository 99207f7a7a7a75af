"""Gains of the Ch. 3 time-varying controller (:mod:`sandbox.core.controllers.time_varying.controller`).

Names are the thesis's symbols in ASCII; defaults are the §3.3 simulation values
(ka = 2, kr = 1, k = 3.16, Ds = 1 m, Di = 1 m, rf = 2.5 m, r = 3 m, tδ = 0.1 s,
ε = 1e−10, λ1 = (4/3)Δ1 = 4/3, λ2 = 1 + Δ1/3 − Δ2 = 5/6 with Δ1 = 1, Δ2 = 0.5,
and f1's constants 1e−14, 1e14) plus the sandbox's choices where §3.2 gives no
number: ``delta_D`` (ΔD of (3.2.7)), ``D_star`` (the range of P*r, Definition 16),
``Dv`` (the range of the virtual circle's barrier in (3.2.12)), ``vd_max`` (the
saturation of (3.2.13)) and ``direction`` ((3.2.14) or (3.2.15)).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import AliasChoices, BaseModel, ConfigDict, Field, model_validator

__all__ = ["TimeVaryingParams"]


class TimeVaryingParams(BaseModel):
    """Gains of (3.2.12)–(3.2.13); defaults are §3.3's values (see the module doc)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    #: The gains the virtual goal's switching memory holds: the stored ``P*a`` (ka)
    #: and ``γ1 = γ2 → λ1/2`` (lambda1) of (3.2.8), (3.2.13) with their blend rates
    #: (Definition 17: t_delta, epsilon, f1 of (3.2.10)), and the regions qd was found
    #: in or has not yet left (Ω′o, Ω′′o, D(t) of (3.2.7), Ω*o: rf, Ds, D, delta_D, D_star).
    memory_gains: ClassVar[frozenset[str]] = frozenset(
        {"ka", "lambda1", "t_delta", "epsilon", "f1_k1", "f1_k2"}
        | {"rf", "Ds", "D", "delta_D", "D_star"}
    )

    ka: float = Field(
        2.0,
        gt=0,
        le=100,
        description="Attractive gain ka of Pa = ka‖q − qg‖² (3.3.1): for the virtual goal "
        "qd in (3.2.13) and for the robot tracking qd in (3.2.12).",
    )
    kr: float = Field(
        1.0,
        gt=0,
        le=1e3,
        description="Repulsive gain kr of the log barriers (3.2.5)/(3.2.6): Pr(qd, t), the "
        "adjoint P*r and the virtual circle's barrier Pr(qr − qo) of (3.2.12).",
    )
    k: float = Field(
        3.16, gt=0, le=100, description="Damping k (1/s) of the tracking law (3.2.12)."
    )
    Ds: float = Field(
        1.0,
        gt=0,
        le=10,
        description="Radius Ds (m) of the virtual circle about qd that holds the robot "
        "(‖qr − qd‖ < Ds − R, (3.2.18)); Ω′′o is Ω′o grown by Ds.",
    )
    D: float = Field(
        1.0,
        gt=0,
        le=10,
        validation_alias=AliasChoices("D", "Di"),
        description="Repelling range Di (m) of (3.2.5)/(3.2.7), measured from Ω′′o: "
        "qd enters the repelling region at distance Di from Ω′′o (also read as ``Di``).",
    )
    delta_D: float = Field(
        0.5,
        gt=0,
        le=10,
        description="ΔD (m) of (3.2.7), D(t) = Di + ΔD(1 − e^(−(t − t0))), restarted when qd "
        "reaches a repelling region: the region grows over qd so that ∇Pr(qd, t) ≠ 0 and "
        "qd circulates (the thesis gives no value).",
    )
    D_star: float = Field(
        2.0,
        gt=0,
        le=20,
        description="Range D* (m) of the adjoint potential P*r (Definition 16), from Ω′′o; "
        "must exceed Di + ΔD. Its region Ω*o is where qd leaves along −∇P*r and where the "
        "hysteresis γ1, γ2 holds (the thesis gives no value).",
    )
    Dv: float = Field(
        0.9,
        gt=0,
        le=10,
        description="Range (m) of the virtual circle's barrier Pr(qr − qo) in (3.2.12), on "
        "the clearance Ds − R − ‖qr − qd‖; cut to Ds − R, beyond which the barrier would "
        "kink at qd (the thesis gives no value; 0.9 = Ds − R for §3.3's R = 0.1).",
    )
    rf: float = Field(
        2.5,
        ge=0,
        le=20,
        description="Radius rf (m) of the arcs that round concave corners (Definition 14, "
        "Ω′o); 0 keeps polygons as they are.",
    )
    r: float = Field(
        3.0,
        gt=0,
        le=100,
        description="r (m) of Assumption 6: obstacles at least r + 2R apart (analysis only).",
    )
    lambda1: float = Field(
        4.0 / 3.0,
        gt=0,
        le=1e4,
        description="λ1 = (4/3)Δ1 of h1 = Pa(qd) − P*a + λ1 − γ1 (3.2.13), Lemma 3.2.2: "
        "qd leaves once Pa has dropped (3/4)λ1 = Δ1 below its value at entry.",
    )
    lambda2: float = Field(
        5.0 / 6.0,
        gt=0,
        le=2,
        description="λ2 = 1 + Δ1/3 − Δ2 of h2 = λ2 − cos θ − γ2 (3.2.13), Lemma 3.2.2: "
        "qd leaves once cos θ ≥ λ2 − λ1/4 = 1 − Δ2.",
    )
    t_delta: float = Field(
        0.1,
        gt=0,
        le=10,
        description="tδ (s): P*a, γ1 and γ2 reach a new value within ε after tδ "
        "(Definition 17, (3.2.8), (3.2.11)).",
    )
    epsilon: float = Field(
        1e-10,
        gt=0,
        le=1,
        description="ε of Definition 17 and (3.2.11): the accuracy P*a, γ1, γ2 reach after tδ.",
    )
    f1_k1: float = Field(
        1e-14,
        ge=0,
        le=10,
        description="The thesis's k1 = ln c of the smooth step f1(s) = exp(k1 − 1/(k2·s)) "
        "(3.2.10) (not Ch. 2's k1).",
    )
    f1_k2: float = Field(
        1e14,
        gt=0,
        le=1e300,
        description="The thesis's k2 of f1(s) = exp(k1 − 1/(k2·s)) (3.2.10) (not Ch. 2's "
        "k2): 1e14 makes f1 a step 0 → ≈1 at s = 0.",
    )
    vd_max: float = Field(
        3.0,
        gt=0,
        le=100,
        description="Saturation b (m/s) of the virtual goal's speed: vd = v·(b/‖v‖)·"
        "tanh(‖v‖/b) for the v of (3.2.13), so ‖vd‖ ≤ b (Fig. 3.8 stays within about "
        "−2…3.5 m/s; the unsaturated first term is ≈136 m/s at the start); b is cut to "
        "¾ of the model's speed bound so the robot can keep up.",
    )
    direction: Literal["ccw", "cw"] = Field(
        "ccw",
        description="Sense of circulation: ccw is (3.2.14), ∇Pr⊥ = [[0, −1], [1, 0]]∇Pr "
        "(obstacle on the left, Fig. 3.7); cw is (3.2.15) (Fig. 3.9).",
    )

    @model_validator(mode="after")
    def _ranges_nest(self) -> TimeVaryingParams:
        if not self.D_star > self.D + self.delta_D:
            raise ValueError(
                f"D_star ({self.D_star}) must exceed Di + delta_D ({self.D + self.delta_D}): "
                "Definition 16 needs Ω′′o(t) ⊂ Ω*o"
            )
        return self
