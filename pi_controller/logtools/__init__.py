"""Offline tools on field logs: `ugv log summary`, `ugv log plot`, `ugv log replay`.

:mod:`~pi_controller.logtools.summary` condenses a run into numbers, :mod:`.replay` feeds a
run's recorded lines back through a fresh :class:`~pi_controller.core.ControlCore` and
compares the commands byte for byte, :mod:`.draw` holds the matplotlib drawing shared by
`ugv log plot` and `ugv sim --plot` (imported only when a plot is asked for), and :mod:`.cli`
is the command line. None of them runs on the vehicle's hot path.
"""
