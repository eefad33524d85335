"""The controller's error root: every error it raises on purpose derives from UGVError."""


class UGVError(Exception):
    """An error the `ugv` tools report as ``ugv: error: ...`` without a traceback."""


class PortError(UGVError, OSError):
    """A serial port cannot be opened or has gone away."""


class PortMissingError(PortError, FileNotFoundError):
    """The serial device does not exist (unplugged, wrong path)."""


class PortBusyError(PortError):
    """Another process holds the serial device."""


class PortDeniedError(PortError, PermissionError):
    """This user may not open the serial device."""
