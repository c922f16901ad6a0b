"""Plan the Cranfield benchmark assembly and execute it in the simulated cell under supervision.

    python examples/cranfield/run.py --faults 0 --seed 1            # the whole assembly, a report
    python examples/cranfield/run.py --faults 0 --seed 1 --json     # the DESIGN.md contract
    python examples/cranfield/run.py --faults 5 --seed 1            # five faults, recovered
    python examples/cranfield/run.py --faults 5 --seed 1 --runs 20 --plot autonomy.png   # a campaign
    python examples/cranfield/run.py --seed 1 --animate cell.gif    # the assembly, animated
    python examples/cranfield/run.py --seed 1 --trace insert.png --trace-op 20.2
    python examples/cranfield/run.py --seed 1 --show 30             # task operation 30 as a frame

The cell is built from the knowledge base's frames; every task operation's elementary operations
run in it in order, each checked against its monitoring profile, and the task operation's goals
against the sensors; at the end the simulation's bodies must show the 17 components at their
places in the fixture and the knowledge base's state must be the plan's goal state. With --faults N,
N faults are provoked at random places of the plan (a thrown object, a defective part: those the
cell can come back from; --fault-menu every for all of seed 000's classes) and the supervisor
diagnoses and recovers from each: by a stored episode, by replanning, or by asking the scripted
tutor, whose answer it generalises and stores. With --runs R the episode store (--store FILE, else
one in memory) is kept from run to run, so that the tutor is needed less each time.

Exit status 0 when every run completed, 1 when one did not (or the knowledge base is refused), 2
for a usage error.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from cell.arguments import number
from cell.errors import CellError
from cell.render import ANIMATION_SUFFIXES, PICTURE_SUFFIXES, draw_series, draw_trace, scene, write_animation
from golog.errors import GologError
from planner.errors import PlannerError
from recovery_ebl.campaign import campaign_summary, supervised_run
from recovery_ebl.errors import SupervisorError
from recovery_ebl.faults import EVERY_FAULT, RECOVERABLE
from recovery_ebl.monitoring import FEATURE_NAMES, step_profiles
from recovery_ebl.store import EpisodeStore
from recovery_ebl.supervisor import RunReport, Supervisor
from skil.data import MEASURED_TRACES

KB_FILE = Path(__file__).resolve().parent / "cranfield.golog"


def _operation(text: str) -> tuple[int, int]:
    step, _, elementary = text.partition(".")
    try:
        pair = int(step), int(elementary or 1)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not N or N.M (task operation N, its M-th elementary "
                                         "operation)") from None
    if min(pair) < 1:
        raise argparse.ArgumentTypeError(f"'{text}': operations count from 1")
    return pair


def build_parser() -> argparse.ArgumentParser:
    first, _, rest = __doc__.partition("\n")
    parser = argparse.ArgumentParser(description=first, formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=rest)
    parser.add_argument("--faults", type=number(int, 0), default=0, help="faults to provoke in each run (default 0)")
    parser.add_argument("--fault-menu", choices=("recoverable", "every"), default="recoverable",
                        help="which faults: those the cell recovers from alone (default), or every class of seed "
                             "000's problems and the part faults")
    parser.add_argument("--store", metavar="FILE", help="the episode store (SQLite; default: one in memory)")
    parser.add_argument("--plot", metavar="FILE", help="with --runs: tutor calls per fault and recoveries by kind "
                                                       "against the run (.svg, or .png with matplotlib)")
    parser.add_argument("--seed", type=number(int, 0), default=1, help="seed of the (first) run (default 1)")
    parser.add_argument("--runs", type=number(int, 1), default=1, help="runs, with seeds SEED, SEED+1, ...")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--kb", default=str(KB_FILE), help="the knowledge base to load")
    parser.add_argument("--animate", metavar="FILE", help="draw the (first) run as a .gif (or .mp4 with ffmpeg)")
    parser.add_argument("--every", type=number(int, 1), default=30,
                        help="with --animate: one frame every N sensor samples (default 30: 0.63 s)")
    parser.add_argument("--trace", metavar="FILE", help="plot one operation's force/torque trace against its "
                                                        "monitoring profile (.png or .svg)")
    parser.add_argument("--trace-op", type=_operation, metavar="N.M",
                        help="with --trace: task operation N, elementary operation M (default: the first insert)")
    parser.add_argument("--show", type=number(int, 1), metavar="N",
                        help="print task operation N of the plan as a frame (planning only)")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.faults and (args.animate or args.trace or args.show is not None):
        parser.error("--animate, --trace and --show draw a fault-free run: use them with --faults 0")
    if args.plot and args.runs < 2:
        parser.error("--plot draws a campaign: use it with --runs 2 or more")
    for option, value, suffixes in (("--animate", args.animate, ANIMATION_SUFFIXES), ("--trace", args.trace,
                                                                                      PICTURE_SUFFIXES),
                                    ("--plot", args.plot, PICTURE_SUFFIXES)):
        if value is None:
            continue
        if Path(value).suffix.lower() not in suffixes:
            parser.error(f"{option} {value}: use a {' or '.join(suffixes)} file name")
        if not (Path(value).parent if str(Path(value).parent) else Path(".")).is_dir():
            parser.error(f"{option} {value}: there is no directory {Path(value).parent}")
    if args.trace_op and not args.trace:
        parser.error("--trace-op needs --trace FILE")
    if args.faults:
        return supervised_campaign(args)
    reports, extra = [], {}
    try:
        for run in range(args.runs):
            supervisor = Supervisor.from_file(args.kb, args.seed + run)
            frames = []
            if run == 0 and args.animate:
                _record_frames(supervisor, frames, args.every)
            supervisor.make_plan()
            if run == 0:
                _check_operation_options(parser, args, supervisor.steps)
                if args.show is not None:
                    frame = supervisor.kb.show_frame(supervisor.steps[args.show - 1].name)
                    print(json.dumps({"frame": frame}) if args.json else frame)
                    return 0
            report = supervisor.run(on_step=lambda index, step, frames=frames: frames.append(("step", index, step)))
            reports.append(report)
            if run == 0:
                extra.update(_pictures(args, supervisor, report, frames))
    except (GologError, PlannerError, CellError, SupervisorError) as error:
        return _fail(args, str(error))
    except OSError as error:
        return _fail(args, f"{error.filename}: {error.strerror}")
    summary = campaign(reports) if args.runs > 1 else run_summary(reports[0])
    summary.update(extra)
    if args.json:
        print(json.dumps(summary))
    else:
        print_report(reports, summary)
    return 0 if all(r.completed for r in reports) else 1


def supervised_campaign(args) -> int:
    """Runs with provoked faults, recovered; one store of episodes for them all."""
    menu = RECOVERABLE if args.fault_menu == "recoverable" else EVERY_FAULT
    runs = []
    try:
        store = EpisodeStore(args.store or ":memory:")
        for run in range(args.runs):
            result = supervised_run(args.kb, args.seed + run, args.faults, store, menu)
            runs.append(result)
            if sys.stderr.isatty() and not args.json or args.runs > 1 and not args.json:
                _progress(run + 1, args.runs, result)
        store.close()
    except (GologError, PlannerError, CellError, SupervisorError) as error:
        return _fail(args, str(error))
    except OSError as error:
        return _fail(args, f"{error.filename}: {error.strerror}")
    summary = campaign_summary(runs) if args.runs > 1 else runs[0].summary()
    if args.plot:
        try:
            summary["plot"] = draw_autonomy(runs, args.plot, args.faults)
        except CellError as error:
            return _fail(args, str(error))
    if args.json:
        print(json.dumps(summary))
    else:
        print_campaign(runs, summary)
    return 0 if all(r.report.completed for r in runs) else 1


def _progress(number: int, total: int, run) -> None:
    s = run.summary()
    by = s["recovered_by"]
    print(f"run {number}/{total} (seed {s['seed']}): {'completed' if s['completed'] else 'safe stop'}; "
          f"{s['faults_injected']} faults, {s['detected']} detected, {by['episode']} by episode, {by['replan']} by "
          f"replanning, {by['tutor']} by the tutor ({s['tutor_calls']} calls), {s['episodes_learned']} learned; "
          f"{s['seconds']:.1f} s", file=sys.stderr, flush=True)


def print_campaign(runs, summary: dict) -> None:
    rows = summary.get("runs", [summary])
    for _, row in zip(runs, rows):
        print(f"seed {row['seed']}: {'completed' if row['completed'] else 'NOT completed (safe stop)'} in "
              f"{row['seconds']:.2f} s; {row['faults_injected']} faults provoked, {row['detected']} detected, "
              f"{row['diagnosed_correctly']} diagnosed correctly")
        for fault in row["faults"]:
            print(f"  fault: {fault['fault']} ({fault['problem']}) at {fault['operation']}: "
                  f"{'detected, ' + str(fault['diagnosis']) if fault['detected'] else 'not detected'}")
        for rec in row["recoveries"]:
            indent = "  " * rec["depth"]
            if rec["by"] == "unconfirmed":
                print(f"  {indent}{rec['task_operation']} went on, {rec['note']}")
                continue
            plan = "; ".join(rec["plan"]) or "do it again"
            print(f"  {indent}{rec['failure']} in {rec['task_operation']}: {rec['by']}"
                  f"{': ' + plan if rec['by'] != 'none' else ''}{' (' + rec['note'] + ')' if rec.get('note') else ''}")
        if "final_check" in row:
            f = row["final_check"]
            print(f"  final check: {f['components_in_place']} of {f['components']} components at their places in the "
                  f"fixture; the knowledge base's state {'holds' if f['goal_satisfied'] else 'does not hold'} the goal")
        if row.get("safe_stop"):
            print(f"  safe stop: the robot {'parked, its tool stored' if row['robot_safe'] else 'could NOT be made safe'}")
        print("  parts: " + ("; ".join(row["parts_unaccounted"]) if row["parts_unaccounted"] else
                             "every one in a feeder, a pallet, the fixture, on the table or in the bin, as the "
                             "knowledge base has it"))
    if len(rows) > 1:
        by = summary["recovered_by"]
        print(f"{summary['runs_completed']} of {len(rows)} runs completed; {summary['faults_injected']} faults, "
              f"{summary['detected']} detected; recovered by episode {by['episode']}, replanning {by['replan']}, "
              f"the tutor {by['tutor']}; {summary['episodes_learned']} episodes learned; {summary['seconds']:.1f} s")
    if "plot" in summary:
        print(f"wrote {summary['plot']['file']}")


def draw_autonomy(runs, out: str, faults: int) -> dict:
    """Tutor calls per fault and recoveries by kind against the run number."""
    rows = [r.summary() for r in runs]
    calls = {"tutor calls per detected fault": [r["tutor_calls"] / max(r["detected"], 1) for r in rows]}
    kinds = {f"by {k}": [r["recovered_by"][k] for r in rows] for k in ("episode", "replan", "tutor")}
    return draw_series(out, [("tutor calls per fault", calls), ("recoveries", kinds)], "run",
                       f"Autonomy over a campaign of {len(rows)} runs, {faults} faults asked for in each")


def _check_operation_options(parser, args, steps) -> None:
    """--show N and --trace-op N.M name operations of the plan (usage errors, exit 2, if not)."""
    if args.show is not None and args.show > len(steps):
        parser.error(f"--show {args.show}: the plan has {len(steps)} task operations")
    if args.trace_op is not None:
        step, op = args.trace_op
        if step > len(steps):
            parser.error(f"--trace-op {step}.{op}: the plan has {len(steps)} task operations")
        if op > len(steps[step - 1].elementary):
            parser.error(f"--trace-op {step}.{op}: task operation {step} ({steps[step - 1].text()}) has "
                         f"{len(steps[step - 1].elementary)} elementary operations")


def _record_frames(supervisor: Supervisor, frames: list, every: int) -> None:
    """Collect a scene of the cell every `every` samples, titled with the task operation running."""
    title = ["planning"]

    def grab(monitor):
        while frames and frames[-1][0] == "step":
            _, index, step = frames.pop()
            title[0] = f"{index}. {step.text()}"
        if monitor.count % every == 0:
            frames.append((f"{title[0]}\nt = {monitor.world.t:.1f} s", scene(monitor.world)))

    supervisor.cell.monitor.listeners.append(grab)


def _pictures(args, supervisor: Supervisor, report: RunReport, frames: list) -> dict:
    out = {}
    if args.animate:
        scenes = [f for f in frames if f[0] != "step"]
        scenes.append((f"{'assembled' if report.completed else 'stopped'}: {report.plan_length} task operations",
                       scene(supervisor.cell.world)))
        out["animation"] = write_animation(scenes, supervisor.cell.layout, args.animate,
                                           fps=round(1.0 / (args.every * 0.021), 2))
    if args.trace:
        out["trace"] = trace_picture(supervisor, report, args.trace, args.trace_op)
    return out


def trace_picture(supervisor: Supervisor, report: RunReport, out: str, which: tuple[int, int] | None) -> dict:
    """One elementary operation's trace against the F2 averages band of its monitoring profile."""
    if which is None:
        which = next(((s.index, m + 1) for s in report.steps for m, r in enumerate(s.results)
                      if r.operation == "insert"), (1, 1))
    step_index, op_index = which
    if step_index > len(report.steps) or op_index > len(report.steps[step_index - 1].results):
        raise SupervisorError(f"--trace-op {step_index}.{op_index}: the run stopped before that operation")
    step = report.steps[step_index - 1]
    result = step.results[op_index - 1]
    names = step_profiles(supervisor.steps, supervisor.plan.frame_task.initial, supervisor.part_of)
    profile = names[step_index - 1][op_index - 1]
    envelope = supervisor.profiles.envelopes.get(profile)
    if envelope is None:
        raise SupervisorError(f"--trace-op {step_index}.{op_index}: no monitoring profile {profile} "
                              "(train with python -m recovery_ebl train)")
    mean, low, high = (_average_bands(v) for v in (envelope.mean_, envelope.low_, envelope.high_))
    title = f"{step_index}.{op_index} {result.request}  ({step.text})"
    floor = float(np.min(envelope.min_width))          # the averages' least half-width
    band = f"{profile}: sub-interval averages, mean ± max({envelope.k:g} sd, {floor:g})"
    info = draw_trace(out, result.event_trace(), mean, low, high, title, band, result.outcome.value)
    excursions = supervisor.profiles.check(profile, result.event_trace())
    return {"file": info["file"], "operation": str(result.request), "profile": profile,
            "excursions": [str(e) for e in excursions]}


def _average_bands(values):
    """The F2 averages of a feature vector as 15 x 6 steps (each average over its 5 samples)."""
    index = {name: i for i, name in enumerate(FEATURE_NAMES)}
    return np.array([[values[index[f"{c}.avg3_{sample // 5}"]] for c in MEASURED_TRACES] for sample in range(15)])


def run_summary(report: RunReport) -> dict:
    """One run in the DESIGN.md keys, with what the monitor and the final check saw."""
    final = report.final
    deviation = report.deviation
    out = {"completed": report.completed, "faults_injected": 0, "detected": 0, "diagnosed_correctly": 0,
           "recovered_by": {"episode": 0, "replan": 0, "tutor": 0}, "episodes_learned": 0,
           "seconds": round(report.seconds, 3), "seed": report.seed,
           "task_operations": report.plan_length, "executed": sum(s.status.value == "done" for s in report.steps),
           "elementary_operations": report.elementary_operations,
           "elementary_operations_executed": report.executed_operations,
           "unprofiled_operations": report.unprofiled_operations,
           "goals_verified": sum(g.verdict.value == "verified" for s in report.steps for g in s.goals),
           "goals_unobservable": sum(g.verdict.value == "unobservable" for s in report.steps for g in s.goals),
           "simulated_seconds": round(report.simulated_seconds, 2),
           "planning_seconds": round(report.planning_seconds, 3),
           "simulated_per_wall_second": round(report.simulated_seconds / max(report.seconds, 1e-9), 1)}
    if final is not None:
        out["final_check"] = {"components_in_place": final.components_in_place, "components": len(final.components),
                              "goal_satisfied": final.goal_satisfied,
                              "frames_agree": final.frames_agree, "disagreements": final.disagreements,
                              "misplaced": [c.component for c in final.components if not c.ok]}
    if deviation is not None:
        out["safe_stop"] = {"task_operation": deviation.task_operation, "kind": deviation.kind.value,
                            "reason": deviation.reason,
                            "elementary": str(deviation.elementary) if deviation.elementary else None}
    return out


def campaign(reports: list[RunReport]) -> dict:
    runs = [run_summary(r) for r in reports]
    out = {"completed": all(r["completed"] for r in runs), "runs": runs}
    for key in ("faults_injected", "detected", "diagnosed_correctly", "episodes_learned"):
        out[key] = sum(r[key] for r in runs)
    out["recovered_by"] = {k: sum(r["recovered_by"][k] for r in runs) for k in ("episode", "replan", "tutor")}
    out["seconds"] = round(sum(r["seconds"] for r in runs), 3)
    out["runs_completed"] = sum(r["completed"] for r in runs)
    return out


def print_report(reports: list[RunReport], summary: dict) -> None:
    for report, run in zip(reports, summary.get("runs", [summary])):
        width = max(len(step.text) for step in report.steps)
        for step in report.steps:
            marks = "".join("." if r.ok else "x" for r in step.results)
            print(f"{step.index:2d}. {step.text:{width}s} {marks:5s} {step.status.value}")
        print()
        print(f"seed {report.seed}: {run['executed']} of {run['task_operations']} task operations, "
              f"{run['elementary_operations_executed']} elementary operations, {run['goals_verified']} goals verified by "
              f"the sensors ({run['goals_unobservable']} not observable), "
              f"{run['unprofiled_operations']} operations without a monitoring profile")
        if "final_check" in run:
            f = run["final_check"]
            print(f"final check: {f['components_in_place']} of {f['components']} components at their places in "
                  f"the fixture (the simulation's bodies); the knowledge base's state "
                  f"{'holds' if f['goal_satisfied'] else 'does not hold'} the goal; the frames "
                  f"{'agree' if f['frames_agree'] else 'disagree'} with the sensors")
        if "safe_stop" in run:
            print(f"safe stop at {run['safe_stop']['task_operation']}: {run['safe_stop']['reason']}")
        print(f"{'completed' if run['completed'] else 'NOT completed'} in {run['seconds']:.2f} s "
              f"(planning {run['planning_seconds']:.2f} s), {run['simulated_seconds']:.1f} s simulated: "
              f"{run['simulated_per_wall_second']:.0f} simulated seconds per wall second")
        print()
    for name in ("animation", "trace"):
        if name in summary:
            print(f"wrote {summary[name]['file']}")


def _fail(args, message: str) -> int:
    if args.json:
        print(json.dumps({"completed": False, "error": message}))
    else:
        print(f"error: {message}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
