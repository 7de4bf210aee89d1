"""Topology design: the atlas of planar kinematic chains and queries on it.

* :mod:`topo.synthesis.canonical`: canonical form and automorphisms of small
  multigraphs (individualisation-refinement);
* :mod:`topo.synthesis.contracted`: contracted graphs (chains without their
  binary links), grown one loop at a time;
* :mod:`topo.synthesis.atlas`: number synthesis (link assortments) and
  structural synthesis (the non-degenerate chains, once each);
* :mod:`topo.synthesis.drawing`: a generic drawn pose, ground and driving
  pairs: a mechanism file that loads and analyzes;
* :mod:`topo.synthesis.query`: Yang-style design queries over the chains and
  their inversions (loop kinds, drivers on the ground, κ, output POC set).

Examples
--------
>>> from topo.synthesis import atlas
>>> [len(atlas(n, 2)) for n in (5, 7, 9)]
[1, 3, 35]
"""

from __future__ import annotations

from topo.synthesis.atlas import KinematicChain, atlas, link_assortments
from topo.synthesis.drawing import draw, drawing
from topo.synthesis.query import Inversion, query

__all__ = ["Inversion", "KinematicChain", "atlas", "draw", "drawing", "link_assortments", "query"]
