"""The one status policy: how a synth result is compared with a thesis claim.

Every thesis-vs-synth row of the report is a :class:`Comparison` built here
(the row builders :mod:`synth.report.rows_uncertain` and
:mod:`synth.report.rows_delay` only gather the numbers and call the deciding
functions of this module).  A row's ``status`` is one of

``reproduced``
    synth's certified value agrees with the thesis's number: rounded to the
    thesis's printed digits it *is* that number
    (``|synth - thesis| <= 0.5`` unit of the last printed digit), or, for a
    boundary the thesis found by a search (a maximal delay), the thesis's
    number (± half a printed unit) lies inside synth's certified bracket
    ``[last certified, first failed]``; an exact analytic claim (``|r| < 1``,
    ``tau < 1/a``) agrees within the relative accuracy ``EXACT_RTOL`` of the
    optimizers and bisections (1e-4: every search bracket in ``problems/``
    is at most that wide); a claim that two computed curves coincide (the
    τc = τa symmetry of Sec. 3.5.2) holds at a point when the two certified
    brackets overlap (:func:`same_boundary`).
``beaten``
    like with like (same structure, same controller order, same criterion)
    synth's certified value is better than the thesis's by more than that
    tolerance -- and, where the thesis's criterion was bare stability
    (abscissa < 0), still better when a decay rate ``MARGINAL_DECAY`` is
    required.  Otherwise the row says ``differs`` and the evidence says
    plainly that the gain is only marginal.
``differs``
    synth's certified value disagrees with the thesis's, and the thesis's
    statement is not shown to be wrong by it (e.g. a search that stopped
    elsewhere, a better value that needs a vanishing decay rate).
``erratum``
    the thesis's own statement is wrong: a certified computation on the
    thesis's own printed numbers contradicts it (printed gains that are
    unstable, a printed interval the printed controller does not have, a
    condition that fails on the thesis's own example), or the thesis's
    numbers do not add up.
``result``
    no thesis claim to compare with: synth's result only.
``not proven``
    an impossibility claim ("nothing stabilizes beyond ...") that synth's
    computations are consistent with but do not prove (no certified design
    beyond it, and no proof that none exists); an impossibility claim is
    ``reproduced`` only with a proof.  Also a claim about a thesis design
    that is not printed, which synth's own (different) design cannot decide.
``inaccurate`` / ``failed`` / ``uncertified``
    the record behind the row is not certified (its certificate's status, or
    no certificate at all): no agreement or disagreement is claimed.

A row is ``marginal`` when its verdict rests on a spectral abscissa within
``MARGINAL_DECAY`` of zero, or on a test point within ``END_RTOL`` of an
interval end: "stable" there means decay rates near zero (or none).

Examples
--------
>>> round_agrees(0.2036, 0.2), round_agrees(0.1425, 0.15), round_agrees(1.17093, 1.1709)
(True, False, True)
>>> bracket_status(0.4997, 0.5003, 0.5, exact=True)
'reproduced'
>>> compare_values(1.79, 1.1709, higher_is_better=True)
'beaten'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal
from typing import Any, Mapping

from .fmt import json_number

__all__ = [
    "REPRODUCED", "BEATEN", "DIFFERS", "ERRATUM", "RESULT", "NOT_PROVEN", "STATUSES", "ROUNDING", "EXACT_RTOL",
    "MARGINAL_DECAY", "END_RTOL", "Comparison", "unit", "round_agrees", "compare_values", "bracket_status",
    "same_boundary",
    "gate", "is_marginal",
]

REPRODUCED, BEATEN, DIFFERS, ERRATUM, RESULT = "reproduced", "beaten", "differs", "erratum", "result"
NOT_PROVEN = "not proven"
#: every status a row may carry (the last three come from a certificate that is not CERTIFIED)
STATUSES = (REPRODUCED, BEATEN, DIFFERS, ERRATUM, RESULT, NOT_PROVEN, "inaccurate", "failed", "uncertified")

#: a printed number is matched to half a unit of its last printed digit (it *rounds* to the print)
ROUNDING = 0.5
#: relative agreement for an exact analytic claim (|r| < 1, tau < 1/a): the search/bisection accuracy
EXACT_RTOL = 1e-4
#: a stability verdict resting on |abscissa| < MARGINAL_DECAY is marginal; also the decay required
#: before a thesis result obtained with abscissa < 0 may be called beaten
MARGINAL_DECAY = 1e-2
#: a test point r within END_RTOL * (1 + |end|) of an interval end is marginal
END_RTOL = 1e-6


@dataclass(frozen=True)
class Comparison:
    """One thesis-vs-synth row.

    Attributes
    ----------
    ref : str
        Where the claim is in the thesis (``"Ex. 2.1, (2.25)"``, ``"Fig. 3.10"``).
    item : str
        What is compared.
    thesis : str
        The thesis's claim as stated (``"—"`` when the thesis makes none).
    synth : str
        synth's value (formatted; ``∞`` for infinity).
    status : str
        One of :data:`STATUSES`.
    evidence : str
        How the verdict was reached (certificate, bracket, rounding).
    marginal : bool
        The verdict rests on a near-zero decay rate or an interval end.
    thesis_value, synth_value : float or None
        The numbers behind ``thesis`` / ``synth`` (``inf`` allowed).
    erratum : str
        For an ``erratum`` row: the thesis error in one line.  Rows that
        share it are one erratum (the same printed gains at two delays, a
        printed interval and the figure point it implies); the report counts
        distinct errors, not rows.
    """

    ref: str
    item: str
    thesis: str
    synth: str
    status: str
    evidence: str
    marginal: bool = False
    thesis_value: float | None = None
    synth_value: float | None = None
    erratum: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"Comparison.status must be one of {STATUSES}; got {self.status!r}")
        if self.erratum and self.status != ERRATUM:
            raise ValueError(f"Comparison.erratum is only for status 'erratum'; got status {self.status!r}")

    @property
    def label(self) -> str:
        """The status as shown in Markdown (``differs (marginal)``)."""
        return self.status + (" (marginal)" if self.marginal else "")

    def to_json(self) -> dict:
        out = {"ref": self.ref, "item": self.item, "thesis": self.thesis, "synth": self.synth,
               "status": self.status, "evidence": self.evidence, "marginal": self.marginal}
        if self.erratum:
            out["erratum"] = self.erratum
        json_number(out, "thesis_value", self.thesis_value)
        return json_number(out, "synth_value", self.synth_value)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Comparison":
        def val(key):
            inf = d.get(f"{key}_infinite", 0)
            return math.copysign(math.inf, inf) if inf else d.get(key)

        return cls(d["ref"], d["item"], d["thesis"], d["synth"], d["status"], d["evidence"],
                   bool(d.get("marginal", False)), val("thesis_value"), val("synth_value"), d.get("erratum", ""))


# ----------------------------------------------------------------------------- deciding functions


def unit(printed: float, decimals: int | None = None) -> float:
    """One unit of the last printed digit of ``printed`` (``decimals`` overrides).

    Examples
    --------
    >>> unit(0.3565), unit(0.2), unit(40), unit(1.0), unit(0.713, decimals=4)
    (0.0001, 0.1, 10.0, 0.1, 0.0001)
    """
    if decimals is not None:
        return 10.0 ** -decimals
    if isinstance(printed, int):  # a TOML integer: its trailing zeros are not significant
        text = str(abs(printed))
        return 10.0 ** (len(text) - len(text.rstrip("0"))) if printed else 1.0
    return 10.0 ** Decimal(repr(float(printed))).as_tuple().exponent


def round_agrees(value: float, printed: float, decimals: int | None = None) -> bool:
    """``value`` rounds to ``printed`` at the thesis's printed digits (:data:`ROUNDING`)."""
    return abs(float(value) - float(printed)) <= ROUNDING * unit(printed, decimals) * (1 + 1e-9)


def _exact_agrees(value: float, claim: float) -> bool:
    return abs(float(value) - float(claim)) <= EXACT_RTOL * max(1.0, abs(float(claim)))


def compare_values(value: float | None, claim: float, *, higher_is_better: bool | None = None,
                   exact: bool = False, decimals: int | None = None) -> str:
    """Status of a certified ``value`` against a thesis number ``claim``.

    ``higher_is_better=None`` means "no better or worse" (never ``beaten``);
    ``exact`` uses :data:`EXACT_RTOL` instead of the printed-digit rule.
    """
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return DIFFERS
    if math.isinf(float(value)) or math.isinf(float(claim)):
        return REPRODUCED if float(value) == float(claim) else DIFFERS
    same = _exact_agrees(value, claim) if exact else round_agrees(value, claim, decimals)
    if same:
        return REPRODUCED
    if higher_is_better is not None and (value > claim) == higher_is_better:
        return BEATEN
    return DIFFERS


def bracket_status(lo: float | None, hi: float | None, claim: float, *, exact: bool = False,
                   decimals: int | None = None) -> str:
    """Status of a boundary ``claim`` against synth's certified bracket ``[lo, hi]``.

    ``lo`` is the largest certified value, ``hi`` the first failure (``None``
    when the search never failed).  ``beaten`` when the claim lies below the
    bracket (synth certified more), ``differs`` when above.
    """
    if lo is None:
        return DIFFERS
    half = EXACT_RTOL * max(1.0, abs(claim)) if exact else ROUNDING * unit(claim, decimals)
    top = math.inf if hi is None else hi
    if claim + half >= lo and claim - half <= top:
        return REPRODUCED
    return BEATEN if claim + half < lo else DIFFERS


def same_boundary(first: tuple, second: tuple) -> str:
    """Status of a claim that two searches find the same boundary: their certified brackets overlap.

    ``first`` and ``second`` are ``(last certified, first failed)`` brackets
    (``None`` failure: the search never failed).  ``reproduced`` when the two
    intervals intersect -- the two maxima agree to within the searches' own
    resolution -- else ``differs``; ``differs`` also when either has no
    certified value.

    Examples
    --------
    >>> same_boundary((0.5663, 0.5671), (0.5665, 0.5672)), same_boundary((0.56, 0.57), (0.58, 0.59))
    ('reproduced', 'differs')
    """
    (lo1, hi1), (lo2, hi2) = first, second
    if lo1 is None or lo2 is None:
        return DIFFERS
    hi1 = math.inf if hi1 is None else hi1
    hi2 = math.inf if hi2 is None else hi2
    return REPRODUCED if max(lo1, lo2) <= min(hi1, hi2) else DIFFERS


def is_marginal(abscissa: float | None) -> bool:
    """A verdict resting on ``|abscissa| < MARGINAL_DECAY`` is marginal."""
    return abscissa is not None and math.isfinite(abscissa) and abs(abscissa) < MARGINAL_DECAY


def gate(status: str, record: Any) -> str:
    """``status`` if ``record`` (a DesignRecord or its JSON) is certified, else the certificate status.

    Only a certified record may back a verdict other than ``result``.
    """
    cert = getattr(record, "certificate", None) if not isinstance(record, Mapping) else record.get("certificate")
    if cert is None:
        return "uncertified"
    st = cert.get("status") if isinstance(cert, Mapping) else cert.status.value
    return status if st == "certified" else st


# ----------------------------------------------------------------------------- dispatch
