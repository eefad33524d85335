"""The `ugv` command line: one front door to the controller, the emulator and the log tools."""
