"""The "uncertain Puma" of document 001, chapters 3-4: perturbations of the Puma 560 model.

A :class:`PumaPerturbation` scales any link's mass, inertia and centre of mass and can add a
payload at the flange; :func:`~drake_robctl.plants.puma560.make_puma560_plant` builds the
perturbed robot from it.  :data:`UNCERTAIN_PUMA` is the report's uncertain model (link 2:
+20 % mass, +30 % inertia) and :func:`link2_perturbation` the family the chapters 2-4
experiments sweep.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from drake_robctl.robot_data.puma560 import PUMA560_LINKS, DHLink
from drake_robctl.validation import as_vector, check_positive

_NUM_LINKS = len(PUMA560_LINKS)

__all__ = ["LinkPerturbation", "PumaPerturbation", "UNCERTAIN_PUMA", "perturbed_links",
           "link2_perturbation"]


def _as_triple(name: str, value) -> tuple[float, float, float]:
    return tuple(float(x) for x in as_vector(name, value, 3))


@dataclass(frozen=True)
class LinkPerturbation:
    r"""Scaling of one link's rigid-body parameters.

    The perturbed parameters of a link with mass :math:`m`, centre of mass :math:`r` and
    central principal inertia :math:`I` are

    .. math::

        m' = s_m\,m, \qquad r' = s_r\,r + \Delta r, \qquad I' = s_I\,I .

    Parameters
    ----------
    mass_scale : float, default 1
        :math:`s_m > 0`.
    inertia_scale : float, default 1
        :math:`s_I > 0`, applied to all three principal moments about the COM.
    com_offset : 3 floats, default (0, 0, 0)
        :math:`\Delta r` (m), in the link's DH frame.
    com_scale : float, default 1
        :math:`s_r > 0`, scales the nominal COM position before the offset is added.

    Raises
    ------
    ValueError
        Naming the parameter, if a scale is not a finite number > 0 or ``com_offset`` is not
        a finite 3-vector.
    """

    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    com_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("mass_scale", "inertia_scale", "com_scale"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "com_offset", _as_triple("com_offset", self.com_offset))

    def apply(self, link: DHLink) -> DHLink:
        """Return ``link`` with this perturbation applied (DH geometry and drive unchanged)."""
        com = tuple(self.com_scale * c + o for c, o in zip(link.com, self.com_offset))
        return dataclasses.replace(
            link,
            mass=self.mass_scale * link.mass,
            com=com,
            inertia=tuple(self.inertia_scale * i for i in link.inertia),
        )


def _check_principal_moments(name: str, moments: tuple[float, float, float]) -> None:
    i1, i2, i3 = moments
    if min(moments) < 0.0:
        raise ValueError(f"{name} must be non-negative principal moments, got {moments!r}")
    tol = 1e-12 * max(1.0, i1 + i2 + i3)
    if i1 + i2 < i3 - tol or i2 + i3 < i1 - tol or i3 + i1 < i2 - tol:
        raise ValueError(f"{name} must satisfy the triangle inequality "
                         f"(each moment <= sum of the other two), got {moments!r}")


@dataclass(frozen=True)
class PumaPerturbation:
    """A perturbed Puma 560: per-link scalings plus a payload rigidly attached to the flange.

    Parameters
    ----------
    links : mapping {int: LinkPerturbation}, default {}
        Perturbation of link i (1..6); links not listed are nominal.
    payload_mass : float, default 0
        Payload mass (kg), >= 0.  Zero means no payload body.
    payload_com : 3 floats, default (0, 0, 0)
        Payload centre of mass in the flange frame (``link6``, DH frame 6) (m).
    payload_inertia : 3 floats, default (0, 0, 0)
        Payload principal moments about its COM, axes parallel to the flange frame (kg·m²);
        non-negative, triangle inequality; must be zero if ``payload_mass`` is zero.

    Notes
    -----
    The payload is a separate body named :data:`PAYLOAD_BODY_NAME` welded to ``link6`` with
    its body frame on the flange frame; it adds no degrees of freedom.  It is not part of
    :func:`perturbed_links`, since a payload off the link-6 COM axis would give link 6 a
    non-principal inertia that a :class:`DHLink` cannot hold.

    Raises
    ------
    ValueError
        Naming the parameter: a link index outside 1..6, a value that is not a
        :class:`LinkPerturbation`, a negative or non-finite payload mass, a non-finite payload
        COM, or an invalid payload inertia.
    """

    links: Mapping[int, LinkPerturbation] = field(default_factory=dict, hash=False)
    payload_mass: float = 0.0
    payload_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    payload_inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.links, Mapping):
            raise ValueError(f"links must be a mapping {{link index: LinkPerturbation}}, "
                             f"got {type(self.links).__name__}")
        checked: dict[int, LinkPerturbation] = {}
        for key, value in self.links.items():
            if isinstance(key, bool) or not isinstance(key, (int, np.integer)) \
                    or not 1 <= int(key) <= _NUM_LINKS:
                raise ValueError(f"links keys must be link indices in 1..{_NUM_LINKS}, got {key!r}")
            if not isinstance(value, LinkPerturbation):
                raise ValueError(f"links[{key}] must be a LinkPerturbation, "
                                 f"got {type(value).__name__}")
            checked[int(key)] = value
        object.__setattr__(self, "links", MappingProxyType(dict(sorted(checked.items()))))
        object.__setattr__(self, "payload_mass",
                           check_positive("payload_mass", self.payload_mass, allow_zero=True))
        object.__setattr__(self, "payload_com", _as_triple("payload_com", self.payload_com))
        inertia = _as_triple("payload_inertia", self.payload_inertia)
        _check_principal_moments("payload_inertia", inertia)
        if self.payload_mass == 0.0 and any(inertia):
            raise ValueError("payload_inertia must be zero when payload_mass is 0 "
                             f"(a massless payload cannot rotate), got {inertia!r}")
        object.__setattr__(self, "payload_inertia", inertia)

    @property
    def has_payload(self) -> bool:
        """True if a payload body is added (``payload_mass > 0``)."""
        return self.payload_mass > 0.0


#: The report's "uncertain Puma" (document 001, ch. 3-4): link 2 with +20 % mass and
#: +30 % central inertia, everything else nominal.
UNCERTAIN_PUMA = PumaPerturbation(links={2: LinkPerturbation(mass_scale=1.2, inertia_scale=1.3)})


def _as_perturbation(perturbation) -> PumaPerturbation:
    if perturbation is None:
        return PumaPerturbation()
    if not isinstance(perturbation, PumaPerturbation):
        raise ValueError(f"perturbation must be a PumaPerturbation or None, "
                         f"got {type(perturbation).__name__}")
    return perturbation


def perturbed_links(perturbation: PumaPerturbation | None = None) -> tuple[DHLink, ...]:
    """Corke's DH table with a perturbation's link scalings applied.

    Parameters
    ----------
    perturbation : PumaPerturbation or None
        ``None`` returns :data:`~drake_robctl.robot_data.puma560.PUMA560_LINKS` unchanged.

    Returns
    -------
    tuple of 6 DHLink
        Original (physically invalid for links 1 and 3, see the module docstring) inertias,
        as Corke's ``rne`` uses them.  The payload is *not* included.
    """
    pert = _as_perturbation(perturbation)
    return tuple(pert.links[i].apply(link) if i in pert.links else link
                 for i, link in enumerate(PUMA560_LINKS, start=1))


def link2_perturbation(mass_scale: float = 1.0, inertia_scale: float = 1.0) -> PumaPerturbation | None:
    """The perturbation of the simulated Puma used by chapters 2-4: link 2's mass and inertia.

    Parameters
    ----------
    mass_scale, inertia_scale : float
        Factors (> 0) on link 2's mass and central inertia; the report's uncertain Puma is
        1.2 / 1.3 (:data:`UNCERTAIN_PUMA`).

    Returns
    -------
    PumaPerturbation or None
        ``None`` (the nominal robot) when both factors are 1.

    Raises
    ------
    ValueError
        If a factor is not > 0 (named ``mass_scale`` / ``inertia_scale``).
    """
    mass_scale = check_positive("mass_scale", mass_scale)
    inertia_scale = check_positive("inertia_scale", inertia_scale)
    if mass_scale == 1.0 and inertia_scale == 1.0:
        return None
    return PumaPerturbation(links={2: LinkPerturbation(mass_scale=mass_scale,
                                                       inertia_scale=inertia_scale)})
