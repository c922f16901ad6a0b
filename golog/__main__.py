"""``python -m golog [FILES]``: the frame browser."""

import sys

from golog.repl import main

if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
    except BrokenPipeError:      # the reader of our output went away (``| head``)
        sys.stderr.close()
        sys.exit(0)
