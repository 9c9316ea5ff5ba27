"""Helpers for tests that interrupt a child process."""

import signal


def sigint_as_a_terminal_gives_it() -> None:
    """``preexec_fn`` of a child that a test sends Ctrl-C: SIGINT at its default, so Python handles it.

    A shell starts background jobs with SIGINT ignored, and the ignore is inherited across exec; Python
    leaves an ignored SIGINT ignored, so a suite run in the background (``make test &``) would see its
    children finish instead of taking the Ctrl-C.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
