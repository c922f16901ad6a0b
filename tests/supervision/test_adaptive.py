"""Motion-level recovery (seed 002): nodes, adaptive nodes from a demonstration, the key map,
reuse with another goal, nested recovery, what goes back to the task level, bad input."""
import json

import numpy as np
import pytest

from cell import OperationalServer, Pose
from cell.dataset import SCENE_FEED, SCENE_PALLET
from cell.faults import Fault, inject
from cell.operation import ElementaryOperation
from golog.kb import KnowledgeBase
from golog.show import show_frame
from planner.operation import TaskOperation
from recovery_ebl.adaptive import (
    AnomalyClassifier,
    MotionRecovery,
    PromptDemonstrator,
    ScriptedDemonstrator,
    demonstration_path,
    part_shape,
    training_windows,
)
from recovery_ebl.errors import NodeError
from recovery_ebl.nodes import Adaptations, AdaptiveNode, TaskGraph, check_transform, matrix_position, pose_matrix


@pytest.fixture(scope="module")
def classifier():
    windows, labels, groups = training_windows(12, 1)
    return AnomalyClassifier().fit(windows, labels, groups)


def staged(seed, tool="gp_3"):
    s = OperationalServer(seed=seed)
    s.stage(pallet=SCENE_PALLET, feed=SCENE_FEED, settle=0)
    s.stage(tool=tool)
    return s


def pick_step(s, tool, part):
    goal = s.location(part)
    above = (goal.x * 1000, goal.y * 1000, s.layout.robot.safe_z * 1000, 0.0)
    ops = [ElementaryOperation("transfer", s.robot, (above,)),
           ElementaryOperation("approach", s.robot, (Pose(goal.x, goal.y, goal.z, goal.theta).position(),)),
           ElementaryOperation("grasp", tool, (part,)), ElementaryOperation("depart", s.robot, (above,))]
    return TaskOperation(f"pick_{part}", "pick_part_from_pallet", [part], [], [], ops)


def run_pick(recovery, s, step, before=None):
    results = []
    for i, op in enumerate(step.elementary):
        if before is not None:
            before(s, op)
        following = step.elementary[i + 1] if i + 1 < len(step.elementary) else None
        results.append(recovery.run(s, step, i, op, following))
    return results


def finger_obstruction(s, op):
    if op.operation == "approach":
        inject(s, Fault("obstruction", 1.0), s.path("approach", op.arguments[0]), np.random.default_rng(0))


def test_the_graph_has_a_node_per_operation_of_each_operator_and_its_successor():
    s = staged(1)
    steps = [pick_step(s, "gp_3", "peg_o2"), pick_step(s, "gp_3", "p_o4")]
    graph = TaskGraph(steps)
    assert [(n.node_id, n.motion, n.successor) for n in graph.nodes.values()] == \
        [(1, "transfer", 2), (2, "approach", 3), (3, "grasp", 4), (4, "depart", None)]
    assert graph.node_of(steps[1], 1) is graph.nodes[2]
    kb = KnowledgeBase()
    graph.write(kb)
    assert "successor: 3" in show_frame(kb.frames, "node_2") and "motion: approach" in show_frame(kb.frames, "node_2")


def test_a_demonstration_becomes_an_adaptive_node_that_recovers_the_next_pick_without_the_tutor(classifier):
    adaptations, tutor = Adaptations(), ScriptedDemonstrator()
    s = staged(4)
    step = pick_step(s, "gp_3", "peg_o2")
    recovery = MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor)
    results = run_pick(recovery, s, step, finger_obstruction)
    assert [r.outcome.value for r in results] == ["completed", "completed", "holding", "completed"]
    assert results[1].operation == "follow" and tutor.calls == 1
    assert [(e.key, e.recovered_by) for e in recovery.events] == [((2, "tool_collision", "round"), "demonstration")]
    node = adaptations.find((2, "tool_collision", "round"))
    assert node is not None and np.allclose(node.transform[:3, :3], pose_matrix((0, 0, 0, 90))[:3, :3])
    # another peg elsewhere on the pallet: the same key, the adaptive node's goal follows the new pick
    s = staged(6)
    step = pick_step(s, "gp_3", "peg_o1")
    recovery = MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor)
    results = run_pick(recovery, s, step, finger_obstruction)
    assert [r.outcome.value for r in results] == ["completed", "completed", "holding", "completed"]
    assert tutor.calls == 1 and recovery.events[0].recovered_by == "adaptive_node"
    assert node.uses == node.successes == 1
    end = s.world.pose()
    assert abs(np.degrees(end.theta)) < 1       # the depart turned it back
    kb = KnowledgeBase()
    adaptations.write(kb)
    assert "key(2, tool_collision, round, adaptive_node_1001)" in show_frame(kb.frames, "adaptations")


def test_an_adaptation_is_not_reused_on_a_part_of_another_shape(classifier):
    adaptations, tutor = Adaptations(), ScriptedDemonstrator()
    s = staged(4)
    step = pick_step(s, "gp_3", "peg_o2")
    run_pick(MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor), s, step, finger_obstruction)
    s = staged(4, tool="gp_1")
    step = pick_step(s, "gp_1", "sp_o1")
    assert part_shape(s, "sp_o1") == "elongated"
    recovery = MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor)
    results = run_pick(recovery, s, step, finger_obstruction)
    # the tutor has no motion for a finger on something beside an elongated part: the task level takes it
    assert not results[1].ok and results[1].operation == "approach"
    assert recovery.events[0].key == (2, "tool_collision", "elongated") and recovery.events[0].recovered_by == "task_level"
    assert (2, "tool_collision", "elongated") in adaptations.declined and tutor.calls == 2
    run_pick(MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor), staged(5, tool="gp_1"), step,
             finger_obstruction)
    assert tutor.calls == 2                      # not asked again


def test_an_anomaly_during_a_recovery_is_recovered_one_level_deeper(classifier):
    adaptations, tutor = Adaptations(), ScriptedDemonstrator()
    s = staged(4)
    step = pick_step(s, "gp_3", "peg_o2")
    run_pick(MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor), s, step, finger_obstruction)

    pushed = []

    def push_during_recovery(follow):
        if not pushed:              # the first recovery motion only: a person walks into it
            pushed.append(follow)
            inject(s2, Fault("bump", 1.0, at=0.4, direction=0.0), s2.path("follow", follow.arguments[0]),
                   np.random.default_rng(1))
    s2 = staged(6)
    step = pick_step(s2, "gp_3", "peg_o1")
    recovery = MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor, before_operation=push_during_recovery)
    results = run_pick(recovery, s2, step, finger_obstruction)
    keys = [(e.key[0], e.key[1], e.depth, e.recovered_by) for e in recovery.events]
    assert keys[0][:3] == (2, "tool_collision", 1) and keys[1][:3] == (1001, "human_collision", 2)
    assert keys[0][3] == "nested_recovery" and results[2].outcome.value == "holding"


def test_beyond_the_depth_bound_the_failure_goes_back_to_the_task_level(classifier):
    adaptations, tutor = Adaptations(), ScriptedDemonstrator()
    s = staged(4)
    step = pick_step(s, "gp_3", "peg_o2")
    recovery = MotionRecovery(TaskGraph([step]), adaptations, classifier, tutor, max_depth=0)
    results = run_pick(recovery, s, step, finger_obstruction)
    assert not results[1].ok and tutor.calls == 0 and len(adaptations) == 0


def test_no_object_and_slips_are_left_to_the_task_level(classifier):
    s = staged(4)
    step = pick_step(s, "gp_3", "peg_o2")
    tutor = ScriptedDemonstrator()
    recovery = MotionRecovery(TaskGraph([step]), Adaptations(), classifier, tutor)
    s.world.remove_part("peg_o2")
    results = run_pick(recovery, s, step)
    assert results[2].outcome.value == "nothing_grasped" and tutor.calls == 0


def test_transforms_and_poses():
    a, b = (100, 200, 30, 20), (130, 180, 50, 110)
    relative = np.linalg.inv(pose_matrix(a)) @ pose_matrix(b)
    assert np.allclose(matrix_position(pose_matrix(a) @ relative, 20), b)
    with pytest.raises(NodeError, match="singular"):
        check_transform(np.zeros((4, 4)))
    with pytest.raises(NodeError, match="rigid motion about the vertical"):
        check_transform(np.diag([2.0, 1, 1, 1]))
    with pytest.raises(NodeError, match="finite 4x4"):
        check_transform([[1, 2], [3, 4]])


def demo_node(samples=40):
    u = np.linspace(0, 1, samples)[:, None]
    start, goal = np.array([100, 300, 60, 0.0]), np.array([100, 300, 35, 90.0])
    demo = start + (goal - start) * (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5)
    return AdaptiveNode.from_demonstration(1001, (21, "tool_collision", "round"), demo, 0.021, (100, 300, 35, 0))


def test_a_demonstration_too_short_to_fit_is_refused_and_nothing_is_added():
    with pytest.raises(NodeError, match="too short"):
        demo_node(samples=3)
    with pytest.raises(NodeError, match="positions"):
        AdaptiveNode.from_demonstration(1, (1, "human_collision", "any"), np.zeros((40, 3)), 0.02, (0, 0, 0, 0))


def test_adaptations_save_and_load_and_refuse_foreign_files(tmp_path):
    adaptations = Adaptations()
    adaptations.add(demo_node())
    adaptations.declined.add((7, "tool_collision", "elongated"))
    path = tmp_path / "adaptations.json"
    adaptations.save(path)
    again = Adaptations.load(path)
    node = again.find((21, "tool_collision", "round"))
    assert np.allclose(node.dmp.rollout(), adaptations.nodes[1001].dmp.rollout())
    assert again.declined == {(7, "tool_collision", "elongated")}
    with pytest.raises(NodeError, match="has an adaptation already"):
        again.add(demo_node())
    path.write_text("{")
    with pytest.raises(NodeError, match=r"adaptations.json:1:2: not JSON"):
        Adaptations.load(path)
    path.write_text(json.dumps({"format": "adaptations 1", "nodes": [{"node_id": 1}]}))
    with pytest.raises(NodeError, match="node 1: not an adaptive node"):
        Adaptations.load(path)
    bad = adaptations.nodes[1001].to_dict()
    bad["transform"] = np.zeros((4, 4)).tolist()
    path.write_text(json.dumps({"format": "adaptations 1", "nodes": [bad]}))
    with pytest.raises(NodeError, match="singular"):
        Adaptations.load(path)


def test_a_rollout_out_of_reach_is_refused_before_anything_moves(classifier):
    s = staged(4)
    node = demo_node()
    far = node.trajectory(s.world.pose().position(), (2000, 0, 35, 0), s.world.dt_sample)
    before = (s.world.t, s.world.pose())
    with pytest.raises(Exception, match="out of the arm's reach"):
        s.check(ElementaryOperation("follow", s.robot, (far,)))
    assert (s.world.t, s.world.pose()) == before


def test_a_person_at_the_prompt_gives_waypoints():
    lines = iter(["1 2 3", "10 20 30 0", "x y z r", "11, 21, 31, 5", ""])
    said = []
    tutor = PromptDemonstrator(read=lambda prompt: next(lines), write=said.append)
    s = staged(1)
    from recovery_ebl.adaptive import Situation
    points = tutor.waypoints(s, Situation((2, "human_collision", "any"), ElementaryOperation("dwell", s.robot),
                                          (0, 0, 0, 0), None, 1))
    assert points == [(10.0, 20.0, 30.0, 0.0), (11.0, 21.0, 31.0, 5.0)]
    assert any("not four numbers" in line for line in said)
    path = demonstration_path((0, 0, 0, 0), points, 0.02)
    assert path[-1] == pytest.approx((11.0, 21.0, 31.0, 5.0))


@pytest.mark.slow
def test_a_supervised_assembly_recovers_at_the_motion_level_and_keeps_every_part(classifier, tmp_path):
    """Seed 2 meets a finger on something at a pick: demonstrated, then the campaign's keys."""
    from recovery_ebl.adaptive import AdaptiveSetup
    from recovery_ebl.campaign import supervised_run
    from recovery_ebl.faults import ADAPTIVE_FAULTS

    from .conftest import KB_FILE
    setup = AdaptiveSetup(Adaptations(), classifier, ScriptedDemonstrator())
    run = supervised_run(KB_FILE, 2, 5, None, ADAPTIVE_FAULTS, adaptive=setup)
    summary = run.summary()
    motion = summary["motion_level"]
    assert motion["anomalies"] >= 1 and motion["demonstrations"] >= 1 and len(setup.adaptations) >= 1
    assert any(e["recovered_by"] == "demonstration" for e in motion["events"])
    assert run.parts == [] and (run.report.completed or run.report.safe_stop is not None)
    setup.adaptations.save(tmp_path / "nodes.json")
    again = Adaptations.load(tmp_path / "nodes.json")
    assert set(again.nodes) == set(setup.adaptations.nodes)


def synthetic_runs(seed, n=12, samples=40):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, samples)[:, None]
    return [np.hstack([np.sin(np.pi * t) * 50 + rng.normal(0, 1, (samples, 6)), rng.normal(0, 0.01, (samples, 9))])
            for _ in range(n)]


def test_node_detectors_are_learned_per_node_saved_and_refused_when_foreign(tmp_path):
    from recovery_ebl.adaptive import NodeDetectors
    detectors = NodeDetectors.fit({3: synthetic_runs(1), 4: synthetic_runs(2, n=4)})
    assert set(detectors) == {3}                     # node 4 has too few executions to learn from
    odd = synthetic_runs(9, n=1)[0]
    odd[20:, 2] += 40.0
    assert detectors[3].flag(odd) is not None and all(detectors[3].flag(r) is None for r in synthetic_runs(1)[8:])
    path = tmp_path / "detectors.json"
    detectors.save(path)
    assert NodeDetectors.load(path)[3].flag(odd) == detectors[3].flag(odd)
    path.write_text('{"format": "node detectors 1", "detectors": {"3": {"n_states": 2}}}')
    with pytest.raises(NodeError, match="node 3: not an anomaly detector"):
        NodeDetectors.load(path)
    path.write_text("[1,")
    with pytest.raises(NodeError, match=r"detectors.json:1:4: not JSON"):
        NodeDetectors.load(path)


def test_a_nodes_detector_watches_its_motion_online_and_stops_it(classifier):
    from recovery_ebl.adaptive import NodeDetectors
    s = staged(4)
    step = pick_step(s, "gp_3", "peg_o2")
    detectors = NodeDetectors.fit({1: synthetic_runs(3)})
    detectors[1].threshold_ = float("inf")          # everything is unlikely: it flags once its window is full
    recovery = MotionRecovery(TaskGraph([step]), Adaptations(), classifier, None, detectors=detectors)
    start = s.monitor.count
    result = recovery.run(s, step, 0, step.elementary[0], step.elementary[1])
    assert not result.ok and result.reason == "condition: the signals are unlikely under the node's nominal HMM"
    assert result.event_sample - start == detectors[1].window - 1
    assert s.watchers == [] and recovery.events and recovery.events[0].key[0] == 1


def _adaptive_script():
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "examples" / "cranfield" / "adaptive.py"
    spec = importlib.util.spec_from_file_location("cranfield_adaptive", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_campaign_script_refuses_bad_options_before_running():
    script = _adaptive_script()
    with pytest.raises(SystemExit) as exit_:
        script.main(["--plot", "campaign.png"])          # one run: nothing to plot
    assert exit_.value.code == 2
    with pytest.raises(SystemExit) as exit_:
        script.main(["--runs", "2", "--plot", "campaign.txt"])
    assert exit_.value.code == 2


def test_the_campaign_script_says_when_its_files_are_foreign(tmp_path, capsys):
    script = _adaptive_script()
    bad = tmp_path / "nodes.json"
    bad.write_text('{"format": "something else"}')
    assert script.main(["--faults", "0", "--adaptations", str(bad)]) == 1
    assert "not a file of adaptations" in capsys.readouterr().err
