"""topo atlas: the published counts, isomorphism against networkx, drawn files, the lizard query."""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from conftest import run_in_process

from topo.analysis import analyze
from topo.cli import main
from topo.loader import load
from topo.synthesis.atlas import atlas, link_assortments
from topo.synthesis.contracted import contracted_graphs
from topo.synthesis.query import ground_orbits

README = Path(__file__).resolve().parents[1] / "README.md"

#: Published atlases: one DOF (Tsai; Mruthyunjaya), two DOF without fractionated chains.
PUBLISHED = [(4, 1, 1), (6, 1, 2), (8, 1, 16), (10, 1, 230), (5, 2, 1), (7, 2, 3), (9, 2, 35)]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def graph_of(chain) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(range(chain.links))
    g.add_edges_from(chain.edges)
    return g


def least_subchain_dof(n: int, edges) -> int:
    """min of 3 (n' - 1) - 2 j' over every set of n' >= 2 links, by brute force over subsets."""
    subsets = np.array([[(s >> v) & 1 for v in range(n)] for s in range(1 << n)], dtype=bool)
    size = subsets.sum(axis=1)
    a, b = np.array(edges).T
    inner = (subsets[:, a] & subsets[:, b]).sum(axis=1)
    proper = (size >= 2) & (size < n)
    return int((3 * (size - 1) - 2 * inner)[proper].min())


@pytest.mark.slow
@pytest.mark.parametrize("links, dof, count", PUBLISHED)
def test_published_counts_from_the_command(capsys, links, dof, count):
    status, out, err = run_cli(capsys, "atlas", "--links", str(links), "--dof", str(dof), "--json")
    assert status == 0 and err == ""
    report = json.loads(out)
    assert (report["links"], report["dof"], report["count"]) == (links, dof, count)
    assert report["joints"] == (3 * (links - 1) - dof) // 2
    assert len(report["chains"]) == count
    assert sum(a["count"] for a in report["assortments"]) == count
    for chain in report["chains"]:
        assert len(chain["edges"]) == report["joints"]
        assert len(chain["loops"]) == report["joints"] - links + 1
        assert chain["kinds"] == [loop["kind"] for loop in chain["loops"]]


def test_eight_link_assortments_match_the_published_table():
    # number synthesis, then 9 chains of 4 binary + 4 ternary, 5 of 5 + 2 + 1 quaternary, 2 of 6 + 2 quaternary
    chains = atlas(8, 1)
    per = {tuple(sorted(a.items())): 0 for a in link_assortments(8, 1)}
    for chain in chains:
        per[tuple(sorted(chain.assortment.items()))] += 1
    assert per == {((2, 4), (3, 4)): 9, ((2, 5), (3, 2), (4, 1)): 5, ((2, 6), (4, 2)): 2,
                   ((2, 6), (3, 1), (5, 1)): 0, ((2, 7), (6, 1)): 0}


@pytest.mark.parametrize("links, dof", [(n, f) if count < 200 else pytest.param(n, f, marks=pytest.mark.slow)
                                        for n, f, count in PUBLISHED])
def test_every_chain_is_a_valid_non_degenerate_chain(links, dof):
    for chain in atlas(links, dof):
        g = graph_of(chain)
        assert nx.is_connected(g) and min(d for _, d in g.degree) >= 2
        assert g.number_of_edges() == len(chain.edges)  # simple: no pair repeated
        assert 3 * (links - 1) - 2 * len(chain.edges) == dof
        assert least_subchain_dof(links, chain.edges) >= 1  # no rigid sub-chain
        assert nx.is_biconnected(g)  # not fractionated
        # the loops are a cycle basis of least total length (networkx's is slow: up to 9 links)
        assert len(chain.loops) == len(chain.edges) - links + 1
        if links <= 9:
            assert sum(map(len, chain.loops)) == sum(map(len, nx.minimum_cycle_basis(g)))


@pytest.mark.parametrize("links, dof", [(4, 1), (6, 1), (8, 1), (5, 2), (7, 2), (9, 2)])
def test_no_two_chains_are_isomorphic_every_pair(links, dof):
    graphs = [graph_of(c) for c in atlas(links, dof)]
    for g, h in itertools.combinations(graphs, 2):
        assert not nx.is_isomorphic(g, h)


@pytest.mark.filterwarnings("ignore:The hashes produced for graphs without node or edge attributes")
def test_no_two_ten_link_chains_are_isomorphic():
    # every pair with the same Weisfeiler-Lehman hash is compared (a different hash proves them apart)
    buckets: dict[str, list[nx.Graph]] = {}
    for chain in atlas(10, 1):
        g = graph_of(chain)
        buckets.setdefault(nx.weisfeiler_lehman_graph_hash(g, iterations=4), []).append(g)
    compared = 0
    for group in buckets.values():
        for g, h in itertools.combinations(group, 2):
            assert not nx.is_isomorphic(g, h)
            compared += 1
    assert sum(len(b) for b in buckets.values()) == 230 and compared > 0


@pytest.mark.slow
@pytest.mark.parametrize("links, dof, fractionated, count", [
    (4, 1, False, 1), (6, 1, False, 2), (5, 2, False, 1), (7, 2, False, 3), (7, 2, True, 4)])
def test_complete_against_every_graph_of_networkx_atlas(links, dof, fractionated, count):
    """Every graph of up to 7 vertices (networkx's graph atlas) filtered by the definition."""
    joints = (3 * (links - 1) - dof) // 2
    found = []
    for g in nx.graph_atlas_g():
        if g.number_of_nodes() != links or g.number_of_edges() != joints or not nx.is_connected(g):
            continue
        if min(d for _, d in g.degree) < 2 or least_subchain_dof(links, list(g.edges)) < 1:
            continue
        if fractionated or nx.is_biconnected(g):
            found.append(g)
    ours = [graph_of(c) for c in atlas(links, dof, fractionated=fractionated)]
    assert len(found) == len(ours) == count
    for g in found:
        assert sum(nx.is_isomorphic(g, h) for h in ours) == 1


def test_fractionated_two_dof_chains_are_a_four_bar_on_a_one_dof_chain():
    # a four-bar sharing one link with a Watt or Stephenson chain: one per link orbit of those
    extra = sum(len(ground_orbits(c)) for c in atlas(6, 1))
    assert len(atlas(9, 2, fractionated=True)) == len(atlas(9, 2)) + extra == 40


def labelled_multigraphs(vertices: int, degrees: tuple[int, ...]):
    """Every labelled connected multigraph (loops allowed) with these vertex degrees."""
    cells = [(i, j) for i in range(vertices) for j in range(i, vertices)]
    left = list(degrees)
    chosen = [0] * len(cells)

    def fill(k: int):
        if k == len(cells):
            if not any(left):
                g = nx.MultiGraph()
                g.add_nodes_from(range(vertices))
                for (i, j), m in zip(cells, chosen, strict=True):
                    g.add_edges_from([(i, j)] * m)
                if nx.is_connected(g):
                    yield g
            return
        i, j = cells[k]
        if i == j and i and left[i - 1]:
            return  # the row before is not complete
        cost = 2 if i == j else 1
        most = left[i] // 2 if i == j else min(left[i], left[j])
        for m in range(most + 1):
            chosen[k] = m
            left[i] -= cost * m if i == j else m
            if i != j:
                left[j] -= m
            yield from fill(k + 1)
            left[i] += cost * m if i == j else m
            if i != j:
                left[j] += m
        chosen[k] = 0

    yield from fill(0)


def test_contracted_graphs_against_a_labelled_enumeration():
    """Multigraphs of rank 3, min degree 3: every labelled realisation of every degree sequence,
    deduplicated by networkx (rank 4, 111 graphs, agrees too but takes minutes)."""
    for rank, expected in ((2, 3), (3, 15)):
        unique: list[nx.MultiGraph] = []
        for n in range(1, 2 * rank - 1):
            e = n + rank - 1
            for degrees in itertools.product(range(3, 2 * e + 1), repeat=n):
                if sum(degrees) != 2 * e or list(degrees) != sorted(degrees, reverse=True):
                    continue
                for g in labelled_multigraphs(n, degrees):
                    if not any(nx.is_isomorphic(g, h) for h in unique):
                        unique.append(g)
        ours = contracted_graphs(rank)
        assert len(ours) == len(unique) == expected
        for c in ours:
            g = nx.MultiGraph()
            g.add_nodes_from(range(c.vertices))
            for u, v, m in c.classes:
                g.add_edges_from([(u, v)] * m)
            assert sum(nx.is_isomorphic(g, h) for h in unique) == 1


def check_file(path: Path, dof: int) -> None:
    report = analyze(load(path))
    assert report["dof"] == {"grubler": dof, "poc": dof, "numeric": dof}, path.name
    assert report["driving"]["valid"], path.name
    assert report["solution"]["solved"], path.name
    assert report["warnings"] == [], path.name  # no special geometry found in the drawing
    assert len(load(path).actuators) == dof


@pytest.mark.parametrize("links, dof", [(4, 1), (6, 1), pytest.param(8, 1, marks=pytest.mark.slow), (5, 2), (7, 2)])
def test_every_written_file_analyzes_with_the_dof_by_all_three_methods(capsys, tmp_path, links, dof):
    status, out, err = run_cli(capsys, "atlas", "--links", str(links), "--dof", str(dof),
                               "--out", str(tmp_path), "--json")
    assert status == 0, err
    report = json.loads(out)
    files = sorted(tmp_path.glob("*.yaml"))
    assert [f.name for f in files] == sorted(report["written"]) and len(files) == report["count"]
    for path in files:
        check_file(path, dof)


@pytest.mark.slow
def test_a_sample_of_ten_link_files_analyze_with_one_dof(tmp_path):
    from topo.synthesis.drawing import drawing

    chains = atlas(10, 1)
    for chain in chains[::46]:  # five chains across the assortments
        path = tmp_path / f"{chain.id}.yaml"
        path.write_text(drawing(chain), encoding="utf-8")
        check_file(path, 1)


def test_written_file_passes_topo_analyze_command(tmp_path):
    assert run_in_process("atlas", "--links", "7", "--dof", "2", "--out", tmp_path).returncode == 0
    done = run_in_process("analyze", tmp_path / "C3.yaml", "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["dof"] == {"grubler": 2, "poc": 2, "numeric": 2}


def lizard_graph() -> nx.Graph:
    m = load("lizard")
    g = nx.Graph()
    for link in m.links:
        g.add_node(link.name, ground=link.name == m.ground)
    for joint in m.joints:
        g.add_edge(*joint.links)
    return g


@pytest.mark.slow
def test_the_lizard_query_finds_the_lizard(capsys):
    status, out, err = run_cli(capsys, "atlas", "--links", "13", "--dof", "4", "--loops", "five-bar",
                               "--drivers-on-ground", "--kappa", "0", "--json")
    assert status == 0, err
    report = json.loads(out)
    lizard = lizard_graph()
    assert lizard.number_of_edges() == report["joints"] == 16
    chains = {c["id"]: c for c in report["chains"]}
    matches = []
    for inversion in report["inversions"]:
        assert inversion["drivers_on_ground"] and inversion["kappa"] == 0
        assert all(inversion["ground"] in d["links"] for d in inversion["drivers"])
        chain = chains[inversion["chain"]]
        assert chain["kinds"] == ["five-bar"] * 4
        g = nx.Graph()
        g.add_nodes_from((v, {"ground": v == inversion["ground"]}) for v in range(13))
        g.add_edges_from(map(tuple, chain["edges"]))
        if nx.is_isomorphic(g, lizard, node_match=lambda a, b: a["ground"] == b["ground"]):
            matches.append(inversion)
    assert len(matches) == 1
    # the README states how many alternatives the query finds
    stated = re.search(r"finds (\d+) alternatives", README.read_text(encoding="utf-8"))
    assert stated and int(stated.group(1)) == report["alternatives"] == len(report["inversions"])


@pytest.mark.slow
def test_output_poc_query_matches_the_links_pinned_to_the_ground(capsys):
    for label, adjacent in (("t^1 r^1", True), ("t^2 r^1", False)):
        status, out, err = run_cli(capsys, "atlas", "--links", "6", "--dof", "1", "--output-poc", label, "--json")
        assert status == 0, err
        report = json.loads(out)
        chains = {c["id"]: c for c in report["chains"]}
        # every inversion of Watt and Stephenson has links of both kinds
        assert report["alternatives"] == sum(len(ground_orbits(c)) for c in atlas(6, 1)) == 5
        for inversion in report["inversions"]:
            g = nx.Graph(list(map(tuple, chains[inversion["chain"]]["edges"])))
            near = set(g[inversion["ground"]])
            expected = sorted(near if adjacent else set(g) - near - {inversion["ground"]})
            assert inversion["outputs"] == expected


@pytest.mark.parametrize("argv, message", [
    (["--links", "5", "--dof", "1"], "is not a whole number"),
    (["--links", "40", "--dof", "1"], "the atlas goes up to"),
    (["--links", "101", "--dof", "90"], "the atlas goes up to"),
    (["--links", "3", "--dof", "2"], "no closed chain"),
    (["--links", "6", "--dof", "1", "--kappa", "-1"], "--kappa"),
    (["--links", "6", "--dof", "1", "--output-poc", "q^7"], "--output-poc"),
    (["--links", "6", "--dof", "1", "--loops", "hexagon"], "invalid choice"),
    (["--links", "six", "--dof", "1"], "invalid int value"),
])
def test_bad_arguments_are_one_clear_error(capsys, argv, message):
    status, out, err = run_cli(capsys, "atlas", *argv)
    assert status == 2 and out == ""
    assert err.startswith("topo: error: ") and message in err and "Traceback" not in err


def test_out_on_a_file_writes_nothing(capsys, tmp_path):
    target = tmp_path / "taken"
    target.write_text("keep", encoding="utf-8")
    status, out, err = run_cli(capsys, "atlas", "--links", "6", "--dof", "1", "--out", str(target))
    assert status == 2 and out == "" and "not a directory" in err
    assert target.read_text(encoding="utf-8") == "keep"


def test_girth_and_loop_filter_agree_with_networkx():
    from topo.synthesis.query import all_loops, girth

    for chain in atlas(10, 1):
        g = graph_of(chain)
        assert girth(chain) == nx.girth(g)
        basis = [len(c) for c in nx.minimum_cycle_basis(g)] if chain.id in ("C1", "C230") else None
        if basis is not None:
            assert all_loops(chain, "four-bar") == (set(basis) == {4})
    assert sum(all_loops(c, "four-bar") for c in atlas(8, 1)) == sum(
        {len(c) for c in nx.minimum_cycle_basis(graph_of(c))} == {4} for c in atlas(8, 1))
