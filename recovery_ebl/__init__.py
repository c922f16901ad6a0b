"""The execution supervisor: dispatch, monitor, diagnose, recover, learn from the tutor."""
