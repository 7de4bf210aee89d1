"""Degrees of freedom (mobility) of a planar mechanism.

Three independent methods, which agree for mechanisms without special
geometry and whose disagreement is itself a finding:

* :func:`grubler`: the Grübler-Kutzbach count for planar one-degree-of-freedom
  pairs, ``F = 3 (n - 1) - 2 j``: it sees only the numbers of links and pairs;
* ``poc``: Yang's formula ``F = Σ f - Σ ξ`` with ξ of each loop from the POC
  sets of its branches (:mod:`topo.structure.poc`);
* ``numeric``: ``j`` minus the largest rank of the loop-closure Jacobian over a
  few assembled poses (:mod:`topo.structure.mobility`).

References
----------
Grübler, M. (1917) *Getriebelehre*. Kutzbach, K. (1929) "Mechanische
Leitungsverzweigung". Yang, T.-L. et al. (2018) *Topology Design of Robot
Mechanisms*, Springer, ch. 6.

The three disagree only for a reason, and the analysis report
(:mod:`topo.report`) says which: Grübler-Kutzbach misses loops whose closure equations are dependent
(a loop of sliders cannot constrain rotation; a double parallelogram closes
its second loop on a motion the first already allows); Yang's rules see
structure (coaxial pairs, parallel sliders) but not metric special geometry,
which the twist-space rank of :mod:`topo.structure.mobility` does. Every branch
dimension and every ξ is checked against the twist spaces, and a difference
becomes a warning naming the loop and the geometry behind it.

Examples
--------
>>> from topo.loader import load
>>> grubler(load("five-bar"))
2
>>> poc_dof(load("five-bar")), numeric_dof(load("five-bar"))
(2, 2)
"""

from __future__ import annotations

from topo.loops import find_loops
from topo.model import Mechanism
from topo.structure.mobility import analyze_mobility
from topo.structure.poc import analyze_poc

__all__ = ["grubler", "loop_count", "poc_dof", "numeric_dof"]


def grubler(mechanism: Mechanism) -> int:
    """Grübler-Kutzbach mobility ``3 (n - 1) - 2 j`` of a planar R/P mechanism.

    Each pair (a pin through k links counts k - 1) removes two of the three
    planar freedoms of a body.
    """
    return 3 * (len(mechanism.links) - 1) - 2 * len(mechanism.joints)


def loop_count(mechanism: Mechanism) -> int:
    """Number of independent loops ``v = j - n + 1`` (cycle rank).

    >>> from topo.loader import load
    >>> loop_count(load("four-bar"))
    1
    """
    return len(mechanism.joints) - len(mechanism.links) + 1


def poc_dof(mechanism: Mechanism) -> int:
    """Yang's ``F = Σ f - Σ ξ`` with ξ from the POC set rules (:mod:`topo.structure.poc`).

    >>> from topo.loader import load
    >>> poc_dof(load("lizard"))
    4
    """
    return analyze_poc(mechanism, find_loops(mechanism)).dof


def numeric_dof(mechanism: Mechanism) -> int | None:
    """``j`` minus the largest loop-closure Jacobian rank over a few assembled poses,
    None when no distinct assembled pose near the drawn one could be found
    although the drawn pose can move instantaneously (undecided; see
    :attr:`topo.structure.mobility.Mobility.decided`).

    >>> from topo.loader import load
    >>> numeric_dof(load("lizard"))
    4
    """
    mob = analyze_mobility(mechanism)
    return mob.dof if mob.decided else None
