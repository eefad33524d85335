"""`ugv doctor`: check everything the controller needs on this machine, one line each.

Each line is ``OK <what>: <finding>`` or ``FAIL <what>: <finding> → <fix>``: the config, the
serial device (exists, is a terminal, readable and writable by this user, else the group to
join), the firmware's handshake and versions, the rule base, the I2C bus and the GPIO chip
when the config uses them, and the log directory. Exit 0 when every line is OK, 1 otherwise.
"""

import argparse
import dataclasses
import grp
import importlib.util
import os
import pwd
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from pi_controller.config import Config, ConfigError, load_config
from pi_controller.control.preflight import log_dir_problem, rulebase_problem
from pi_controller.errors import PortBusyError, UGVError
from pi_controller.link.serial_link import Link
from pi_controller.link.session import message_set
from pi_controller.platform.gpio import BACKEND_ENV
from pi_controller.version import package_version

INSTALLED_CONFIG = "/etc/ugv/ugv.toml"
I2C_BUS = "/dev/i2c-1"
GPIO_CHIP = "/dev/gpiochip0"
_EMULATOR_HINT = "without the vehicle: `ugv emulate lab` and `ugv doctor --port PATH`"


@dataclass(frozen=True)
class Check:
    """One finding; ``fix`` is what to do, for a failed check."""

    what: str
    finding: str
    fix: str | None = None

    @property
    def ok(self) -> bool:
        return self.fix is None

    def line(self) -> str:
        if self.ok:
            return f"OK {self.what}: {self.finding}"
        return f"FAIL {self.what}: {self.finding} → {self.fix}"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ugv doctor", description=__doc__.splitlines()[0])
    parser.add_argument("--config", help=f"TOML config file (default: {INSTALLED_CONFIG} if it "
                                         f"exists, else the built-in defaults)")
    parser.add_argument("--port", help="serial device to check (default: the config's)")
    return parser


def check_config(path: str | None) -> tuple[Check, Config]:
    """The config at ``path`` (None: the defaults) and its finding; defaults when it is bad."""
    if path is None:
        return Check("config", f"no {INSTALLED_CONFIG}, using the defaults"), Config()
    try:
        return Check("config", f"{path} is valid"), load_config(path)
    except ConfigError as error:
        return Check("config", f"{error} (the checks below use the defaults)",
                     f"correct it (`ugv config check {path}`); deploy/ugv.example.toml "
                     f"documents every key"), Config()


def _user() -> str:
    return pwd.getpwuid(os.geteuid()).pw_name


def access_fix(path: str, what: str) -> str | None:
    """None if this user may read and write ``path``; else how to get the permission."""
    if os.access(path, os.R_OK | os.W_OK):
        return None
    group = grp.getgrgid(os.stat(path).st_gid).gr_name
    return (f"this user ({_user()}) may not read and write {what} {path}: join the group "
            f"'{group}' (`sudo usermod -aG {group} {_user()}`, then log in again)")


def check_device(port: str) -> Check:
    """The serial device exists and this user may open it (pySerial URLs are not checked)."""
    if "://" in port:
        return Check("serial device", f"{port} is a pySerial URL (not a device file)")
    if not os.path.exists(port):
        return Check("serial device", f"{port} does not exist",
                     "plug the Arduino in (`ls -l /dev/ttyACM* /dev/ttyUSB*` lists the boards); "
                     "install deploy/99-ugv.rules for /dev/ugv-arduino (`sudo udevadm control "
                     f"--reload && sudo udevadm trigger`) or set link.port; {_EMULATOR_HINT}")
    fix = access_fix(port, "the serial device")
    real = os.path.realpath(port)
    name = port if real == port else f"{port} → {real}"
    if fix is None and not is_terminal(port):
        return Check("serial device", f"{name} is not a terminal (a serial device is a tty)",
                     "set link.port to the Arduino's device (`ls -l /dev/ttyACM* /dev/ttyUSB*`)")
    return Check("serial device", f"{name} " + ("is not accessible" if fix else
                                                 "exists, is a terminal, readable and writable"),
                 fix)


def is_terminal(path: str) -> bool:
    """True if ``path`` opens as a terminal (without becoming this process' controlling tty,
    without blocking on a modem line); False if it is something else or does not open."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError:
        return True  # busy or locked: the firmware check says what
    try:
        return os.isatty(fd)
    finally:
        os.close(fd)


def check_firmware(config: Config) -> Check:
    """The firmware says hello with our protocol version and message set."""
    link = Link(config.link, version=package_version(), messages=message_set(config.rangers))
    try:
        link.open()
        connected, _ = link.handshake()
    except PortBusyError as error:
        return Check("firmware", str(error), "stop the program that holds the port (`sudo fuser "
                     f"-v {config.link.port}` names it; a running `ugv run` service: `sudo "
                     "systemctl stop ugv`), then check again")
    except UGVError as error:
        return Check("firmware", str(error),
                     "flash the sketch of arduino_firmware/ (`make -C arduino_firmware uno`, "
                     "then upload it) and check link.baud")
    finally:
        link.close()
    hello = connected.hello
    return Check("firmware", f"{hello.firmware} {hello.version}, protocol {hello.protocol} "
                             f"(compatible), boot {hello.boot}")


def importable(module: str) -> bool:
    """True if ``module`` (dotted) can be imported, without importing it."""
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # a parent package is missing
        return False


def check_bus(what: str, device: str, enable: str, module: str | None) -> Check:
    """A bus device (``/dev/i2c-1``, ``/dev/gpiochip0``) exists, is ours, and has its library."""
    if not os.path.exists(device):
        return Check(what, f"{device} does not exist", enable)
    fix = access_fix(device, what)
    if fix is None and module is not None and not importable(module):
        fix = f"install the Pi extra: `/opt/ugv/venv/bin/pip install 'ugv-stack[pi]'` ({module})"
    return Check(what, f"{device} " + ("is not usable" if fix else "is usable"), fix)


def check_i2c(config: Config, device: str = I2C_BUS) -> Check:
    """The I2C bus, when the compass is read on the Pi."""
    if config.estimator.compass != "pi-i2c":
        return Check("i2c", "not used (estimator.compass = \"arduino\")")
    return check_bus("i2c", device, "enable I2C (`sudo raspi-config nonint do_i2c 0`, reboot)",
                     "smbus2")


def check_gpio(config: Config, device: str = GPIO_CHIP) -> Check:
    """The GPIO chip and library, when the e-stop and LED are used."""
    if not config.gpio.enabled:
        return Check("gpio", "not used (gpio.enabled = false)")
    if os.environ.get(BACKEND_ENV) == "fake":
        return Check("gpio", f"fake pins (${BACKEND_ENV}=fake)")
    return check_bus("gpio", device, "this is not a Raspberry Pi, or its kernel has no GPIO "
                     f"character device; set gpio.enabled = false or ${BACKEND_ENV}=fake",
                     "RPi.GPIO")


def check_rulebase(config: Config) -> Check:
    """The configured rule base loads (and gives the switch threshold when the config leaves
    it to the rule base)."""
    problem = rulebase_problem(config)
    if problem is None:
        return Check("rule base", f"{config.navigator.rulebase} loads")
    return Check("rule base", problem, "set navigator.rulebase to a shipped name or a rule-base "
                 "file (pi_controller/navigation/rulebases/README.md)")


def check_log_dir(directory: str) -> Check:
    """The log directory takes a file, or can be created by this user (probed, then removed)."""
    path = Path(directory).absolute()
    problem = log_dir_problem(directory)
    if problem is None:
        existing = next(p for p in (path, *path.parents) if p.exists())
        finding = "is writable" if existing == path else f"will be created in {existing}"
        return Check("log dir", f"{path} {finding}")
    return Check("log dir", f"{path}: {problem}",
                 f"`sudo install -d -o {_user()} {path}` or set log.dir (the service's "
                 f"LogsDirectory= makes /var/log/ugv)")


def run_checks(config_path: str | None, port: str | None) -> Iterator[Check]:
    """Every check, in order; the firmware is asked only when the device is usable."""
    config_check, config = check_config(config_path)
    yield config_check
    if port:
        config = dataclasses.replace(config, link=dataclasses.replace(config.link, port=port))
    device = check_device(config.link.port)
    yield device
    if device.ok:
        yield check_firmware(config)
    else:
        yield Check("firmware", "not asked", "fix the serial device first")
    yield check_rulebase(config)
    yield check_i2c(config)
    yield check_gpio(config)
    yield check_log_dir(config.log.dir)


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    config_path = args.config
    if config_path is None and os.path.exists(INSTALLED_CONFIG):
        config_path = INSTALLED_CONFIG
    ok = True
    for check in run_checks(config_path, args.port):
        print(check.line(), flush=True)
        ok = ok and check.ok
    return 0 if ok else 1
