import os
import sys

from planner.cli import main

status = main()
sys.stdout.flush()
sys.stderr.flush()
# Exit without freeing the task object by object, which takes seconds for a large one (the
# time limit covers the run, and the system frees the memory at once).
os._exit(status)
