"""The paper's two mechanisms, checked in real runs: each test fails when its mechanism is unplugged.

Unplugging the prospection update from the cycle (``Agent.step``) leaves the full run without bottom-up links;
unplugging the top-down dispatch (the effectance branch of ``Agent._execute``) leaves full and top-down runs
without sub-goals. Both were checked by deleting the call and watching these tests fail.
"""

from __future__ import annotations

from tests.twin.experiment.conftest import ShortReproduction
from twin.experiment.run_folder import RunResult, load_run


def bottom_up_links(run: RunResult) -> list[tuple[str, str]]:
    """(downstream, upstream) of every bottom-up link event, checked against the final memory graph."""
    links = [(link.downstream, link.upstream) for link in run.links if link.origin == "bottom-up"]
    for downstream, upstream in links:
        assert upstream in run.nodes[downstream].inbound, (downstream, upstream)
    return links


def top_down_subgoals(run: RunResult) -> list[str]:
    """Goals of the final memory that the top-down policy created, each linked under one upstream goal."""
    subgoals = [name for name, node in run.nodes.items() if node.node_type == "goal" and node.origin == "top-down"
                and name.startswith("reach_pnode_")]
    for name in subgoals:
        assert "top-down" in run.nodes[name].inbound.values(), name
    return subgoals


def test_full_run_creates_bottom_up_links_and_top_down_subgoals(short_reproduction: ShortReproduction) -> None:
    run = load_run(short_reproduction.run_dir("full"))
    assert run.done
    assert len(bottom_up_links(run)) >= 1
    assert len(top_down_subgoals(run)) >= 1


def test_top_down_run_creates_subgoals_and_no_links(short_reproduction: ShortReproduction) -> None:
    run = load_run(short_reproduction.run_dir("top-down"))
    assert run.done
    assert len(top_down_subgoals(run)) >= 1
    assert bottom_up_links(run) == []


def test_baseline_run_creates_neither(short_reproduction: ShortReproduction) -> None:
    run = load_run(short_reproduction.run_dir("baseline"))
    assert run.done and len(run.trial_iterations) == 60
    assert bottom_up_links(run) == [] and top_down_subgoals(run) == []
    assert run.links == ()
