"""Errors the command-line tools report instead of a traceback."""


def error_message(e):
    """The message for `e`: 'PATH: No such file or directory' for a failed open,
    else its own text (which may list several problems, one per line)."""
    if isinstance(e, OSError) and e.filename is not None and e.strerror:
        return f"{e.filename}: {e.strerror}"
    return str(e).strip() or type(e).__name__
