"""What the CLI says when the machine, not the input, stops a command: an OS error at the edge, a stop signal.

Each becomes one line naming the path (or the signal) and what to do; no traceback.
"""

from __future__ import annotations

import errno

from architecture.interrupts import signal_name

#: What to do about an OS error, by ``errno``.
_ADVICE = {
    errno.ENOSPC: "no space left on the device (disk full): free space and run the command again",
    errno.EDQUOT: "disk quota exceeded: free space and run the command again",
    errno.EROFS: "read-only file system: choose a folder on a writable one",
    errno.EACCES: "permission denied: choose a folder you may write to (or change its permissions)",
    errno.EPERM: "operation not permitted: choose a folder you may write to",
    errno.ENOTDIR: "a part of the path is a file, not a folder: choose another path",
    errno.EISDIR: "is a folder, a file was expected",
    errno.EEXIST: "already exists and is not a folder: choose another path",
    errno.ENOENT: "no such file or folder (or none can be made there): choose another path",
    errno.ENAMETOOLONG: "the name is too long",
    errno.EIO: "input/output error of the device: check the disk",
}


def os_error_line(error: OSError) -> str:
    """``<path>: <what happened and what to do>`` for an OS error (the second path too, for a rename)."""
    path = error.filename if error.filename is not None else ""
    if error.filename2 is not None:
        path = f"{path} -> {error.filename2}"
    advice = _ADVICE.get(error.errno or 0, error.strerror or str(error))
    return f"{path}: {advice}" if path else advice


def is_disk_full(error: OSError) -> bool:
    """True for ENOSPC and EDQUOT (space can be freed, and the command run again)."""
    return error.errno in (errno.ENOSPC, errno.EDQUOT)


def interrupted_line(signum: int, state: str) -> str:
    """``interrupted by SIGTERM: <state>``."""
    return f"interrupted by {signal_name(signum)}: {state}"
