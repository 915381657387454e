"""_errors.py: skirt statuses as a Python enum and SkirtError, raised by every call that fails."""
import enum

from ._lib import lib


class Status(enum.IntEnum):
    """skirt_status values (skirt.h)."""
    OK = 0
    INVALID_ARGUMENT = 1
    INVALID_SIZE = 2
    INVALID_VALUE = 3
    IO = 4
    FORMAT = 5
    VERSION = 6
    NO_DEVICE = 7
    DEVICE = 8
    BUILD = 9
    OUT_OF_MEMORY = 10
    CANCELLED = 11
    UNSUPPORTED = 12
    INTERNAL = 13


class SkirtError(Exception):
    """A failed skirt call: .status is a Status (or the raw int for codes newer than this package),
    .message the library's message naming the file, entry or field at fault."""

    def __init__(self, status, message):
        try:
            status = Status(status)
        except ValueError:
            pass
        self.status = status
        self.message = message
        name = status.name if isinstance(status, Status) else str(status)
        super().__init__(f"[{name}] {message}")


def check(status, ctx=None):
    """Raises SkirtError unless status is SKIRT_OK; the message comes from ctx (a raw handle) when given."""
    if status == 0:
        return
    raw = lib.skirt_context_last_error(ctx) if ctx else lib.skirt_last_error()
    message = raw.decode("utf-8", "replace") if raw else ""
    if not message:
        message = lib.skirt_status_string(status).decode()
    raise SkirtError(status, message)
