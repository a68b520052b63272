"""Errors the command-line tools report as one line instead of a traceback."""


def one_line(e):
    """`e` as one line: 'PATH: No such file or directory' for a failed open."""
    if isinstance(e, OSError) and e.filename is not None and e.strerror:
        return f"{e.filename}: {e.strerror}"
    text = str(e).strip()
    return text.splitlines()[0] if text else type(e).__name__
