"""Blocks of a graph and the blocks between two nodes, against networkx on random graphs."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from topo.blocks import blocks, blocks_between


def _random_graph(seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 30))
    graph = nx.gnm_random_graph(n, int(rng.integers(1, 2 * n)), seed=seed)
    return graph.subgraph(max(nx.connected_components(graph), key=len)).copy() if seed % 3 else graph


def _adjacency(graph: nx.Graph) -> dict:
    return {n: list(graph[n]) for n in graph}


@pytest.mark.parametrize("seed", range(60))
def test_blocks_equal_networkx(seed):
    graph = _random_graph(seed)
    graph.remove_nodes_from([n for n in list(graph) if graph.degree(n) == 0])
    ours = sorted(sorted(b) for b in blocks(_adjacency(graph)))
    assert ours == sorted(sorted(b) for b in nx.biconnected_components(graph))


@pytest.mark.parametrize("seed", range(30))
def test_blocks_between_follow_the_block_cut_tree(seed):
    graph = _random_graph(seed)
    graph.remove_nodes_from([n for n in list(graph) if graph.degree(n) == 0])
    nodes = sorted(graph)
    if len(nodes) < 2:
        return
    start, end = nodes[0], nodes[-1]
    way = blocks_between(_adjacency(graph), start, end)
    if not nx.has_path(graph, start, end):
        assert way is None
        return
    assert way is not None and way[0][1] == start and way[-1][2] == end
    for (block, enter, leave), following in zip(way, way[1:] + [None], strict=True):
        assert {enter, leave} <= block
        assert len(block) == 2 or nx.is_biconnected(graph.subgraph(block))
        if following is not None:
            assert following[1] == leave  # consecutive blocks meet at the cut node
    # every path from start to end passes through each cut node on the way
    for _, _, cut in way[:-1]:
        rest = graph.copy()
        rest.remove_node(cut)
        assert not nx.has_path(rest, start, end)


@pytest.mark.slow
def test_a_long_chain_recurses_nowhere():
    chain = {i: [j for j in (i - 1, i + 1) if 0 <= j < 20000] for i in range(20000)}
    assert len(blocks(chain)) == 19999
    assert len(blocks_between(chain, 0, 19999)) == 19999
