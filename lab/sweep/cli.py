"""`ugv sweep FAMILY[,FAMILY…]|DIR`: run many seeded layouts and report how the navigators fare.

Cases are ``--count`` layouts of each named family with sweep seed ``--seed`` (see
lab/sweep/README.md for the families), or every ``*.toml`` scenario in a directory. Each case
runs once per navigator; each run appends one row to ``--out`` (JSON Lines, started afresh;
with ``--resume`` the rows already there are kept and only the missing runs are made, so a
sweep that was stopped goes on where it stopped). Layouts are drawn and runs executed on a
local process pool (``--workers``, default: every CPU), or on a Dask scheduler
(``--dask tcp://HOST:8786``). ``--write-cases DIR`` writes the cases as scenario files instead
of running them: any one of them is then reproduced with `ugv sim DIR/NAME.toml`. Exit 0 when
every run gave a result (whatever its outcome), 1 when some failed to run.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hil_emulator.firmware_loop import BOARDS
from lab.sweep.cases import (
    Case,
    CaseError,
    case_from_file,
    make_case,
    sweep_keys,
    write_case,
)
from lab.sweep.executors import iter_results, run_cases
from lab.sweep.families import FAMILIES
from lab.sweep.options import PROFILES, RunOptions
from lab.sweep.report import write_report
from lab.sweep.rows import RowWriter, read_rows
from lab.sweep.runner import check_options, run_case
from lab.sweep.stats import groups, tally
from pi_controller.control.policies import GOVERNED_NAVIGATORS, NAVIGATORS
from pi_controller.errors import UGVError

DEFAULT_OUT = "out/sweep/rows.jsonl"


class SweepUsageError(UGVError, ValueError):
    """The command line names something that does not exist."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ugv sweep", description=__doc__.splitlines()[0])
    parser.add_argument("cases", metavar="FAMILY[,FAMILY…]|DIR",
                        help=f"layout families ({', '.join(FAMILIES)}, or all) or a directory "
                             "of scenario files")
    parser.add_argument("--count", type=int, default=10, help="cases per family (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="sweep seed (default 0)")
    parser.add_argument("--navigator", default="switch",
                        help="navigator or comma-separated navigators, or all "
                             f"({', '.join(NAVIGATORS + GOVERNED_NAVIGATORS)}; default switch)")
    parser.add_argument("--profile", choices=PROFILES, default="field",
                        help="emulator realism profile (default field)")
    parser.add_argument("--side-rangers", action="store_true",
                        help="fit the side ranger pair on every case's vehicle (as `ugv sim "
                             "--side-rangers`)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: all CPUs)")
    where.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    parser.add_argument("--fault", action="append", default=[], metavar="F",
                        help="emulator fault for every run, repeatable (see `ugv emulate -h`)")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.add_argument("--report", metavar="DIR", help="write report.md and dashboard.png here")
    parser.add_argument("--out", metavar="FILE.jsonl", default=DEFAULT_OUT,
                        help=f"rows, one JSON object per run (default {DEFAULT_OUT})")
    parser.add_argument("--resume", action="store_true",
                        help="keep the rows already in --out and run only the missing ones")
    parser.add_argument("--firmware", metavar="PATH.elf",
                        help="run every case with this firmware ELF in the loop under the "
                             "simavr harness instead of the firmware model (as `ugv sim "
                             "--firmware`; build it with: make -C arduino_firmware simavr)")
    parser.add_argument("--board", choices=BOARDS, default="uno",
                        help="with --firmware: the board the ELF is built for (default uno)")
    parser.add_argument("--write-cases", metavar="DIR",
                        help="only write each case as DIR/NAME.toml (for `ugv sim`), run nothing")
    return parser


def _names(text: str, known: tuple[str, ...] | list[str], what: str) -> list[str]:
    names = list(known) if text == "all" else [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise SweepUsageError(f"unknown {what} {', '.join(unknown) or repr(text)} "
                              f"(known: {', '.join(known)})")
    return names


def run_item(item: tuple[Case, RunOptions]) -> dict:
    """One run of a sweep: a case under its options."""
    return run_case(*item)


def collect_cases(spec: str, count: int, seed: int, **executor: object) -> list[Case]:
    """The cases named on the command line: a directory's scenarios, or generated layouts."""
    folder = Path(spec)
    if folder.is_dir():
        files = sorted(folder.glob("*.toml"))
        if not files:
            raise SweepUsageError(f"{folder}: no *.toml scenario files")
        return [case_from_file(path, i) for i, path in enumerate(files)]
    families = _names(spec, list(FAMILIES), "layout family")
    if count < 1 or seed < 0:
        raise SweepUsageError(f"--count must be >= 1 and --seed >= 0, got {count}, {seed}")
    return run_cases(sweep_keys(families, count, seed), make_case, desc="layouts", **executor)


def run_key(case: Case, options: RunOptions) -> tuple:
    """What makes a run: the case and how it ran."""
    return (case.name, options.navigator, options.profile, tuple(options.faults),
            options.side_rangers)


def row_key(row: dict) -> tuple:
    """The :func:`run_key` of a row (one written before the side rangers existed had none)."""
    return (row["case"], row["navigator"], row["profile"], tuple(row["faults"]),
            row.get("side_rangers") is True)


def finished_rows(path: Path, items: list[tuple[Case, RunOptions]]) -> dict[tuple, dict]:
    """The rows already in ``path`` (none if it does not exist), by :func:`row_key`; refuses
    a file with rows of another sweep."""
    if not path.exists():
        return {}
    rows = {row_key(r): r for r in read_rows(path)}
    foreign = set(rows) - {run_key(*item) for item in items}
    if foreign:
        raise SweepUsageError(f"{path} holds {len(foreign)} rows of another sweep (e.g. "
                              f"{sorted(foreign)[0][0]}); resume with the same arguments")
    return rows


def summary(rows: list[dict]) -> list[dict]:
    """Per family × navigator: runs, success rate and interval, the outcome counts."""
    out = []
    for (family, navigator), group in groups(rows).items():
        t = tally(group)
        out.append({"family": family, "navigator": navigator, "runs": t.runs,
                     "success_rate": t.success_rate, "interval_95": list(t.interval),
                     "collisions_at_fault": t.collisions_at_fault,
                     "collisions_not_at_fault": t.collisions_not_at_fault,
                     "timeouts": t.timeouts, "gave_up": t.gave_up, "errors": t.errors})
    return out


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    navigators = _names(args.navigator, NAVIGATORS + GOVERNED_NAVIGATORS, "navigator")
    options = [RunOptions(n, args.profile, tuple(args.fault), args.firmware, args.board,
                          args.side_rangers) for n in navigators]
    for option in options:
        check_options(option)
    executor = {"workers": args.workers, "dask_address": args.dask}
    try:
        cases = collect_cases(args.cases, args.count, args.seed, **executor)
    except CaseError as error:
        raise SweepUsageError(str(error)) from None
    if args.write_cases:
        for case in cases:
            write_case(case, Path(args.write_cases) / f"{case.name}.toml")
        print(f"{len(cases)} scenario files in {args.write_cases}/")
        return 0
    items = [(case, option) for case in cases for option in options]
    out = Path(args.out)
    done = finished_rows(out, items) if args.resume else {}
    if not args.resume:
        out.unlink(missing_ok=True)
    todo = [item for item in items if run_key(*item) not in done]
    with RowWriter(out) as writer:
        for row in iter_results(todo, run_item, desc="runs", **executor):
            writer.write(row)
            done[row_key(row)] = row
    rows = [done[run_key(*item)] for item in items]
    if args.report:
        write_report(rows, {case.name: case for case in cases}, Path(args.report))
    table = summary(rows)
    if args.json:
        print(json.dumps({"runs": len(rows), "out": str(out), "report": args.report,
                          "groups": table}, sort_keys=True))
    else:
        for g in table:
            lo, hi = g["interval_95"]
            print(f"{g['family']:>10} {g['navigator']:>6}: {g['runs']} runs, success "
                  f"{100 * g['success_rate']:.0f} % ({100 * lo:.0f}–{100 * hi:.0f} %), "
                  f"collisions {g['collisions_at_fault']} at fault + "
                  f"{g['collisions_not_at_fault']} not, {g['timeouts']} timeouts, "
                  f"{g['gave_up']} gave up, {g['errors']} errors")
        print(f"rows in {out}" + (f", report in {args.report}/" if args.report else ""))
    return 1 if any(r["outcome"] == "error" for r in rows) else 0
