import os
import sys


def _main() -> int:
    if sys.argv[1:2] == ["frames"]:        # python -m planner frames KB...: plan from a knowledge base's frames
        from planner.frames_cli import main as frames_main

        return frames_main(sys.argv[2:])
    from planner.cli import main  # python -m planner DOMAIN PROBLEM

    return main()


try:
    status = _main()
    sys.stdout.flush()
except BrokenPipeError:                    # the reader of our output went away (`| head`): not an error
    status = 0
sys.stderr.flush()
# Exit without freeing the task object by object, which takes seconds for a large one (the
# time limit covers the run, and the system frees the memory at once).
os._exit(status)
