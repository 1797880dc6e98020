"""Design records: what the design stage hands to the report, with its certificate.

A :class:`DesignRecord` holds one controller (as JSON-ready parameters), the
numbers measured on it, the certificate from :mod:`synth.verify` that backs
them, and descriptive fields (method, role, seconds, ...).  Its JSON form is
the flat object written under ``designs`` (and sweep points) in
``results.json``: ``verified`` there is *derived* from the certificate's
status, never stored separately.

Examples
--------
>>> from synth.verify.certificate import Certificate, Status
>>> cert = Certificate("delay-loop", Status.CERTIFIED, -0.4, "counts", {"count_above": 0})
>>> rec = DesignRecord("static", "synth", controller={"k": -2.1}, values={"spectral_abscissa": -0.4},
...                    certificate=cert, info={"method": "casadi"})
>>> d = rec.to_json()
>>> d["verified"], d["k"], d["certificate"]["status"]
(True, -2.1, 'certified')
>>> DesignRecord.from_json(d) == rec
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from ._json import to_jsonable
from .errors import InvalidValueError
from .verify.certificate import Certificate

__all__ = ["DesignRecord", "CONTROLLER_KEYS", "VALUE_KEYS"]

#: JSON keys that describe the controller (and the plant/delays it was designed for).
CONTROLLER_KEYS = frozenset({
    "order", "Ac", "Bc", "Cc", "Dc", "k", "a_c", "b_c", "a", "b", "A", "B", "tau_a", "tau_s", "tau_c",
})
#: JSON keys that are measured values (certified or not: the certificate says).
VALUE_KEYS = frozenset({
    "r_min", "r_max", "symmetric_bound", "spectral_abscissa", "delay_margin", "delay_margin_scaled",
    "tau_total", "tau_max", "rhp_roots", "quadratic_R", "hinf_norm", "hinf_norm_start", "robust_R", "tau_bar",
})
_RESERVED = frozenset({"family", "source", "verified", "certificate"})


@dataclass(frozen=True)
class DesignRecord:
    """One certified (or honestly uncertified) design.

    Attributes
    ----------
    family : str
        ``"static"``, ``"dynamic"``, ``"quadratic"``, ``"artificial-delay"``, ...
    source : str
        ``"synth"`` or ``"thesis"``.
    controller : mapping
        Controller parameters (keys of :data:`CONTROLLER_KEYS`).
    values : mapping
        Measured numbers (keys of :data:`VALUE_KEYS`).
    certificate : Certificate or None
        The certificate behind ``values``; ``None`` means nothing was
        certified (``verified`` is then False).
    info : mapping
        Everything else (method, role, iterations, seconds, reading, ...).
    """

    family: str
    source: str
    controller: Mapping[str, Any] = field(default_factory=dict)
    values: Mapping[str, Any] = field(default_factory=dict)
    certificate: Certificate | None = None
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("family", "source"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise InvalidValueError(f"DesignRecord.{name} must be a non-empty string")
        if self.certificate is not None and not isinstance(self.certificate, Certificate):
            raise InvalidValueError("DesignRecord.certificate must be a synth.verify.Certificate or None")
        for name, allowed in (("controller", CONTROLLER_KEYS), ("values", VALUE_KEYS)):
            bad = set(getattr(self, name)) - allowed
            if bad:
                raise InvalidValueError(f"DesignRecord.{name} has unknown keys {sorted(bad)}; allowed: {sorted(allowed)}")
        clash = set(self.info) & (CONTROLLER_KEYS | VALUE_KEYS | _RESERVED)
        if clash:
            raise InvalidValueError(f"DesignRecord.info must not use the keys {sorted(clash)}")
        for name in ("controller", "values", "info"):
            object.__setattr__(self, name, dict(getattr(self, name)))

    @property
    def verified(self) -> bool:
        """True exactly when the certificate's status is ``CERTIFIED``."""
        return self.certificate is not None and self.certificate.certified

    def to_json(self) -> dict:
        """The flat results.json object (``verified`` derived, ``certificate`` nested)."""
        out: dict[str, Any] = {"family": self.family, "source": self.source}
        out.update(to_jsonable(self.controller))
        out.update(to_jsonable(self.values))
        out.update(to_jsonable(self.info))
        out["verified"] = self.verified
        out["certificate"] = None if self.certificate is None else self.certificate.to_json()
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "DesignRecord":
        """Inverse of :meth:`to_json` (``verified`` is recomputed, not read)."""
        cert = data.get("certificate")
        return cls(
            family=str(data["family"]),
            source=str(data["source"]),
            controller={k: v for k, v in data.items() if k in CONTROLLER_KEYS},
            values={k: v for k, v in data.items() if k in VALUE_KEYS},
            certificate=None if cert is None else Certificate.from_json(cert),
            info={k: v for k, v in data.items() if k not in CONTROLLER_KEYS | VALUE_KEYS | _RESERVED},
        )
