"""Hardware-in-the-loop emulator: impersonates the vehicle's Arduino on a pseudo-terminal."""
