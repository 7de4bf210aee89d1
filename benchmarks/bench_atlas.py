"""Time ``topo atlas``: the one- and two-DOF atlases up to 12 links, and the lizard query.

For each atlas: the number of chains (against the published count), the time
to enumerate them and, when pyslvs is installed, the time and count of its
structural synthesis for the same numbers (pyslvs's ten-link one-DOF atlas
is known to count 223 chains where the published one has 230). Then the
Yang-style query that finds the lizard's topology (13 links, DOF 4, every
loop a five-bar, drivers on the ground, κ = 0).

Usage: ``python benchmarks/bench_atlas.py [--max-links N]``
"""

from __future__ import annotations

import argparse
import time

from topo.synthesis.atlas import atlas
from topo.synthesis.contracted import contracted_graphs

PUBLISHED = [(4, 1, 1), (6, 1, 2), (8, 1, 16), (10, 1, 230), (12, 1, 6856), (5, 2, 1), (7, 2, 3), (9, 2, 35)]


def pyslvs_atlas(links: int, dof: int):
    """(count, seconds) of pyslvs's structural synthesis, or None when pyslvs is not installed."""
    try:
        from pyslvs.graph import contracted_graph, contracted_link_synthesis, conventional_graph, link_synthesis
    except ImportError:
        return None
    joints = (3 * (links - 1) - dof) // 2
    start = time.perf_counter()
    count = 0
    for assortment in link_synthesis(links, joints):  # number synthesis
        graphs = contracted_graph(assortment)
        for contracted in contracted_link_synthesis(assortment):
            count += len(conventional_graph(graphs, contracted, 1))  # 1: no degenerate chains
    return count, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-links", type=int, default=12, help="largest atlas timed (default 12)")
    args = parser.parse_args()
    try:
        import pyslvs  # noqa: F401
        have_pyslvs = True
    except ImportError:
        have_pyslvs = False
    print(f"pyslvs: {'installed' if have_pyslvs else 'not installed (no comparison)'}")
    print(f"{'links':>5} {'DOF':>3} {'chains':>7} {'published':>9} {'topo s':>8} {'pyslvs':>14}")
    for links, dof, published in PUBLISHED:
        if links > args.max_links:
            continue
        contracted_graphs.cache_clear()  # each atlas timed from scratch
        atlas.cache_clear()
        start = time.perf_counter()
        count = len(atlas(links, dof))
        seconds = time.perf_counter() - start
        theirs = pyslvs_atlas(links, dof)
        other = "-" if theirs is None else f"{theirs[0]} in {theirs[1]:.2f} s"
        print(f"{links:>5} {dof:>3} {count:>7} {published:>9} {seconds:>8.2f} {other:>14}", flush=True)
    from topo.synthesis.query import query

    start = time.perf_counter()
    chains = atlas(13, 4)
    enumerated = time.perf_counter() - start
    found = query(chains, loops="five-bar", drivers_on_ground=True, kappa=0)
    total = time.perf_counter() - start
    print(f"lizard query (13 links, DOF 4, five-bar loops, drivers on the ground, kappa 0): "
          f"{len(chains)} chains in {enumerated:.2f} s, {len(found)} inversions found, {total:.2f} s in all")


if __name__ == "__main__":
    main()
