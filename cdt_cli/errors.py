"""Errors a user can act on. The CLI turns them into one line on stderr and exit code 2."""


class CdtError(Exception):
    """Bad input: a message naming the problem, meant for the user, never a traceback."""


class FileFormatError(CdtError):
    """A .cdtmap / .cdtinit file that is not ours, truncated, corrupt, too new, or mismatched."""
