"""The installed version of the stack, from the package metadata."""

from importlib.metadata import PackageNotFoundError, version


def package_version() -> str:
    """The version of the installed ``ugv-stack`` distribution ("unknown" if not installed)."""
    try:
        return version("ugv-stack")
    except PackageNotFoundError:
        return "unknown"
